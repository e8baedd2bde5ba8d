//! Rule: a run starts at rest in static equilibrium: with the valves closed the boom stays
//! within 1 mrad of its start for 5 s, at every corner of the paper's default path.

mod common;

#[test]
fn closed_valves_hold_the_boom_within_one_milliradian_for_five_seconds() {
    // The four corners of the default path and its centre (IK, knuckle configuration).
    let poses = [
        (1.2087, -1.9354),
        (0.7915, -1.2555),
        (0.9334, -0.9854),
        (1.4478, -1.6852),
        (1.1303, -1.5334),
    ];
    for (lift, tilt) in poses {
        let l = format!("initial.positions.lift={lift}");
        let t = format!("initial.positions.tilt={tilt}");
        let (rec, _) = common::run(
            "hiab_valve_steps.toml",
            &["inputs={}", "duration_s=5", &l, &t],
        );
        for (joint, q0) in [("lift", lift), ("tilt", tilt)] {
            let q = rec.column(&format!("{joint}_q"));
            let drift = q.iter().map(|v| (v - q0).abs()).fold(0.0, f64::max);
            assert!(
                drift < 1e-3,
                "{joint} at ({lift}, {tilt}) drifted {drift:.2e} rad in 5 s"
            );
            // No jump at t = 0: the first tick's acceleration is that of leakage alone.
            let qdd = rec.column(&format!("{joint}_qdd"));
            assert!(
                qdd[1].abs() < 1e-3,
                "{joint} starts with {:.3e} rad/s²",
                qdd[1]
            );
        }
    }
}
