//! The draw-wire sensor on the electrohydraulic actuator (`../shared/seeds/001_…`, REFERENCE
//! §3) and the loop that runs on it at the identification rate: the multisine excitation of
//! eq. (9) for identification, or a PID on the wire reading.
//!
//! Sensor model (WDS-300-like): the wire, a spring k_w between the rod and the drum, and the
//! drum with its spring motor, an effective mass m_d = J/r² with viscous drag, make the drum's
//! position a second-order low-pass of the rod's (ω_n = √(k_w/m_d), damping ζ); the spring
//! motor's constant tension stretches the wire by a constant, removed by the zero at mounting.
//! A 0.8 mm steel wire of ≈0.3 m (EA/L ≈ 1.7e5 N/m) on a drum of 5 g effective mass gives
//! ω_n ≈ 2π·900 Hz; the potentiometer's voltage over the 300 mm range is read by a 12-bit ADC
//! (0.073 mm). All plausible, the paper gives no figures.

use serde::{Deserialize, Serialize};

use crate::scene::Signal;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WireSensorScene {
    /// Measuring range (m): WDS-300, 300 mm.
    pub range_m: f64,
    /// ADC resolution over the range (bits).
    pub adc_bits: u32,
    /// Wire-drum natural frequency (Hz) and damping ratio.
    pub natural_hz: f64,
    pub damping: f64,
}

impl Default for WireSensorScene {
    fn default() -> Self {
        WireSensorScene {
            range_m: 0.300,
            adc_bits: 12,
            natural_hz: 900.0,
            damping: 0.05,
        }
    }
}

/// The drum position as a second-order follower of the rod. ω_n lies three orders above
/// anything the 50 ms loop sees, so the drum is evaluated in the low-frequency expansion of
/// x_d/x = 1/(1 + 2ζ s/ω_n + s²/ω_n²): x_d = x − (2ζ/ω_n) ẋ − ((1 − 4ζ²)/ω_n²) ẍ.
#[derive(Clone, Debug)]
pub struct WireSensor {
    pub spec: WireSensorScene,
    pub drum_m: f64,
}

impl WireSensor {
    pub fn new(spec: WireSensorScene, x0: f64) -> Self {
        WireSensor { spec, drum_m: x0 }
    }

    /// The drum with the rod at x, moving at v with acceleration a.
    pub fn update(&mut self, x: f64, v: f64, a: f64) {
        let w = 2.0 * std::f64::consts::PI * self.spec.natural_hz;
        let z = self.spec.damping;
        self.drum_m = x - 2.0 * z / w * v - (1.0 - 4.0 * z * z) / (w * w) * a;
    }

    /// The ADC reading (m), quantised over the range.
    pub fn reading(&self) -> f64 {
        let lsb = self.spec.range_m / f64::from(1u32 << self.spec.adc_bits.min(31));
        (self.drum_m.clamp(0.0, self.spec.range_m) / lsb).round() * lsb
    }
}

/// What the loop on the wire reading does.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WireControl {
    /// Eq. (9): u = amplitude (cos 0.5 t + cos 2 t + cos 5 t) from `t_s`, plus a weak
    /// proportional pull `hold_kp` (1/m) towards `center_m` that keeps the integrating
    /// cylinder inside its stroke over the 75 s record.
    Multisine {
        amplitude: f64,
        #[serde(default)]
        t_s: f64,
        #[serde(default = "default_hold")]
        hold_kp: f64,
        center_m: f64,
    },
    /// u = Kp e + Ki ∫e + Kd ė_f on e = r − reading, with a first-order derivative filter and
    /// anti-windup; r is the sum of the reference signals (m).
    Pid {
        kp: f64,
        ki: f64,
        kd: f64,
        #[serde(default = "default_tf")]
        derivative_filter_s: f64,
        reference: Vec<Signal>,
    },
    /// u = Kp (r − reading): the Ziegler–Nichols ultimate-gain experiment.
    P { kp: f64, reference: Vec<Signal> },
}

fn default_hold() -> f64 {
    0.5
}
fn default_tf() -> f64 {
    0.05
}

/// `[wire]` of a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WireScene {
    #[serde(default = "default_joint")]
    pub joint: String,
    #[serde(default)]
    pub sensor: WireSensorScene,
    /// Sample time of the loop and of the recorded data (s): 50 ms (paper Sect. II.a).
    #[serde(default = "default_sample")]
    pub sample_s: f64,
    pub control: WireControl,
}

fn default_joint() -> String {
    "rod".into()
}
fn default_sample() -> f64 {
    0.05
}

