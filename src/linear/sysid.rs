//! ARX identification from the draw-wire record and Ziegler–Nichols tuning
//! (`../shared/seeds/001_…`, REFERENCE §3): `boomlab sysid` and `boomlab tune-zn`.
//!
//! The model is A(q) y(k) = B(q) u(k) + e(k) with A = 1 + a_1 q⁻¹ + … + a_na q⁻na and
//! B = b_1 q^-nk + … (nb terms), fitted by least squares on the first half of the record; the
//! fit on the second half is the toolbox's "best fit", 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖) with ŷ the
//! model simulated from the measured input. y is the wire reading in metres, u the valve
//! command (−1…1), so gains are in 1/m.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::wire::WireControl;
use crate::error::{Error, Result};
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::Recording;

#[derive(Clone, Debug, Serialize)]
pub struct Arx {
    /// a_1 … a_na (A's leading 1 left out).
    pub a: Vec<f64>,
    /// b_1 … b_nb, the first multiplying u(k − nk).
    pub b: Vec<f64>,
    pub nk: usize,
    /// Sample time (s).
    pub ts: f64,
}

impl Arx {
    /// One-step prediction of y(k) from the past (zero before the record).
    fn regress(&self, y: &[f64], u: &[f64], k: usize) -> f64 {
        let mut v = 0.0;
        for (i, a) in self.a.iter().enumerate() {
            if k > i {
                v -= a * y[k - 1 - i];
            }
        }
        for (i, b) in self.b.iter().enumerate() {
            let lag = self.nk + i;
            if k >= lag {
                v += b * u[k - lag];
            }
        }
        v
    }

    /// The model simulated from input u, started on the first `na` measured outputs.
    pub fn simulate(&self, u: &[f64], y0: &[f64]) -> Vec<f64> {
        let mut y = Vec::with_capacity(u.len());
        for k in 0..u.len() {
            if k < self.a.len() && k < y0.len() {
                y.push(y0[k]);
            } else {
                let v = self.regress(&y, u, k);
                y.push(v);
            }
        }
        y
    }

    /// The closed loop y = G C (r − y) with a discrete PID at the model's rate (the same law as
    /// the wire loop: filtered derivative, anti-windup, output within ±1), started at rest at y0.
    pub fn closed_loop(&self, pid: &Pid, r: &[f64], y0: f64) -> Vec<f64> {
        let n = r.len();
        let (mut y, mut u) = (vec![y0; n], vec![0.0; n]);
        // Deviation variables around the initial rest point: the model's DC level is y0 at u = 0.
        let mut yd = vec![0.0; n];
        let mut state = PidState::default();
        for k in 0..n {
            if k > 0 {
                yd[k] = self.regress(&yd, &u, k);
            }
            y[k] = yd[k] + y0;
            u[k] = state.step(pid, r[k] - y[k], self.ts);
        }
        y
    }
}

/// PID gains of the wire loop (1/m, 1/(m s), s/m) and its derivative filter (s).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Pid {
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    pub tf: f64,
}

#[derive(Default)]
struct PidState {
    integral: f64,
    d: f64,
    last: Option<f64>,
}

impl PidState {
    fn step(&mut self, g: &Pid, e: f64, h: f64) -> f64 {
        let raw = self.last.map_or(0.0, |l| (e - l) / h);
        self.last = Some(e);
        self.d += h / (g.tf + h) * (raw - self.d);
        let unsat = g.kp * e + g.ki * (self.integral + e * h) + g.kd * self.d;
        let u = unsat.clamp(-1.0, 1.0);
        if u == unsat {
            self.integral += e * h;
        }
        u
    }
}

/// Normalised fit (%): 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖).
pub fn fit_percent(y: &[f64], yhat: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let num: f64 = y.iter().zip(yhat).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = y.iter().map(|a| (a - mean).powi(2)).sum();
    100.0 * (1.0 - (num / den).sqrt())
}

