//! Rule: the draw-wire record of the symmetric actuator identifies an ARX(4,4,1) model that
//! reproduces the validation half (best fit ≥ 90 %, the paper 92.8 %) and, in the same PID
//! loop, the drive's closed loop; the PID removes the steady-state error of a step to within
//! one ADC count; an input that cannot identify a model is refused.

mod common;

use std::process::Command;

use boomlab::experiments::toolkit::wire as sysid;
use boomlab::experiments::tune_zn::closed_loop_agreement;
use boomlab::scene::SceneSource;

fn src(name: &str) -> SceneSource {
    SceneSource::from_file(&common::scene_path(name)).unwrap()
}

fn identified() -> sysid::Identification {
    let rec = sysid::record(&src("linear_wire_sysid.toml"), &[]).unwrap();
    assert_eq!(rec.y.len(), 1500, "1500 samples at 50 ms");
    sysid::identify(&rec, 4, 4, 1).unwrap()
}

#[test]
fn arx_validation_fit_is_at_least_ninety_percent() {
    // Rule (paper 001): the validation best fit of ARX(4,4,1) is at least 90 %.
    let id = identified();
    assert!(id.fit_percent >= 90.0, "fit {:.2} %", id.fit_percent);
    // The cylinder integrates the valve flow: A(1) ≈ 0 (a pole at z ≈ 1), B(1) > 0.
    let a1: f64 = 1.0 + id.arx.a.iter().sum::<f64>();
    let b1: f64 = id.arx.b.iter().sum();
    assert!(a1.abs() < 0.01 && b1 > 0.0, "A(1) {a1}, B(1) {b1}");
    // The input is uncorrelated with the residual within the 99 % bounds.
    assert!(
        id.residual_input_xcorr
            .iter()
            .all(|c| c.abs() < id.bound_99),
        "{:?} vs {}",
        id.residual_input_xcorr,
        id.bound_99
    );
}

#[test]
fn a_single_rod_cylinder_is_far_less_linear() {
    // Rule: with a single-rod cylinder the extension and retraction gains differ by a third,
    // which a linear ARX model cannot follow (why the identification scene uses a through rod).
    let rec = sysid::record(
        &src("linear_wire_sysid.toml"),
        &["actuators.rod.cylinder.double_rod=false".into()],
    )
    .unwrap();
    let id = sysid::identify(&rec, 4, 4, 1).unwrap();
    assert!(id.fit_percent < 80.0, "fit {:.2} %", id.fit_percent);
}

#[test]
fn pid_step_has_no_steady_state_error_and_the_model_loop_agrees() {
    // Rule: integral action removes a step's steady-state error; the ARX model in the same
    // PID loop reproduces the drive (paper: 98 %).
    let id = identified();
    let lsb = 0.3 / 4096.0;
    for (scene, min_fit) in [
        ("linear_wire_pid_step.toml", 80.0),
        ("linear_wire_pid_sine.toml", 95.0),
    ] {
        let (fit, r, y, _) = closed_loop_agreement(&id.arx, &src(scene), &[]).unwrap();
        assert!(fit >= min_fit, "{scene}: fit {fit:.2} %");
        if scene.contains("step") {
            let n = r.len();
            // The last second: within one count of the reference.
            for k in n - 20..n {
                assert!(
                    (r[k] - y[k]).abs() <= lsb * 1.01,
                    "k {k}: {} vs {}",
                    y[k],
                    r[k]
                );
            }
            // And it did move: the step is 20 mm.
            assert!((y[n - 1] - y[0] - 0.02).abs() < 2.0 * lsb);
        }
    }
}

#[test]
fn zn_gains_follow_table_one_and_the_model_predicts_the_drive_limit() {
    // Rule: Table 1 (Kp 0.6 Kcr, Ti 0.5 Tcr, Td 0.12 Tcr) applied to the ultimate gain the
    // model predicts for the drive.
    let o = Command::new(common::boomlab_bin())
        .args(["tune-zn", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (km, kd) = (
        v["model"]["kcr"].as_f64().unwrap(),
        v["drive"]["kcr"].as_f64().unwrap(),
    );
    // The model's ultimate gain is that of the drive within 40 % (the model misses the
    // drive's behaviour near Nyquist, where the drive's limit cycle saturates the valve).
    assert!((km / kd - 1.0).abs() < 0.4, "model {km}, drive {kd}");
    let gains = v["model"]["gains"].as_array().unwrap();
    let pid = gains.iter().find(|g| g["controller"] == "PID").unwrap();
    let tcr = v["model"]["tcr_s"].as_f64().unwrap();
    assert!((pid["kp"].as_f64().unwrap() - 0.6 * km).abs() < 1e-9);
    assert!((pid["ti_s"].as_f64().unwrap() - 0.5 * tcr).abs() < 1e-12);
    assert!((pid["td_s"].as_f64().unwrap() - 0.12 * tcr).abs() < 1e-12);
}

#[test]
fn a_constant_input_is_refused() {
    // Rule: data that cannot identify a model give a clear error, exit 2.
    let o = Command::new(common::boomlab_bin())
        .args([
            "sysid",
            "scenes/linear_wire_sysid.toml",
            "--set",
            "wire.control.amplitude=0",
            "--set",
            "wire.control.hold_kp=0",
        ])
        .current_dir(common::repo())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("constant"), "{err}");
}
