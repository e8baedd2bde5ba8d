//! The MEMS error model, applied to the ideal reading of one chip (3-axis accelerometer and an
//! x-axis gyro), in this order per sample:
//!
//! 1. mounting misalignment: a small rotation (three angles drawn once) of the ideal vector;
//! 2. scale-factor error (drawn once per axis): (1 + s)·x;
//! 3. turn-on bias (drawn once per axis) plus a bias that wanders: a first-order Gauss–Markov
//!    process whose Allan-deviation peak, 0.618 σ at τ = 1.89 T (checked numerically), is set to
//!    the bias-instability floor 0.664 B of IEEE Std 952;
//! 4. white noise of the given density N: σ = N √(f_s/2) per sample at f_s;
//! 5. the anti-alias low-pass (second-order Butterworth) at the stated bandwidth;
//! 6. saturation at the range, quantisation at the LSB;
//! 7. transport latency, in whole samples.
//!
//! Defaults are SCC1300-D02-like (Murata SCC1300-D02 data sheet; the HIAB paper, Sect. III). Every chip draws from its own ChaCha stream,
//! keyed by the scene seed and the sensor's name, so adding a sensor changes no other's noise.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::numerics::filters::Biquad;

/// Standard gravity (m/s²), the "g" of data sheets.
pub const G0: f64 = 9.80665;

/// Error figures of one kind of axis (accelerometer or gyro), in its unit (m/s² or rad/s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisErrors {
    /// 1σ of the per-axis scale-factor error (fraction).
    pub scale_factor_sigma: f64,
    /// 1σ of each of the three mounting misalignment angles (rad).
    pub misalignment_sigma_rad: f64,
    /// 1σ of the turn-on bias (unit).
    pub turn_on_bias_sigma: f64,
    /// Bias instability B (unit), as IEEE 952 defines it from the Allan-deviation floor.
    pub bias_instability: f64,
    /// Correlation time of the wandering bias (s).
    pub bias_correlation_s: f64,
    /// White-noise density (unit/√Hz).
    pub noise_density: f64,
    /// Anti-alias low-pass bandwidth (Hz); 0 = none.
    pub bandwidth_hz: f64,
    /// Quantisation step (unit); 0 = none.
    pub lsb: f64,
    /// Saturation (unit); 0 = none.
    pub range: f64,
}

impl AxisErrors {
    /// No errors at all.
    pub fn ideal() -> Self {
        AxisErrors {
            scale_factor_sigma: 0.0,
            misalignment_sigma_rad: 0.0,
            turn_on_bias_sigma: 0.0,
            bias_instability: 0.0,
            bias_correlation_s: 100.0,
            noise_density: 0.0,
            bandwidth_hz: 0.0,
            lsb: 0.0,
            range: 0.0,
        }
    }

    /// SCC1300-D02-like accelerometer axis (Murata SCC1300-D02 data sheet; HIAB paper Sect. III).
    pub fn scc1300_accel() -> Self {
        AxisErrors {
            // Residuals after the installation calibration the paper implies (its inclination
            // misalignment note, Fig. 3; a six-position tumble reaches these): plausible, not
            // data-sheet figures. The uncalibrated chip is far worse (sensitivity ±2 %), and the
            // y/z scale mismatch biases inclination by (s_y − s_z) sin 2θ / 2.
            scale_factor_sigma: 0.001,
            misalignment_sigma_rad: 0.5e-3,
            turn_on_bias_sigma: 0.5e-3 * G0,
            // Not on the data sheet's front page: plausible for the class (0.1 mg).
            bias_instability: 0.1e-3 * G0,
            // Past the white/floor crossover (N/0.664B)² ≈ 110 s, so the floor shows in an Allan plot.
            bias_correlation_s: 300.0,
            // SCC2230 family: 7 mg rms in 60 Hz (first-order, ENBW 94 Hz) → 0.72 mg/√Hz.
            noise_density: 0.72e-3 * G0,
            bandwidth_hz: 30.0, // paper Sect. III
            lsb: G0 / 1800.0,   // 1800 LSB/g (SCC1300-D02 data sheet)
            range: 2.0 * G0,    // ±2 g
        }
    }

