//! Rule: every input the fuzz targets (fuzz/) found to crash, hang or allocate without bound,
//! kept in tests/fuzz_regressions/<target>/, now gets an answer (an error naming the file, or
//! a model) from the same call the target makes, without a panic, within 10 s each.

use std::path::Path;
use std::time::{Duration, Instant};

fn inputs(target: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_regressions")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    files.sort();
    files
}

#[test]
fn urdf_inputs_found_by_fuzzing_get_an_error_not_a_panic() {
    let files = inputs("urdf");
    // The crash kept from the first fuzzing run: a `xmlns:xmlns` declaration made urdf-rs's XML
    // layer panic while re-serialising the document.
    assert!(
        files
            .iter()
            .any(|f| f.ends_with("xmlns_prefix_declared.urdf")),
        "{files:?}"
    );
    for f in files {
        let text = String::from_utf8_lossy(&std::fs::read(&f).unwrap()).into_owned();
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(|| {
            boomlab::model::urdf::load_str(&text, Path::new("fuzz.urdf")).map(|_| ())
        });
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "{}: too slow",
            f.display()
        );
        let answer = result.unwrap_or_else(|_| panic!("{}: panicked", f.display()));
        if let Err(e) = answer {
            let e = e.to_string();
            assert!(e.starts_with("fuzz.urdf: "), "{}: {e}", f.display());
        }
    }
}
