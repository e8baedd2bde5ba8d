//! The sweep file reader and checker (its fields, parameters, designs and every point's scene)
//! on arbitrary text: an error naming the file or a sweep, never a panic.
//!
//! The input is written into a folder of the temp dir laid out as the repository is
//! (`scenes/sweeps/`, the shipped scenes and `urdf/` linked beside it), so that its relative
//! scene paths resolve as a shipped sweep's do and nothing is left in the repository.
#![no_main]
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;

/// `T/scenes/sweeps/input.toml`, with T/scenes/*.toml and T/urdf linked to the repository's.
fn input_path() -> &'static Path {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let root = std::env::temp_dir().join(format!("boomlab-fuzz-sweep-{}", std::process::id()));
        let sweeps = root.join("scenes/sweeps");
        std::fs::create_dir_all(&sweeps).expect("temp folder");
        for e in std::fs::read_dir(repo.join("scenes")).expect("scenes/") {
            let p = e.expect("entry").path();
            if p.extension().is_some_and(|x| x == "toml") {
                let _ = std::os::unix::fs::symlink(&p, root.join("scenes").join(p.file_name().unwrap()));
            }
        }
        let _ = std::os::unix::fs::symlink(repo.join("urdf"), root.join("urdf"));
        sweeps.join("input.toml")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = input_path();
    if std::fs::write(path, text).is_ok() {
        let _ = boomlab::study::sweep::Sweep::load(path, false);
    }
});
