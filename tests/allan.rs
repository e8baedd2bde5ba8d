//! Rule: the MEMS error model produces the noise it is configured with: the Allan deviation of a
//! static default (SCC1300-like) axis gives back the white-noise density and the bias
//! instability within 20 %, on the accelerometer and on the gyro (IEEE 952).

use boomlab::experiments::allan::{allan, AllanAxis};
use boomlab::sensors::mems::MemsErrors;

#[test]
fn allan_deviation_recovers_the_configured_noise() {
    let e = MemsErrors::scc1300();
    let a = allan(&e, AllanAxis::Az, 20000.0, 200.0, 1).unwrap();
    let ratio_n = a.noise_density_fit / a.noise_density_configured;
    let ratio_b = a.bias_instability_fit / a.bias_instability_configured;
    assert!(
        (ratio_n - 1.0).abs() < 0.2,
        "accelerometer noise density ratio {ratio_n}"
    );
    assert!(
        (ratio_b - 1.0).abs() < 0.2,
        "accelerometer bias instability ratio {ratio_b}"
    );
    // The gyro's 1 °/h floor lies below its white noise up to ~2000 s: a long record, sampled
    // at 50 Hz (the 50 Hz anti-alias filter then passes through; τ ≥ 0.2 s is unaffected).
    let g = allan(&e, AllanAxis::Gx, 400_000.0, 50.0, 1).unwrap();
    let ratio_g = g.noise_density_fit / g.noise_density_configured;
    assert!(
        (ratio_g - 1.0).abs() < 0.2,
        "gyro noise density ratio {ratio_g}"
    );
    let ratio_gb = g.bias_instability_fit / g.bias_instability_configured;
    assert!(
        (ratio_gb - 1.0).abs() < 0.2,
        "gyro bias instability ratio {ratio_gb}"
    );
    // White noise: the curve falls as τ^(−1/2) at short τ.
    let (t1, s1) = a.curve.iter().copied().find(|(t, _)| *t >= 0.2).unwrap();
    let (t2, s2) = a.curve.iter().copied().find(|(t, _)| *t >= 2.0).unwrap();
    let slope = (s2 / s1).ln() / (t2 / t1).ln();
    assert!((slope + 0.5).abs() < 0.05, "slope {slope}");
}