impl WireScene {
    /// Checks the loop against the control rate, the run's length and the joint's stroke.
    pub fn validate(&self, control_hz: f64, duration_s: f64, stroke_m: f64) -> Result<(), String> {
        let ticks = self.sample_s * control_hz;
        if !(self.sample_s > 0.0
            && self.sample_s <= duration_s
            && (ticks - ticks.round()).abs() < 1e-9
            && ticks >= 1.0)
        {
            return Err(format!(
                "field `wire.sample_s`: {:?} s is not a whole number of control ticks within the run",
                self.sample_s
            ));
        }
        // The sensor first: its range bounds the positions checked below.
        let s = &self.sensor;
        for (v, f) in [
            (s.range_m, "range_m"),
            (s.natural_hz, "natural_hz"),
            (s.damping, "damping"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "field `wire.sensor.{f}`: must be a positive finite number, got {v}"
                ));
            }
        }
        if s.adc_bits < 1 {
            return Err("field `wire.sensor.adc_bits`: must be at least 1".into());
        }
        // Positions the loop aims at must lie in the stroke and the sensor's range.
        let top = stroke_m.min(self.sensor.range_m);
        let inside = |v: f64| (0.0..=top).contains(&v);
        match &self.control {
            WireControl::Multisine { center_m, .. } if !inside(*center_m) => {
                return Err(format!(
                    "field `wire.control.center_m`: {center_m} m is outside [0, {top}] m"
                ));
            }
            WireControl::Pid { reference, .. } | WireControl::P { reference, .. } => {
                let n = (duration_s * control_hz).round() as usize;
                if let Some(k) = (0..=n).find(|&k| {
                    let t = k as f64 / control_hz;
                    !inside(reference.iter().map(|s| s.value(t)).sum())
                }) {
                    return Err(format!(
                        "field `wire.control.reference`: at t = {:.3} s it leaves [0, {top}] m (the stroke and the sensor's range)",
                        k as f64 / control_hz
                    ));
                }
            }
            _ => {}
        }
        let gains: Vec<f64> = match &self.control {
            WireControl::Multisine {
                amplitude, hold_kp, ..
            } => vec![*amplitude, *hold_kp],
            WireControl::Pid {
                kp,
                ki,
                kd,
                derivative_filter_s,
                ..
            } => {
                vec![*kp, *ki, *kd, *derivative_filter_s]
            }
            WireControl::P { kp, .. } => vec![*kp],
        };
        if gains.iter().any(|g| !(g.is_finite() && *g >= 0.0)) {
            return Err("field `wire.control`: gains and amplitudes must be finite and ≥ 0".into());
        }
        Ok(())
    }
}

/// The loop on the wire reading, updated every `sample_s` with its output held.
#[derive(Clone, Debug)]
pub struct WireLoop {
    pub scene: WireScene,
    pub sensor: WireSensor,
    pub u: f64,
    pub reference_m: f64,
    /// The reading the loop last used (m).
    pub sampled_m: f64,
    integral: f64,
    d_filtered: f64,
    last_e: Option<f64>,
    ticks_per_sample: usize,
    tick: usize,
}

pub const WIRE_COLUMNS: [&str; 4] = ["wire_reading", "wire_sampled", "wire_reference", "wire_u"];

impl WireLoop {
    pub fn new(scene: WireScene, x0: f64, control_hz: f64) -> Self {
        let sensor = WireSensor::new(scene.sensor.clone(), x0);
        WireLoop {
            ticks_per_sample: (scene.sample_s * control_hz).round() as usize,
            sensor,
            scene,
            u: 0.0,
            reference_m: x0,
            sampled_m: x0,
            integral: 0.0,
            d_filtered: 0.0,
            last_e: None,
            tick: 0,
        }
    }

    /// One control tick at t; returns the held valve command.
    pub fn update(&mut self, t: f64) -> f64 {
        let k = self.tick;
        self.tick += 1;
        if !k.is_multiple_of(self.ticks_per_sample) {
            return self.u;
        }
        let h = self.scene.sample_s;
        let y = self.sensor.reading();
        self.sampled_m = y;
        self.u = match &self.scene.control {
            WireControl::Multisine {
                amplitude,
                t_s,
                hold_kp,
                center_m,
            } => {
                self.reference_m = *center_m;
                let tt = t - t_s;
                let ms = if tt >= 0.0 {
                    (0.5 * tt).cos() + (2.0 * tt).cos() + (5.0 * tt).cos()
                } else {
                    0.0
                };
                amplitude * ms + hold_kp * (center_m - y)
            }
            WireControl::P { kp, reference } => {
                self.reference_m = reference.iter().map(|s| s.value(t)).sum();
                kp * (self.reference_m - y)
            }
            WireControl::Pid {
                kp,
                ki,
                kd,
                derivative_filter_s,
                reference,
            } => {
                self.reference_m = reference.iter().map(|s| s.value(t)).sum();
                let e = self.reference_m - y;
                let raw_d = self.last_e.map_or(0.0, |l| (e - l) / h);
                self.last_e = Some(e);
                let a = h / (derivative_filter_s + h);
                self.d_filtered += a * (raw_d - self.d_filtered);
                let unsat = kp * e + ki * (self.integral + e * h) + kd * self.d_filtered;
                let u = unsat.clamp(-1.0, 1.0);
                if u == unsat {
                    self.integral += e * h;
                }
                u
            }
        }
        .clamp(-1.0, 1.0);
        self.u
    }

    pub fn fill_row(&self, row: &mut Vec<f64>) {
        row.extend([
            self.sensor.reading(),
            self.sampled_m,
            self.reference_m,
            self.u,
        ]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drum_lags_a_moving_rod_and_quantises_to_the_adc_step() {
        // Rule: at constant speed the drum lags by 2ζ/ω_n · v; the reading is a multiple of
        // 0.3 m / 4096 within one step of the drum.
        let mut s = WireSensor::new(WireSensorScene::default(), 0.1);
        let v = 0.2;
        s.update(0.15, v, 0.0);
        let lag = 2.0 * 0.05 / (2.0 * std::f64::consts::PI * 900.0) * v;
        assert!((0.15 - s.drum_m - lag).abs() < 1e-12, "{}", s.drum_m);
        let lsb = 0.3 / 4096.0;
        let r = s.reading() / lsb;
        assert!((r - r.round()).abs() < 1e-9 && (s.reading() - s.drum_m).abs() <= 0.5 * lsb);
    }
}
