//! Rule: the paper's default path is reachable on the HIAB URDF and tracked in closed loop: the
//! run starts on the path (e_c = 0), the tip in telemetry is the closed-form forward kinematics
//! of the true joint angles, the quintic segments are rest-to-rest, and a P controller below the
//! stability limit follows the whole path stably, unsaturated, with the same e_c from encoder or
//! MEMS feedback.

mod common;

use boomlab::control::kinematics::Boom2;
use boomlab::control::path::quintic;

#[test]
fn quintic_segments_are_rest_to_rest() {
    let (s0, v0, a0) = quintic(0.0);
    let (s1, v1, a1) = quintic(1.0);
    assert_eq!((s0, v0, a0), (0.0, 0.0, 0.0));
    assert!((s1 - 1.0).abs() < 1e-15 && v1.abs() < 1e-15 && a1.abs() < 1e-12);
    // Peak speed 15/8 of the mean at mid-segment.
    assert!((quintic(0.5).1 - 1.875).abs() < 1e-12);
}

#[test]
fn p_control_tracks_the_default_path_stably_from_either_feedback() {
    let mut e_c_max = Vec::new();
    for fb in ["encoder", "mems"] {
        let f = format!("estimation.feedback=\"{fb}\"");
        let (rec, sim) = common::run("hiab_path_p_encoder.toml", &[&f]);
        let boom = Boom2::from_model(sim.model(), "payload").unwrap();
        assert!((boom.l1 - 1.6).abs() < 1e-12 && (boom.l2 - 1.65).abs() < 1e-12);
        let (q1, q2) = (rec.column("lift_q"), rec.column("tilt_q"));
        let (x, y) = (rec.column("tip_x"), rec.column("tip_y"));
        for k in (0..q1.len()).step_by(97) {
            let p = boom.forward([q1[k], q2[k]]);
            assert!(
                (p[0] - x[k]).abs() < 1e-9 && (p[1] - y[k]).abs() < 1e-9,
                "FK disagrees with the model at row {k}"
            );
        }
        let e_c = rec.column("e_c");
        assert!(e_c[0] < 1e-9, "{fb}: starts off the path by {} m", e_c[0]);
        let max = e_c.iter().copied().fold(0.0, f64::max);
        assert!(max > 0.01 && max < 0.3, "{fb}: e_c max {max} m");
        // Stable and unsaturated: the commands stay well inside ±1 and the joints settle at the end.
        for j in ["lift", "tilt"] {
            let u = rec.column(&format!("{j}_u"));
            assert!(u.iter().all(|v| v.abs() < 0.9), "{fb}: {j} saturates");
            let qd = rec.column(&format!("{j}_qd"));
            let tail = &qd[qd.len() - 250..];
            assert!(
                tail.iter().all(|v| v.abs() < 0.02),
                "{fb}: {j} still moving at the end"
            );
        }
        e_c_max.push(max);
    }
    let rel = (e_c_max[0] - e_c_max[1]).abs() / e_c_max[0];
    assert!(
        rel < 0.25,
        "encoder {} m vs MEMS {} m",
        e_c_max[0],
        e_c_max[1]
    );
}

#[test]
fn eq_14_with_the_identified_table_i_gives_the_papers_predicted_damping() {
    // Rule: δ' = (2δ + Ka K_qa ω_n) / (2√(1 + Kv K_qa)) with Table II's gains; the paper states
    // 0.64 / 0.39 (MEMS) and 0.34 / 0.24 (encoder) for its Table I. The simulated machine's
    // identified Table I must give the same within 0.03.
    let src = boomlab::scene::SceneSource::from_file(&common::scene_path("hiab_valve_steps.toml"))
        .unwrap();
    let ids =
        boomlab::experiments::toolkit::table_i::identify(&src, &[], &Default::default()).unwrap();
    let d = |j: &str, ka: f64| {
        let f = &ids[j].figures;
        (2.0 * f.delta_n + ka * f.k_qa_rad_s * f.omega_n_rad_s) / 2.0
    };
    for (j, ka, paper) in [
        ("lift", 0.05, 0.64),
        ("tilt", 0.02, 0.39),
        ("lift", 0.025, 0.34),
        ("tilt", 0.011, 0.24),
    ] {
        let got = d(j, ka);
        assert!(
            (got - paper).abs() < 0.03,
            "{j} Ka {ka}: δ' {got:.3} vs the paper's {paper}"
        );
    }
}

#[test]
fn tuned_p_gains_track_the_path_stably_from_both_sources() {
    // Rule: the `tuned` P gains (80 % of the stability limit boomlab tune finds) keep the whole
    // path stable: the joints are at rest in the last second and no command saturates.
    for fb in ["encoder", "mems"] {
        let f = format!("estimation.feedback=\"{fb}\"");
        let (rec, _) = common::run(
            "hiab_path_p_encoder.toml",
            &["control.gains=\"tuned\"", "control.kp={}", &f],
        );
        for j in ["lift", "tilt"] {
            let qd = rec.column(&format!("{j}_qd"));
            assert!(
                qd[qd.len() - 500..].iter().all(|v| v.abs() < 0.02),
                "{fb}: {j} oscillates at the end"
            );
            assert!(
                rec.column(&format!("{j}_u"))
                    .iter()
                    .all(|v| v.abs() < 0.999),
                "{fb}: {j} saturates"
            );
        }
        let e = rec.column("e_c").into_iter().fold(0.0, f64::max);
        assert!(e < 0.25, "{fb}: e_c max {e} m");
    }
}

#[test]
fn a_listed_gain_replaces_the_presets_for_its_joint_only() {
    // Rule: with `gains = "paper"` the Table II gains apply, and a gain the scene lists for a
    // joint replaces that one gain of that joint (it is not silently ignored).
    let (scene, model) = common::load(
        "hiab_path_p_encoder.toml",
        &[
            "control.kind=\"sfc\"",
            "control.gains=\"paper\"",
            "control.kp={lift = 3.5}",
        ],
    );
    let g = scene
        .control
        .as_ref()
        .unwrap()
        .gains_for(&model, boomlab::estimation::EstimatorKind::Encoder);
    assert_eq!((g[0].kp, g[0].ka), (3.5, 0.025));
    assert_eq!((g[1].kp, g[1].ka), (10.0, 0.011));
}
