//! The sweep file reader and checker (its fields, parameters, designs and every point's scene)
//! on arbitrary text, written beside the repository's sweeps so that relative scene paths
//! resolve: an error naming the file or a sweep, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // One file per process, in the repository's sweep folder (relative scene paths resolve).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(format!("../scenes/sweeps/.fuzz-{}.toml", std::process::id()));
    if std::fs::write(&path, text).is_ok() {
        let _ = boomlab::study::sweep::Sweep::load(&path, false);
    }
});
