//! The scene parser and validator on arbitrary text (its machine resolved against the
//! repository's `scenes/`), and the simulation built from a scene that passes: an error or a
//! simulation, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let src = boomlab::scene::SceneSource {
        path: dir.join("fuzz.toml"),
        text: text.to_string(),
        dir,
    };
    if let Ok((scene, model)) = boomlab::scene::load(&src, &[]) {
        let _ = boomlab::sim::Sim::new(&scene, model);
    }
});
