//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use boomlab::model::MachineModel;
use boomlab::scene::{self, Scene, SceneSource};
use boomlab::sim::Sim;
use boomlab::telemetry::Recording;

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn scene_path(name: &str) -> PathBuf {
    repo().join("scenes").join(name)
}

pub fn load(name: &str, sets: &[&str]) -> (Scene, MachineModel) {
    let src = SceneSource::from_file(&scene_path(name)).expect("scene file");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    scene::load(&src, &sets).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs a shipped scene with overrides; returns the recording and the finished simulation.
pub fn run(name: &str, sets: &[&str]) -> (Recording, Sim) {
    let (scene, model) = load(name, sets);
    let mut sim = Sim::new(&scene, model).expect("sim builds");
    let mut rec = Recording::default();
    sim.run(&mut rec).unwrap_or_else(|e| panic!("{name}: {e}"));
    (rec, sim)
}

pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

pub fn range(a: &[f64]) -> f64 {
    a.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - a.iter().copied().fold(f64::INFINITY, f64::min)
}

pub fn boomlab_bin() -> &'static Path {
    Path::new(env!("CARGO_BIN_EXE_boomlab"))
}

/// Runs the binary with `args` from the repository root.
pub fn boomlab(args: &[&str]) -> std::process::Output {
    std::process::Command::new(boomlab_bin())
        .args(args)
        .current_dir(repo())
        .output()
        .expect("boomlab runs")
}

/// A command refused as bad input: exit code 2, one line on stderr naming each of `want`, no
/// panic.
pub fn assert_bad_input(o: &std::process::Output, want: &[&str]) {
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "exit code for: {e}");
    assert_eq!(e.trim_end().lines().count(), 1, "one line: {e}");
    assert!(!e.contains("panicked"), "{e}");
    for w in want {
        assert!(e.contains(w), "expected `{w}` in: {e}");
    }
}