/// Least-squares ARX fit.
pub fn fit_arx(u: &[f64], y: &[f64], na: usize, nb: usize, nk: usize, ts: f64) -> Result<Arx> {
    let start = na.max(nk + nb - 1);
    let n = y.len();
    if n <= start + na + nb {
        return Err(Error::Input(
            "sysid: too few samples for the ARX orders".into(),
        ));
    }
    let mean_u = u.iter().sum::<f64>() / u.len() as f64;
    if u.iter().all(|v| (v - mean_u).abs() < 1e-12) {
        return Err(Error::Input(
            "sysid: the input is constant: the data cannot identify a model".into(),
        ));
    }
    let rows = n - start;
    let phi = DMatrix::from_fn(rows, na + nb, |r, c| {
        let k = start + r;
        if c < na {
            -y[k - 1 - c]
        } else {
            u[k - nk - (c - na)]
        }
    });
    let target = DVector::from_iterator(rows, (start..n).map(|k| y[k]));
    let svd = phi.svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if !(smin > 1e-10 * smax) {
        return Err(Error::Input(
            "sysid: the data do not excite the model (singular regression)".into(),
        ));
    }
    let theta = svd
        .solve(&target, 1e-12)
        .map_err(|e| Error::Input(format!("sysid: {e}")))?;
    Ok(Arx {
        a: theta.iter().take(na).copied().collect(),
        b: theta.iter().skip(na).copied().collect(),
        nk,
        ts,
    })
}

/// Normalised correlation r_xy(τ) / √(r_xx(0) r_yy(0)) for τ = 0..=max_lag (x leads).
fn xcorr(x: &[f64], y: &[f64], max_lag: usize) -> Vec<f64> {
    let mx = x.iter().sum::<f64>() / x.len() as f64;
    let my = y.iter().sum::<f64>() / y.len() as f64;
    let n = x.len().min(y.len());
    let sx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    (0..=max_lag)
        .map(|tau| {
            (tau..n)
                .map(|k| (x[k] - mx) * (y[k - tau] - my))
                .sum::<f64>()
                / (sx * sy).sqrt()
        })
        .collect()
}

#[derive(Clone, Debug, Serialize)]
pub struct Identification {
    pub arx: Arx,
    pub fit_percent: f64,
    pub samples: usize,
    pub estimation_samples: usize,
    /// Residual (one-step prediction error) autocorrelation, lags 1..=25, on the validation half.
    pub residual_autocorr: Vec<f64>,
    /// Cross-correlation of the residual with the input, lags 0..=25.
    pub residual_input_xcorr: Vec<f64>,
    /// The 99 % bound 2.576 / √N.
    pub bound_99: f64,
    /// The record (for plots): u and y at the sample instants.
    #[serde(skip)]
    pub u: Vec<f64>,
    #[serde(skip)]
    pub y: Vec<f64>,
}

/// Runs a wire scene and returns the named columns at the loop's sample instants.
fn run_sampled(
    scene: &crate::scene::Scene,
    model: crate::model::MachineModel,
    cols: &[&str],
) -> Result<Vec<Vec<f64>>> {
    let w = scene
        .wire
        .as_ref()
        .ok_or_else(|| Error::Input("not a draw-wire scene (no [wire] table)".into()))?;
    let step = (w.sample_s * scene.rates.control_hz).round() as usize;
    let mut sim = Sim::new(scene, model)?;
    let mut rec = Recording::default();
    sim.run(&mut rec)?;
    Ok(cols
        .iter()
        .map(|c| {
            let i = rec.index(c).expect("wire column");
            rec.rows.iter().step_by(step).map(|r| r[i]).collect()
        })
        .collect())
}

/// An identification record at the sample instants.
#[derive(Clone, Debug)]
pub struct Record {
    /// The valve command held after each sample (excitation + hold).
    pub u: Vec<f64>,
    /// The reading the loop used (m).
    pub y: Vec<f64>,
    pub ts: f64,
    /// The multisine's weak hold: u = excitation + hold_kp (center − y).
    pub hold_kp: f64,
    pub center_m: f64,
}

impl Record {
    /// The excitation alone.
    pub fn excitation(&self) -> Vec<f64> {
        self.u
            .iter()
            .zip(&self.y)
            .map(|(u, y)| u - self.hold_kp * (self.center_m - y))
            .collect()
    }
}

