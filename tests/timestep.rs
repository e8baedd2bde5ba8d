//! Rule: the results are converged in time: halving the physics (and hydraulic) step changes
//! the joint angles, tip position and chamber pressures of the valve-step scene by less than
//! 1 % of their range over the run, and every figure reported from them by less than 3 %: the
//! acceleration errors and lags of the encoder and MEMS estimates (valve-step and path scenes),
//! e_c on the path, and the Kp limits and Ka ceilings that `boomlab tune` finds.

mod common;

use boomlab::control::presets::tuned_gains;
use boomlab::experiments::tune::tune;
use boomlab::scene::SceneSource;
use boomlab::telemetry::{e_c_of, Recording, RunStats, StatsPlan};

#[test]
fn halving_the_time_step_changes_the_results_by_less_than_one_percent() {
    let (coarse, _) = common::run("hiab_valve_steps.toml", &["rates.physics_hz=500"]);
    let (fine, _) = common::run("hiab_valve_steps.toml", &["rates.physics_hz=1000"]);
    assert_eq!(coarse.rows.len(), fine.rows.len());
    for col in [
        "lift_q", "tilt_q", "tip_x", "tip_y", "lift_pa", "lift_pb", "tilt_pa", "tilt_pb",
        "lift_qd", "tilt_qd",
    ] {
        let (c, f) = (coarse.column(col), fine.column(col));
        let rel = common::max_abs_diff(&c, &f) / common::range(&f);
        assert!(
            rel < 0.01,
            "{col}: halving dt changed it by {:.3} % of its range",
            rel * 100.0
        );
    }
    assert_estimates_converged("valve steps", &coarse, &fine);
}

/// The acceleration error and lag of the encoder and MEMS estimates, per joint, within 3 %.
fn assert_estimates_converged(what: &str, coarse: &Recording, fine: &Recording) {
    let joints = ["lift".to_string(), "tilt".to_string()];
    let figures = |rec: &Recording| {
        let t = rec.column("t");
        let plan = StatsPlan {
            joints: joints.to_vec(),
            control_hz: 1.0 / (t[1] - t[0]),
            ..Default::default()
        };
        RunStats::of(plan, rec).joints()
    };
    let (c, f) = (figures(coarse), figures(fine));
    for j in &joints {
        for src in ["encoder", "mems"] {
            let (a, b) = (&c[j].estimates[src], &f[j].estimates[src]);
            for (name, x, y) in [
                ("α error RMS", a.qdd_err_rms_rad_s2, b.qdd_err_rms_rad_s2),
                ("α lag", a.qdd_lag_s, b.qdd_lag_s),
            ] {
                let rel = (x - y).abs() / y.abs();
                assert!(
                    rel < 0.03 && y > 0.0,
                    "{what}, {j} {src} {name}: {x:.5} at 500 Hz, {y:.5} at 1 kHz ({:.1} %)",
                    rel * 100.0
                );
            }
        }
    }
}

#[test]
fn path_tracking_and_its_estimates_are_converged_in_the_time_step() {
    let (coarse, _) = common::run("hiab_path_sfc_mems.toml", &["rates.physics_hz=500"]);
    let (fine, _) = common::run("hiab_path_sfc_mems.toml", &["rates.physics_hz=1000"]);
    let (c, f) = (e_c_of(&coarse), e_c_of(&fine));
    for (name, x, y) in [
        ("e_c max", c.0.unwrap(), f.0.unwrap()),
        ("e_c RMS", c.1.unwrap(), f.1.unwrap()),
    ] {
        let rel = (x - y).abs() / y;
        assert!(rel < 0.03, "{name}: {x:.5} m at 500 Hz, {y:.5} m at 1 kHz");
    }
    assert_estimates_converged("path", &coarse, &fine);
}

#[test]
fn the_tuned_limits_are_converged_in_the_time_step() {
    // The embedded preset is what `tune` finds at 500 Hz physics (tests/tune.rs); at 1 kHz the
    // Kp limits and Ka ceilings move by less than 3 % (the bisections resolve about 1.6 %).
    let src = SceneSource::from_file(&common::scene_path("hiab_path_p_encoder.toml")).unwrap();
    let fine = tune(&src, &["rates.physics_hz=1000".to_string()]).unwrap();
    let coarse = tuned_gains().unwrap();
    for (source, joints) in &fine {
        for (joint, f) in joints {
            let c = &coarse[source][joint];
            for (name, x, y) in [
                ("P Kp limit", c.p_kp_limit, f.p_kp_limit),
                ("Ka ceiling", c.sfc_ka_ceiling, f.sfc_ka_ceiling),
                ("SFC Kp limit", c.sfc_kp_limit, f.sfc_kp_limit),
            ] {
                let rel = (x - y).abs() / y;
                assert!(
                    rel < 0.03,
                    "{source} {joint} {name}: {x:.5} at 500 Hz, {y:.5} at 1 kHz"
                );
            }
        }
    }
}
