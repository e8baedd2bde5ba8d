//! The linear model of one joint, the paper's eq. (12): valve input → joint rate
//! K_qa ω_n² / (s² + 2 δ_n ω_n s + ω_n²), with the figures of its Table I.

use nalgebra::Complex;
use serde::Serialize;

/// The paper's Table I (joint 1 = lift, joint 2 = tilt): (ω_n rad/s, δ_n, K_qa rad/s).
pub const PAPER_TABLE_I: [(&str, f64, f64, f64); 2] =
    [("lift", 18.0, 0.05, 1.3), ("tilt", 18.0, 0.05, 1.9)];

/// The identified figures of one joint, as `identify --json` prints them.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct JointFigures {
    pub omega_n_rad_s: f64,
    pub delta_n: f64,
    pub k_qa_rad_s: f64,
}

/// Eq. (14): the closed-loop damping state feedback with Kv and Ka gives the single-mode
/// model, (2δ_n + Ka K_qa ω_n) / (2 √(1 + Kv K_qa)).
pub fn predicted_damping(t: &JointFigures, kv: f64, ka: f64) -> f64 {
    (2.0 * t.delta_n + ka * t.k_qa_rad_s * t.omega_n_rad_s)
        / (2.0 * (1.0 + kv * t.k_qa_rad_s).sqrt())
}

/// Eq. (12) × jω: valve input → joint acceleration of the single-mode model.
pub fn model_response(freq_hz: f64, omega_n: f64, delta_n: f64, k_qa: f64) -> Complex<f64> {
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let jw = Complex::new(0.0, w);
    jw * k_qa * omega_n * omega_n
        / Complex::new(omega_n * omega_n - w * w, 2.0 * delta_n * omega_n * w)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn model_response_is_eq_12_times_j_omega() {
        // Rule: |jω H(jω)| → ω K_qa well below ω_n and peaks at K_qa ω_n/(2δ_n) at ω_n.
        let (wn, dn, k) = (18.0, 0.05, 1.3);
        let low = model_response(0.01, wn, dn, k);
        let w = 2.0 * std::f64::consts::PI * 0.01;
        // The first correction is (ω/ω_n)² ≈ 1.2e-5 at 0.01 Hz.
        assert!((low.norm() / (w * k) - 1.0).abs() < 5e-5);
        assert!((low.arg() - std::f64::consts::FRAC_PI_2).abs() < 1e-3);
        let peak = model_response(wn / (2.0 * std::f64::consts::PI), wn, dn, k);
        assert!((peak.norm() - k * wn / (2.0 * dn)).abs() < 1e-9);
    }
}