/// Runs a wire scene and returns its record at the sample instants: y the reading the loop
/// used, u the command it then held.
pub fn record(source: &SceneSource, sets: &[String]) -> Result<Record> {
    let (scene, model) = scene::load(source, sets)?;
    let Some(w) = &scene.wire else {
        return Err(Error::Input(format!(
            "{}: not a draw-wire scene (no [wire] table)",
            source.path.display()
        )));
    };
    let (hold_kp, center_m) = match &w.control {
        WireControl::Multisine {
            hold_kp, center_m, ..
        } => (*hold_kp, *center_m),
        _ => {
            return Err(Error::Input(format!(
                "{}: field `wire.control`: identification needs kind = \"multisine\"",
                source.path.display()
            )))
        }
    };
    let ts = w.sample_s;
    let mut c = run_sampled(&scene, model, &["wire_u", "wire_sampled"])?;
    Ok(Record {
        y: c.pop().expect("two columns"),
        u: c.pop().expect("two columns"),
        ts,
        hold_kp,
        center_m,
    })
}

/// ARX(na, nb, nk) on the first half of the record, validated on the second: the model
/// simulated in the record's own experiment, its output (not the drive's) closing the weak
/// hold loop, from the measured excitation. (Fed the measured total command open loop, an
/// integrating model drifts wherever its gain differs from the drive's: on the symmetric
/// drive that still gives 99.9 %, on the single-rod one −209 %.)
pub fn identify(rec: &Record, na: usize, nb: usize, nk: usize) -> Result<Identification> {
    let (u, y, ts) = (&rec.u, &rec.y, rec.ts);
    let n = y.len();
    let half = n / 2;
    let arx = fit_arx(&u[..half], &y[..half], na, nb, nk, ts)?;
    let exc = rec.excitation();
    let (ev, yv, uv) = (&exc[half..], &y[half..], &u[half..]);
    let m = yv.len();
    // Deviation from the half's start; the model's state starts from the measured past.
    let y0 = yv[0];
    let c0 = rec.center_m - y0;
    let yd: Vec<f64> = yv.iter().map(|v| v - y0).collect();
    let (mut ys, mut us) = (vec![0.0; m], vec![0.0; m]);
    for k in 0..m {
        ys[k] = if k < na {
            yd[k]
        } else {
            arx.regress(&ys, &us, k)
        };
        us[k] = if k < na {
            uv[k]
        } else {
            ev[k] + rec.hold_kp * (c0 - ys[k])
        };
    }
    let yhat: Vec<f64> = ys.iter().map(|v| v + y0).collect();
    let fit = fit_percent(yv, &yhat);
    let resid: Vec<f64> = (na..m).map(|k| yd[k] - arx.regress(&yd, uv, k)).collect();
    let auto = xcorr(&resid, &resid, 25)[1..].to_vec();
    let cross = xcorr(&resid, &uv[na..], 25);
    Ok(Identification {
        fit_percent: fit,
        samples: n,
        estimation_samples: half,
        residual_autocorr: auto,
        residual_input_xcorr: cross,
        bound_99: 2.576 / (resid.len() as f64).sqrt(),
        u: u.to_vec(),
        y: y.to_vec(),
        arx,
    })
}

/// The ultimate gain and period of a discrete model under P control: the smallest K at which
/// a root of A(z) + K B(z) reaches the unit circle, and 2π Ts / its angle.
pub fn ultimate_on_model(arx: &Arx) -> Option<(f64, f64)> {
    let max_root = |k: f64| -> (f64, f64) {
        // z^n + c_1 z^(n−1) + … + c_n, c_i = a_i + K b_(i − nk + 1).
        let n = arx.a.len().max(arx.nk + arx.b.len() - 1);
        let mut c = vec![0.0; n];
        for (i, a) in arx.a.iter().enumerate() {
            c[i] += a;
        }
        for (i, b) in arx.b.iter().enumerate() {
            c[arx.nk + i - 1] += k * b;
        }
        let comp = DMatrix::from_fn(n, n, |r, col| {
            if r == 0 {
                -c[col]
            } else if col + 1 == r {
                1.0
            } else {
                0.0
            }
        });
        comp.complex_eigenvalues()
            .iter()
            .map(|z| (z.norm(), z.im.atan2(z.re).abs()))
            .fold((0.0, 0.0), |m, z| if z.0 > m.0 { z } else { m })
    };
    // The first stable gain: an (almost) integrating model may be marginal at K → 0.
    let mut lo = 1e-6;
    while max_root(lo).0 >= 1.0 {
        lo *= 1.5;
        if lo > 1e9 {
            return None;
        }
    }
    let mut hi = lo;
    while max_root(hi).0 < 1.0 {
        hi *= 1.5;
        if hi > 1e9 {
            return None;
        }
    }
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if max_root(mid).0 < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (_, angle) = max_root(hi);
    Some((hi, 2.0 * std::f64::consts::PI * arx.ts / angle.max(1e-12)))
}

