//! Rule: the plant is converged in time: halving the physics (and hydraulic) step changes the
//! joint angles, tip position and chamber pressures of the valve-step scene by less than 1 % of
//! their range over the run.

mod common;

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
}
