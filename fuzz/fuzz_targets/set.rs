//! `--set KEY=VALUE` overrides (one per line of the input) on the default scene: an error
//! naming the key or a checked scene, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let sets: Vec<String> = text.lines().map(String::from).collect();
    let src = boomlab::scene::SceneSource::embedded_default();
    let _ = boomlab::scene::load(&src, &sets);
});