/// A P-controlled step on the simulated drive through the wire loop: the error after the
/// step, sampled at the loop rate.
fn p_step_error(source: &SceneSource, sets: &[String], kp: f64) -> Result<(Vec<f64>, f64)> {
    let (mut scene, model) = scene::load(source, sets)?;
    let Some(w) = scene.wire.as_mut() else {
        return Err(Error::Input("tune-zn: not a draw-wire scene".into()));
    };
    let center = match &w.control {
        WireControl::Multisine { center_m, .. } => *center_m,
        _ => 0.125,
    };
    w.control = WireControl::P {
        kp,
        reference: vec![
            crate::scene::Signal::Constant { value: center },
            crate::scene::Signal::Step {
                t_s: 1.0,
                value: 0.01,
                duration_s: None,
            },
        ],
    };
    scene.duration_s = 40.0;
    let ts = w.sample_s;
    let c = run_sampled(&scene, model, &["wire_reference", "wire_sampled"])?;
    Ok((c[0].iter().zip(&c[1]).map(|(r, y)| r - y).collect(), ts))
}

/// Whether a P loop's error still oscillates without decay in the last quarter of the record:
/// the RMS of its swing about the mean there against the quarter before.
fn growth(e: &[f64]) -> f64 {
    let q = e.len() / 4;
    let rms = |s: &[f64]| {
        let m = s.iter().sum::<f64>() / s.len() as f64;
        (s.iter().map(|v| (v - m).powi(2)).sum::<f64>() / s.len() as f64).sqrt()
    };
    rms(&e[3 * q..]) / rms(&e[2 * q..3 * q]).max(1e-12)
}