    /// SCC1300-D02-like x-axis gyro (Murata SCC1300-D02 data sheet; HIAB paper Sect. III).
    pub fn scc1300_gyro() -> Self {
        let dps = std::f64::consts::PI / 180.0;
        AxisErrors {
            // Calibrated residuals, as for the accelerometer (plausible).
            scale_factor_sigma: 0.002,
            misalignment_sigma_rad: 0.5e-3,
            // Removed by the estimators' standstill calibration; plausible magnitude.
            turn_on_bias_sigma: 0.3 * dps,
            bias_instability: dps / 3600.0, // < 1 °/h (SCC1300 data sheet front page)
            // Past the white/floor crossover (N/0.664B)² ≈ 1900 s.
            bias_correlation_s: 3000.0,
            noise_density: 0.008 * dps, // 0.008 °/s/√Hz (SCC2230 family)
            bandwidth_hz: 50.0,         // paper Sect. III
            lsb: 0.02 * dps,            // 50 LSB/(°/s)
            range: 100.0 * dps,         // ±100 °/s
        }
    }
}

/// Fields a scene may set over a preset's axis errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AxisOverrides {
    pub scale_factor_sigma: Option<f64>,
    pub misalignment_sigma_rad: Option<f64>,
    pub turn_on_bias_sigma: Option<f64>,
    pub bias_instability: Option<f64>,
    pub bias_correlation_s: Option<f64>,
    pub noise_density: Option<f64>,
    pub bandwidth_hz: Option<f64>,
    pub lsb: Option<f64>,
    pub range: Option<f64>,
}

impl AxisOverrides {
    pub fn apply(&self, base: &AxisErrors) -> AxisErrors {
        let pick = |o: Option<f64>, b: f64| o.unwrap_or(b);
        AxisErrors {
            scale_factor_sigma: pick(self.scale_factor_sigma, base.scale_factor_sigma),
            misalignment_sigma_rad: pick(self.misalignment_sigma_rad, base.misalignment_sigma_rad),
            turn_on_bias_sigma: pick(self.turn_on_bias_sigma, base.turn_on_bias_sigma),
            bias_instability: pick(self.bias_instability, base.bias_instability),
            bias_correlation_s: pick(self.bias_correlation_s, base.bias_correlation_s),
            noise_density: pick(self.noise_density, base.noise_density),
            bandwidth_hz: pick(self.bandwidth_hz, base.bandwidth_hz),
            lsb: pick(self.lsb, base.lsb),
            range: pick(self.range, base.range),
        }
    }
}

/// The error model of a chip: accelerometer axes, gyro axis, latency.
#[derive(Clone, Debug, PartialEq)]
pub struct MemsErrors {
    pub accel: AxisErrors,
    pub gyro: AxisErrors,
    /// Transport latency (s), rounded to whole samples: the CAN link to the controller.
    pub latency_s: f64,
}

impl MemsErrors {
    /// The transport latency the chips apply at `rate_hz`: `latency_s` in whole samples.
    pub fn latency_samples(&self, rate_hz: f64) -> usize {
        (self.latency_s * rate_hz).round() as usize
    }

    pub fn ideal() -> Self {
        MemsErrors {
            accel: AxisErrors::ideal(),
            gyro: AxisErrors::ideal(),
            latency_s: 0.0,
        }
    }

    pub fn scc1300() -> Self {
        MemsErrors {
            accel: AxisErrors::scc1300_accel(),
            gyro: AxisErrors::scc1300_gyro(),
            // One 2 ms control period: sampled, sent over CAN at 1 Mbit/s, used next tick.
            latency_s: 0.002,
        }
    }
}

