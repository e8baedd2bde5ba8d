//! Rule (flow continuity in the coupled machine): over a run, the oil delivered into each
//! chamber equals its area times the piston's travel plus the oil compressed, ∫V/β(p) dp.

mod common;

#[test]
fn oil_delivered_balances_displacement_plus_compression_in_the_valve_step_run() {
    // Steps of ±0.15: the ±0.3 halts of the default scene cavitate a rod side for a moment,
    // and cavitation (oil vapour) is outside the balance.
    let (rec, sim) = common::run(
        "hiab_valve_steps.toml",
        &[
            "inputs.lift.0.value=0.15",
            "inputs.lift.1.value=-0.15",
            "inputs.tilt.0.value=0.15",
            "inputs.tilt.1.value=-0.15",
        ],
    );
    for a in sim.actuators() {
        let n = &a.name;
        let len = rec.column(&format!("{n}_cyl_len"));
        let (pa, pb) = (
            rec.column(&format!("{n}_pa")),
            rec.column(&format!("{n}_pb")),
        );
        let floor = a.act.supply.min_pressure_pa;
        assert!(
            pa.iter().chain(&pb).all(|p| *p > floor),
            "{n}: cavitation would void the balance"
        );
        // The telemetry row at t holds the state at t; append the final state.
        let mut l = len.clone();
        l.push(a.length_m);
        let mut p_a = pa.clone();
        p_a.push(a.state.pa_pa);
        let mut p_b = pb.clone();
        p_b.push(a.state.pb_pa);
        let (mut comp_a, mut comp_b) = (0.0, 0.0);
        for k in 0..l.len() - 1 {
            let (va0, vb0) = a.act.chamber_volumes(l[k]);
            let (va1, vb1) = a.act.chamber_volumes(l[k + 1]);
            let beta = |p: f64| a.act.fluid.bulk_modulus(p, floor);
            comp_a += 0.5 * (va0 / beta(p_a[k]) + va1 / beta(p_a[k + 1])) * (p_a[k + 1] - p_a[k]);
            comp_b += 0.5 * (vb0 / beta(p_b[k]) + vb1 / beta(p_b[k + 1])) * (p_b[k + 1] - p_b[k]);
        }
        let travel = l[l.len() - 1] - l[0];
        let expect_a = a.act.area_a_m2 * travel + comp_a;
        let expect_b = -a.act.area_b_m2 * travel + comp_b;
        // Scale: the oil a 0.3 rad swing moves, about A_A × 0.12 m.
        let scale = a.act.area_a_m2 * 0.12;
        let moved = a.act.area_a_m2 * (common::range(&l));
        assert!(moved > 0.5 * scale, "{n} moves: {moved} m³");
        for (ch, got, want) in [
            ("A", a.state.vol_in_a_m3, expect_a),
            ("B", a.state.vol_in_b_m3, expect_b),
        ] {
            assert!(
                (got - want).abs() < 2e-3 * scale,
                "{n} chamber {ch}: delivered {got:.4e} m³, displacement + compression {want:.4e} m³"
            );
        }
    }
}
