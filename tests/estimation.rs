//! Rule: the paper's direct MEMS estimation is exact where physics is exact and accurate with
//! realistic sensors: with noise-free chips it follows the true joint angle within 1e-3 rad and
//! the true angular acceleration within 0.05 rad/s² RMS on the valve-step scene; with the default
//! SCC1300-like error model its joint-angle error RMS is at most 2e-3 rad.

mod common;

fn rms(a: &[f64], b: &[f64]) -> f64 {
    (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
}

#[test]
fn noise_free_mems_estimation_follows_the_truth() {
    let (rec, _) = common::run("hiab_valve_steps.toml", &["sensors.preset=\"ideal\""]);
    for j in ["lift", "tilt"] {
        let (q, qe) = (
            rec.column(&format!("{j}_q")),
            rec.column(&format!("{j}_q_est_mems")),
        );
        let worst = common::max_abs_diff(&q, &qe);
        assert!(worst < 1e-3, "{j}: angle error {worst:.2e} rad");
        let (a, ae) = (
            rec.column(&format!("{j}_qdd")),
            rec.column(&format!("{j}_qdd_est_mems")),
        );
        let e = rms(&a, &ae);
        assert!(e < 0.05, "{j}: acceleration error {e:.3} rad/s² RMS");
        let (w, we) = (
            rec.column(&format!("{j}_qd")),
            rec.column(&format!("{j}_qd_est_mems")),
        );
        assert!(rms(&w, &we) < 1e-3, "{j}: rate error");
    }
}

#[test]
fn default_mems_joint_angle_error_is_within_two_milliradians_rms() {
    let (rec, _) = common::run("hiab_valve_steps.toml", &[]);
    for j in ["lift", "tilt"] {
        let (q, qe) = (
            rec.column(&format!("{j}_q")),
            rec.column(&format!("{j}_q_est_mems")),
        );
        let e = rms(&q, &qe);
        assert!(e <= 2e-3, "{j}: MEMS angle error {e:.2e} rad RMS");
        // The errors are real: the estimate is not the truth.
        assert!(e > 1e-5);
    }
}