impl MemsErrors {
    /// BNO055-like chip (Rybarczyk's linear drive, Sect. 5; Bosch BMA280 and BNO055 data sheets): its BMA280
    /// accelerometer at ±2 g (14 bit: 4096 LSB/g) with the 62.5 Hz low-pass (one of the
    /// selectable bandwidths, `sensors.accel.bandwidth_hz`), its BMG160 gyro.
    pub fn bno055() -> Self {
        let dps = std::f64::consts::PI / 180.0;
        MemsErrors {
            accel: AxisErrors {
                // The installation calibration the drive needs anyway (Rybarczyk Sect. 7)
                // absorbs the sensitivity error; what remains is plausible, not a sheet figure.
                scale_factor_sigma: 0.002,
                misalignment_sigma_rad: 2e-3,
                // Zero-g offset ±50 mg (BMA280 sheet) read as ±2σ; the drive's controller
                // removes it at standstill before each move.
                turn_on_bias_sigma: 25e-3 * G0,
                bias_instability: 0.5e-3 * G0, // plausible for the class
                bias_correlation_s: 100.0,
                noise_density: 120e-6 * G0, // 120 µg/√Hz (BMA280 sheet)
                bandwidth_hz: 62.5,
                lsb: G0 / 4096.0,
                range: 2.0 * G0,
            },
            gyro: AxisErrors {
                scale_factor_sigma: 0.01,
                misalignment_sigma_rad: 2e-3,
                turn_on_bias_sigma: 0.5 * dps, // zero-rate offset ±1 °/s as ±2σ (BMG160)
                bias_instability: 10.0 * dps / 3600.0,
                bias_correlation_s: 100.0,
                noise_density: 0.014 * dps, // 0.014 °/s/√Hz (BMG160)
                bandwidth_hz: 47.0,
                lsb: dps / 16.4, // ±2000 °/s range, 16.4 LSB/(°/s)
                range: 2000.0 * dps,
            },
            // Read over I2C by the microcontroller, sent on as an analog voltage to the PLC's
            // ADC: one 1 ms sample.
            latency_s: 0.001,
        }
    }
}

