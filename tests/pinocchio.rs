//! Rule: an independent tool agrees with boomlab's multibody: Pinocchio (its own URDF parser and
//! ABA forward dynamics, integrated by RK4 at 0.1 ms) loads urdf/hiab031.urdf, finds the same
//! mechanical energy at the start of the passive swing, and follows the same joint angles to
//! within 1 % of the swing over 5 s. Needs `pip install pin==4.1.0` (.ci/run installs it).

mod common;

use std::process::Command;

#[test]
fn pinocchio_follows_the_same_passive_swing() {
    let out = std::env::temp_dir().join(format!("boomlab-pinocchio-{}", std::process::id()));
    let src =
        boomlab::scene::SceneSource::from_file(&common::scene_path("hiab_passive_swing.toml"))
            .unwrap();
    let run = boomlab::experiments::run::run_scene(
        &src,
        &boomlab::experiments::run::RunOptions {
            out_dir: Some(out.clone()),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(run.error.is_none());
    let o = Command::new("python3")
        .arg(common::repo().join("viewer/pinocchio_check.py"))
        .args([
            "--urdf",
            common::repo().join("urdf/hiab031.urdf").to_str().unwrap(),
        ])
        .args(["--telemetry", out.join("telemetry.csv").to_str().unwrap()])
        .args(["--window", "5", "--tol", "0.01"])
        .output()
        .expect("python3 runs (needed for the Pinocchio cross-check)");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_ne!(
        o.status.code(),
        Some(2),
        "the check cannot run: {stderr} (pip install pin==4.1.0)"
    );
    let report: serde_json::Value =
        serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {stderr}"));
    assert!(o.status.success(), "Pinocchio disagrees: {report}");
    let (eb, ep) = (
        report["energy_start_boomlab_j"].as_f64().unwrap(),
        report["energy_start_pinocchio_j"].as_f64().unwrap(),
    );
    assert!(
        (eb - ep).abs() < 1e-6 * eb.abs(),
        "start energies {eb} vs {ep} J"
    );
    assert!(
        report["relative_error"].as_f64().unwrap() < 0.01,
        "{report}"
    );
}