/// The ultimate gain and period on the simulated drive: bisection on Kp for the boundary
/// between a decaying and a sustained (or growing) oscillation of the step error, the period
/// from the zero crossings at the boundary.
pub fn ultimate_on_drive(source: &SceneSource, sets: &[String], guess: f64) -> Result<(f64, f64)> {
    let unstable = |k: f64| -> Result<bool> {
        let (e, _) = p_step_error(source, sets, k)?;
        // Sustained: not decaying, and larger than the ADC's ±1-count limit cycle (5 % of
        // the 10 mm step, ≈ 7 counts).
        let q = e.len() / 4;
        let m = e[3 * q..].iter().sum::<f64>() / (e.len() - 3 * q) as f64;
        let swing = (e[3 * q..].iter().map(|v| (v - m).powi(2)).sum::<f64>()
            / (e.len() - 3 * q) as f64)
            .sqrt();
        Ok(!e.iter().all(|v| v.is_finite()) || (growth(&e) >= 0.98 && swing > 5e-4))
    };
    let (mut lo, mut hi) = (0.2 * guess, 5.0 * guess);
    if unstable(lo)? || !unstable(hi)? {
        return Err(Error::Input(format!(
            "tune-zn: no stability boundary between Kp {lo:.3} and {hi:.3} on the drive"
        )));
    }
    for _ in 0..14 {
        let mid = (lo * hi).sqrt();
        if unstable(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let (e, ts) = p_step_error(source, sets, hi)?;
    let tail = &e[e.len() / 2..];
    let m = tail.iter().sum::<f64>() / tail.len() as f64;
    let crossings: Vec<usize> = (1..tail.len())
        .filter(|&k| (tail[k - 1] - m) < 0.0 && (tail[k] - m) >= 0.0)
        .collect();
    let period = if crossings.len() >= 2 {
        (crossings[crossings.len() - 1] - crossings[0]) as f64 * ts / (crossings.len() - 1) as f64
    } else {
        f64::NAN
    };
    Ok((hi, period))
}

/// One row of Table 1: the gains of a controller type (Ki = Kp/Ti, Kd = Kp·Td; 0 without).
#[derive(Clone, Debug, Serialize)]
pub struct ZnGains {
    pub controller: &'static str,
    pub kp: f64,
    pub ti_s: Option<f64>,
    pub td_s: Option<f64>,
    pub ki: f64,
    pub kd: f64,
}

/// Table 1 of the paper (its printed constants) for an ultimate gain and period.
pub fn zn_table(kcr: f64, tcr: f64) -> Vec<ZnGains> {
    let row = |controller, kp: f64, ti_s: Option<f64>, td_s: Option<f64>| ZnGains {
        controller,
        kp,
        ti_s,
        td_s,
        ki: ti_s.map_or(0.0, |ti| kp / ti),
        kd: td_s.map_or(0.0, |td| kp * td),
    };
    vec![
        row("P", 0.5 * kcr, None, None),
        row("PI", 0.45 * kcr, Some(0.85 * tcr), None),
        row("PD", 0.8 * kcr, None, Some(0.12 * tcr)),
        row("PID", 0.6 * kcr, Some(0.5 * tcr), Some(0.12 * tcr)),
    ]
}

/// Runs a wire scene's closed loop and returns (reference, reading) at the sample instants.
pub fn closed_loop_record(source: &SceneSource, sets: &[String]) -> Result<(Vec<f64>, Vec<f64>)> {
    let (scene, model) = scene::load(source, sets)?;
    let mut c = run_sampled(&scene, model, &["wire_reference", "wire_sampled"])?;
    let y = c.pop().expect("two columns");
    Ok((c.pop().expect("two columns"), y))
}

/// A wire loop's PID gains, for the ARX-model twin of a closed-loop scene.
pub fn pid_of(control: &WireControl) -> Option<Pid> {
    match control {
        WireControl::Pid {
            kp,
            ki,
            kd,
            derivative_filter_s,
            ..
        } => Some(Pid {
            kp: *kp,
            ki: *ki,
            kd: *kd,
            tf: *derivative_filter_s,
        }),
        _ => None,
    }
}

/// How well the ARX model in the same PID loop reproduces a closed-loop scene on the drive:
/// (fit % of the model's output to the drive's reading, reference, drive, model).
pub fn closed_loop_agreement(
    arx: &Arx,
    source: &SceneSource,
    sets: &[String],
) -> Result<(f64, Vec<f64>, Vec<f64>, Vec<f64>)> {
    let (scene, _) = scene::load(source, sets)?;
    let pid = scene
        .wire
        .as_ref()
        .and_then(|w| pid_of(&w.control))
        .ok_or_else(|| {
            Error::Input(format!(
                "{}: field `wire.control`: not a PID loop",
                source.path.display()
            ))
        })?;
    let (r, y) = closed_loop_record(source, sets)?;
    let y_arx = arx.closed_loop(&pid, &r, y[0]);
    Ok((fit_percent(&y, &y_arx), r, y, y_arx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_recovers_a_known_arx_model() {
        // Rule: noise-free data from an ARX(2,2,1) system give back its coefficients.
        let truth = Arx {
            a: vec![-1.5, 0.7],
            b: vec![0.5, 0.25],
            nk: 1,
            ts: 0.05,
        };
        let u: Vec<f64> = (0..400)
            .map(|k| ((k as f64) * 0.37).sin() + ((k as f64) * 1.3).cos())
            .collect();
        let y = truth.simulate(&u, &[]);
        let got = fit_arx(&u, &y, 2, 2, 1, 0.05).unwrap();
        for (g, t) in got.a.iter().zip(&truth.a).chain(got.b.iter().zip(&truth.b)) {
            assert!((g - t).abs() < 1e-9, "{g} vs {t}");
        }
        assert!(fit_percent(&y, &got.simulate(&u, &[])) > 99.999);
    }

    #[test]
    fn a_constant_input_cannot_identify_a_model() {
        // Rule: bad data is refused with a clear message, not a meaningless fit.
        let u = vec![0.3; 200];
        let y: Vec<f64> = (0..200).map(|k| k as f64 * 1e-3).collect();
        let e = fit_arx(&u, &y, 4, 4, 1, 0.05).unwrap_err().to_string();
        assert!(e.contains("constant"), "{e}");
    }

    #[test]
    fn ultimate_gain_of_an_integrator_with_delay() {
        // Rule: y(k) = 0.99 y(k−1) + g u(k−1) under P control has the root z = 0.99 − K g,
        // which reaches −1 at K = 1.99/g, with the period of two samples.
        let leaky = Arx {
            a: vec![-0.99],
            b: vec![0.1],
            nk: 1,
            ts: 0.05,
        };
        let (k, t) = ultimate_on_model(&leaky).unwrap();
        assert!((k - 19.9).abs() < 1e-6, "{k}");
        assert!((t - 0.1).abs() < 1e-9, "{t}");
    }
}