/// FNV-1a of a name: a stable stream id for a sensor's random numbers.
pub fn stream_id(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// Samples between updates of the wandering bias (its correlation time is minutes).
const GM_DECIMATION: usize = 8;

/// One axis's random and filter state.
#[derive(Clone, Debug)]
struct AxisState {
    spec: AxisErrors,
    scale: f64,
    bias0: f64,
    gm: f64,
    gm_a: f64,
    gm_sigma: f64,
    /// √(1 − a²): the Gauss–Markov step's innovation scale.
    gm_step: f64,
    gm_count: usize,
    white: f64,
    lpf: Option<Biquad>,
    started: bool,
}

impl AxisState {
    fn new(spec: &AxisErrors, rate_hz: f64, rng: &mut ChaCha8Rng) -> Self {
        let n = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
        let dt = 1.0 / rate_hz;
        // The wandering bias moves on a time scale of minutes: it is advanced every
        // GM_DECIMATION samples (exactly, for that interval) and held in between.
        let gm_a = (-dt * GM_DECIMATION as f64 / spec.bias_correlation_s).exp();
        // Stationary σ of the Gauss–Markov bias so that its Allan peak is 0.664 B.
        let gm_sigma = 0.664 * spec.bias_instability / 0.618;
        AxisState {
            spec: spec.clone(),
            scale: 1.0 + spec.scale_factor_sigma * n(rng),
            bias0: spec.turn_on_bias_sigma * n(rng),
            gm: gm_sigma * n(rng),
            gm_a,
            gm_sigma,
            gm_step: (1.0 - gm_a * gm_a).sqrt(),
            gm_count: 0,
            white: spec.noise_density * (0.5 * rate_hz).sqrt(),
            lpf: (spec.bandwidth_hz > 0.0).then(|| Biquad::lowpass(spec.bandwidth_hz, rate_hz)),
            started: false,
        }
    }

    fn sample(&mut self, x: f64, rng: &mut ChaCha8Rng) -> f64 {
        if self.gm_sigma > 0.0 {
            if self.gm_count == 0 {
                let n1: f64 = StandardNormal.sample(rng);
                self.gm = self.gm_a * self.gm + self.gm_sigma * self.gm_step * n1;
            }
            self.gm_count = (self.gm_count + 1) % GM_DECIMATION;
        }
        let mut y = self.scale * x + self.bias0 + self.gm;
        if self.white > 0.0 {
            let n2: f64 = StandardNormal.sample(rng);
            y += self.white * n2;
        }
        if let Some(f) = &mut self.lpf {
            if !self.started {
                f.settle(y);
            }
            y = f.step(y);
        }
        self.started = true;
        if self.spec.range > 0.0 {
            y = y.clamp(-self.spec.range, self.spec.range);
        }
        if self.spec.lsb > 0.0 {
            y = (y / self.spec.lsb).round() * self.spec.lsb;
        }
        y
    }
}

/// Small-angle rotation matrix of three misalignment angles.
fn misalignment(angles: [f64; 3]) -> nalgebra::Matrix3<f64> {
    nalgebra::Rotation3::from_euler_angles(angles[0], angles[1], angles[2]).into_inner()
}

/// One chip: [ax, ay, az, gx] in its own frame.
#[derive(Clone, Debug)]
pub struct MemsChip {
    rng: ChaCha8Rng,
    accel_mis: nalgebra::Matrix3<f64>,
    gyro_mis: nalgebra::Matrix3<f64>,
    axes: [AxisState; 4],
    delay: std::collections::VecDeque<[f64; 4]>,
    latency_samples: usize,
}

impl MemsChip {
    pub fn new(errors: &MemsErrors, rate_hz: f64, seed: u64, name: &str) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream_id(name));
        let angles = |sigma: f64, rng: &mut ChaCha8Rng| -> [f64; 3] {
            std::array::from_fn(|_| {
                let n: f64 = StandardNormal.sample(&mut *rng);
                sigma * n
            })
        };
        let accel_mis = misalignment(angles(errors.accel.misalignment_sigma_rad, &mut rng));
        let gyro_mis = misalignment(angles(errors.gyro.misalignment_sigma_rad, &mut rng));
        let axes = [
            AxisState::new(&errors.accel, rate_hz, &mut rng),
            AxisState::new(&errors.accel, rate_hz, &mut rng),
            AxisState::new(&errors.accel, rate_hz, &mut rng),
            AxisState::new(&errors.gyro, rate_hz, &mut rng),
        ];
        MemsChip {
            rng,
            accel_mis,
            gyro_mis,
            axes,
            delay: std::collections::VecDeque::new(),
            latency_samples: errors.latency_samples(rate_hz),
        }
    }

    /// One sample: the ideal specific force f (m/s²) and angular rate w (rad/s) in the chip frame
    /// in, the measured [ax, ay, az, gx] out.
    pub fn sample(&mut self, f: &nalgebra::Vector3<f64>, w: &nalgebra::Vector3<f64>) -> [f64; 4] {
        self.sample_axes(f, w, [true; 4])
    }

    /// [`MemsChip::sample`] for the axes the chip has (absent axes read 0 and draw no noise,
    /// so a chip's stream depends only on its own axes).
    pub fn sample_axes(
        &mut self,
        f: &nalgebra::Vector3<f64>,
        w: &nalgebra::Vector3<f64>,
        has: [bool; 4],
    ) -> [f64; 4] {
        let fa = self.accel_mis * f;
        let wg = self.gyro_mis * w;
        let ideal = [fa.x, fa.y, fa.z, wg.x];
        let mut out = [0.0; 4];
        for i in 0..4 {
            if has[i] {
                out[i] = self.axes[i].sample(ideal[i], &mut self.rng);
            }
        }
        if self.delay.is_empty() {
            for _ in 0..self.latency_samples {
                self.delay.push_back(out);
            }
        }
        self.delay.push_back(out);
        self.delay.pop_front().expect("delay line")
    }
}
