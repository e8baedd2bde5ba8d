//! Rule: the MEMS error model produces the noise it is configured with: the Allan deviation of a
//! static default (SCC1300-like) axis gives back the white-noise density within 20 % on the
//! accelerometer and the gyro, and the accelerometer's bias instability within 20 % (IEEE 952).

use boomlab::allan::{allan, AllanAxis};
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
    let g = allan(&e, AllanAxis::Gx, 2000.0, 200.0, 1).unwrap();
    let ratio_g = g.noise_density_fit / g.noise_density_configured;
    assert!(
        (ratio_g - 1.0).abs() < 0.2,
        "gyro noise density ratio {ratio_g}"
    );
    // White noise: the curve falls as τ^(−1/2) at short τ.
    let (t1, s1) = a.curve.iter().copied().find(|(t, _)| *t >= 0.2).unwrap();
    let (t2, s2) = a.curve.iter().copied().find(|(t, _)| *t >= 2.0).unwrap();
    let slope = (s2 / s1).ln() / (t2 / t1).ln();
    assert!((slope + 0.5).abs() < 0.05, "slope {slope}");
}
