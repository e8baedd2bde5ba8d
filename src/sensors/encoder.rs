//! Incremental sine-wave encoder on a joint (the paper's Heidenhain ROD 486 + IVB 102 ×100
//! interpolation + ×4 in the DS1103: 2·10⁶ counts/rev, Sect. III).
//!
//! The angle read is the true angle plus the interpolation error, a periodic error inside each
//! of the 5000 signal periods (first and second harmonic, about ±1 % of a period by default), plus
//! an optional slow accuracy error (once per revolution), quantised to whole counts. These
//! errors, differentiated by eqs. (17) and (18), are what make encoder rates and accelerations
//! noisy at low speed (paper Fig. 5).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::mems::stream_id;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EncoderSpec {
    /// Counts per revolution after interpolation and ×4 decoding (paper: 2·10⁶).
    pub counts_per_rev: f64,
    /// Signal periods per revolution (paper: 5000 lines).
    pub periods_per_rev: f64,
    /// Amplitude of the interpolation error as a fraction of one signal period (±1 %).
    pub interpolation_error_fraction: f64,
    /// Amplitude of the slow (once-per-revolution) accuracy error (rad); the ROD 4xx class is
    /// about ±1/20 of a period ≈ 6.3e-5 rad (Heidenhain ROD 4xx catalogue, from memory, unverified); 0 = off.
    pub accuracy_error_rad: f64,
}

impl Default for EncoderSpec {
    fn default() -> Self {
        EncoderSpec {
            counts_per_rev: 2.0e6,
            periods_per_rev: 5000.0,
            interpolation_error_fraction: 0.01,
            accuracy_error_rad: 0.0,
        }
    }
}

impl EncoderSpec {
    pub fn ideal() -> Self {
        EncoderSpec {
            counts_per_rev: 0.0,
            interpolation_error_fraction: 0.0,
            accuracy_error_rad: 0.0,
            ..Default::default()
        }
    }
}

/// One encoder with its (seeded) error phases.
#[derive(Clone, Debug)]
pub struct Encoder {
    spec: EncoderSpec,
    /// (sin, cos) of the two harmonics' phases.
    phase1: (f64, f64),
    phase2: (f64, f64),
    phase_acc: f64,
}

impl Encoder {
    pub fn new(spec: &EncoderSpec, seed: u64, name: &str) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream_id(name));
        let tau = std::f64::consts::TAU;
        Encoder {
            spec: spec.clone(),
            phase1: (rng.random::<f64>() * tau).sin_cos(),
            phase2: (rng.random::<f64>() * tau).sin_cos(),
            phase_acc: rng.random::<f64>() * tau,
        }
    }

    /// The interpolation error at angle q (rad): 0.8 of the amplitude in the first harmonic of
    /// the signal period, 0.2 in the second.
    pub fn interpolation_error(&self, q: f64) -> f64 {
        let period = std::f64::consts::TAU / self.spec.periods_per_rev;
        let a = self.spec.interpolation_error_fraction * period;
        // The phase inside the signal period (the angle's thousands of radians of signal phase
        // reduced first), then both harmonics from one sin_cos by the angle-sum identities.
        // x − ⌊x⌋ is exact, and without rem_euclid's software fmod.
        let x = q / period;
        let (s, c) = (std::f64::consts::TAU * (x - x.floor())).sin_cos();
        let (s2, c2) = (2.0 * s * c, c * c - s * s);
        let h1 = s * self.phase1.1 + c * self.phase1.0;
        let h2 = s2 * self.phase2.1 + c2 * self.phase2.0;
        a * (0.8 * h1 + 0.2 * h2)
    }

    /// The angle the encoder reports for a true angle q (rad).
    pub fn read(&self, q: f64) -> f64 {
        let mut v = q + self.interpolation_error(q);
        if self.spec.accuracy_error_rad != 0.0 {
            v += self.spec.accuracy_error_rad * (q + self.phase_acc).sin();
        }
        if self.spec.counts_per_rev > 0.0 {
            let count = std::f64::consts::TAU / self.spec.counts_per_rev;
            v = (v / count).floor() * count;
        }
        v
    }
}
