//! `boomlab compare`: the paper's experiment (Sect. III.B): the default path under P and state
//! feedback, each with encoder and MEMS feedback, on the same seed.

use std::path::Path;

use serde::Serialize;

use crate::error::Result;
use crate::identify::JointFigures;
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::{Recording, Summary};

#[derive(Clone, Debug, Serialize)]
pub struct CompareRow {
    pub controller: String,
    pub feedback: String,
    pub kp: Vec<f64>,
    pub ka: Vec<f64>,
    pub stable: bool,
    pub e_c_max_m: f64,
    pub e_c_rms_m: f64,
    /// RMS of the valve-command rate over both joints (1/s).
    pub u_rate_rms: f64,
    /// The larger of the joints' valve-command [`chatter`] (the stability test's measure).
    pub u_chatter: f64,
    /// Fraction of ticks with a saturated command.
    #[serde(skip)]
    pub saturated_fraction: f64,
    /// Closed-loop damping eq. (14) predicts from the identified Table I, per joint.
    #[serde(skip)]
    pub predicted_damping: Vec<f64>,
    /// The Ka the acceleration loop of this feedback source takes on the linear model (Kp = 0,
    /// one joint, the identified Table I; [`crate::control::margin`]), per joint.
    pub ka_margin_linear: Vec<Option<f64>>,
}

/// [`crate::control::margin::ka_gain_margin`] per joint for the feedback of a finished run.
fn ka_margins(sim: &Sim, feedback: &str, table_i: &[JointFigures]) -> Vec<Option<f64>> {
    use crate::control::margin::{ka_gain_margin, AccelChain, LoopParts};
    let errors = sim.scene.sensors.errors();
    let chain = if feedback == "encoder" {
        AccelChain::Encoder
    } else {
        AccelChain::Mems {
            bandwidth_hz: errors.accel.bandwidth_hz,
            latency_s: sim.chip_latency_s(),
        }
    };
    sim.actuators
        .iter()
        .zip(table_i)
        .map(|(a, fig)| {
            let parts = LoopParts {
                valve_bandwidth_hz: a.act.cyl.valve.bandwidth_hz,
                valve_damping: a.act.cyl.valve.damping,
                control_hz: sim.scene.rates.control_hz,
                gma_gamma: sim.scene.estimation.gma_gamma,
            };
            ka_gain_margin(fig, &parts, chain)
        })
        .collect()
}

/// Valve-command chatter above which a loop counts as oscillating (a fraction of full command).
///
/// A P loop tracking the default path has 3e-4; the sensor noise that passes into a state-feedback
/// command (Ka times the acceleration noise after the GMA filter and dead zone, Kp times the
/// angle noise) stays below 1e-3; the 9–12 Hz oscillations that state feedback with too much Ka
/// starts while the boom moves give 0.03 to 0.7.
pub const CHATTER_LIMIT: f64 = 0.01;

/// The chatter of a valve-command series sampled at `rate_hz`: the largest RMS, over 0.5 s
/// windows stepped by 0.1 s, of the command less its centred 0.1 s moving average. The moving
/// average keeps what a path or a step asks for (below ≈5 Hz); what is left is oscillation and
/// noise. 0 for a series shorter than one window.
pub fn chatter(u: &[f64], rate_hz: f64) -> f64 {
    let half = ((0.05 * rate_hz).round() as usize).max(1);
    let win = ((0.5 * rate_hz).round() as usize).max(1);
    let step = ((0.1 * rate_hz).round() as usize).max(1);
    if u.len() < win {
        return 0.0;
    }
    let mut cum = Vec::with_capacity(u.len() + 1);
    cum.push(0.0);
    for v in u {
        cum.push(cum.last().unwrap() + v);
    }
    let mut sq = Vec::with_capacity(u.len() + 1);
    sq.push(0.0);
    for (i, v) in u.iter().enumerate() {
        let (a, b) = (i.saturating_sub(half), (i + half + 1).min(u.len()));
        let hp = v - (cum[b] - cum[a]) / (b - a) as f64;
        sq.push(sq.last().unwrap() + hp * hp);
    }
    (0..=u.len() - win)
        .step_by(step)
        .map(|i| ((sq[i + win] - sq[i]) / win as f64).sqrt())
        .fold(0.0, f64::max)
}

/// One path run: the recording, the finished simulation and how it ended, and whether the loop
/// stayed stable.
pub struct PathRun {
    pub rec: Recording,
    pub sim: Sim,
    /// How `Sim::run` ended.
    pub result: Result<()>,
    pub wall_s: f64,
    /// Ran to the end without a blow-up, every valve command's [`chatter`] below
    /// [`CHATTER_LIMIT`], at rest within 0.02 rad/s in its last second, saturated less than 1 %
    /// of the time.
    pub stable: bool,
    /// Fraction of ticks with a saturated command.
    pub saturated_fraction: f64,
}

/// Runs the base scene with `sets` (see [`PathRun`]).
pub fn path_run(source: &SceneSource, sets: &[String]) -> Result<PathRun> {
    let (sc, model) = scene::load(source, sets)?;
    let mut sim = Sim::new(&sc, model)?;
    let mut rec = Recording::default();
    let start = std::time::Instant::now();
    let result = sim.run(&mut rec);
    let wall_s = start.elapsed().as_secs_f64();
    let (mut sat, mut settled, mut quiet) = (0usize, true, true);
    let tail = sc.rates.control_hz as usize;
    for a in &sim.actuators {
        let u = rec.column(&format!("{}_u", a.name));
        sat += u.iter().filter(|v| v.abs() >= 0.999).count();
        quiet &= chatter(&u, sc.rates.control_hz) < CHATTER_LIMIT;
        let qd = rec.column(&format!("{}_qd", a.name));
        settled &= qd.len() > tail && qd[qd.len() - tail..].iter().all(|v| v.abs() < 0.02);
    }
    let frac = sat as f64 / (rec.rows.len().max(1) * sim.actuators.len().max(1)) as f64;
    let stable = result.is_ok() && quiet && settled && frac < 0.01;
    Ok(PathRun {
        rec,
        sim,
        result,
        wall_s,
        stable,
        saturated_fraction: frac,
    })
}

/// A per-joint gain table as a TOML inline table, `{lift = …, tilt = …}`.
pub fn gain_table<'a>(gains: impl IntoIterator<Item = (&'a String, f64)>) -> String {
    let parts: Vec<String> = gains
        .into_iter()
        .map(|(j, g)| format!("{j} = {g}"))
        .collect();
    format!("{{{}}}", parts.join(", "))
}

/// The scene overrides for a path run with controller `kind`, feedback `feedback` (the only
/// estimator run) and the gain tables `kp`, `ka`.
pub fn path_sets(sets: &[String], kind: &str, feedback: &str, kp: &str, ka: &str) -> Vec<String> {
    let mut s = sets.to_vec();
    s.extend([
        format!("control.kind=\"{kind}\""),
        "control.gains=\"custom\"".to_string(),
        format!("control.kp={kp}"),
        format!("control.ka={ka}"),
        format!("estimation.feedback=\"{feedback}\""),
        format!("estimation.estimators=[\"{feedback}\"]"),
    ]);
    s
}

/// The Kp multiples of the P limits and the Ka values of [`envelope`].
pub const ENVELOPE_KP_FACTORS: [f64; 6] = [1.0, 1.3, 1.6, 2.0, 2.5, 3.0];
pub const ENVELOPE_KA: [f64; 8] = [0.0, 0.003, 0.006, 0.009, 0.012, 0.016, 0.02, 0.025];

/// One run of the envelope grid.
#[derive(Clone, Debug, Serialize)]
pub struct EnvelopeCell {
    pub feedback: String,
    /// Kp on each joint as a multiple of its P stability limit (the `tuned` preset's).
    pub kp_factor: f64,
    /// Ka on both joints.
    pub ka: f64,
    pub stable: bool,
    pub e_c_max_m: f64,
}

/// What state feedback can give on the default path independent of a tuning rule's margins:
/// for each feedback source, SFC with Kp at [`ENVELOPE_KP_FACTORS`] times the P limits that
/// `tune` found and each Ka of [`ENVELOPE_KA`] on both joints, whether the run is stable (see
/// [`path_run`]) and its max e_c.
pub fn envelope(source: &SceneSource) -> Result<Vec<EnvelopeCell>> {
    let tuned = crate::control::tuned_gains().map_err(crate::error::Error::Input)?;
    let mut cells = Vec::new();
    for (feedback, joints) in &tuned {
        for f in ENVELOPE_KP_FACTORS {
            let kp = gain_table(joints.iter().map(|(j, g)| (j, f * g.p_kp_limit)));
            for ka in ENVELOPE_KA {
                let ka_t = gain_table(joints.keys().map(|j| (j, ka)));
                let sets = path_sets(&[], "sfc", feedback, &kp, &ka_t);
                let run = path_run(source, &sets)?;
                let (e_max, _) = Summary::e_c_from(&run.rec);
                cells.push(EnvelopeCell {
                    feedback: feedback.clone(),
                    kp_factor: f,
                    ka,
                    stable: run.stable,
                    e_c_max_m: e_max.unwrap_or(f64::NAN),
                });
            }
        }
    }
    Ok(cells)
}

/// Runs the four configurations with the gain preset `gains` (`tuned` or `paper`).
///
/// With `out`, each run's `telemetry.csv`, `sensors.csv` and `summary.json` are written to
/// `out/<controller>_<feedback>/`. `base_sets` apply to the scene before each configuration's
/// own (controller, gains, feedback).
pub fn compare(
    source: &SceneSource,
    gains: &str,
    table_i: &[JointFigures],
    out: Option<&Path>,
    base_sets: &[String],
) -> Result<Vec<CompareRow>> {
    let mut rows = Vec::new();
    for controller in ["p", "sfc"] {
        for feedback in ["encoder", "mems"] {
            // The base scene's own P gains would replace the preset's: cleared before the
            // caller's sets, so that a gain set there does replace the preset's.
            let mut sets = vec!["control.kp={}".to_string()];
            sets.extend_from_slice(base_sets);
            sets.extend([
                format!("name=\"compare_{controller}_{feedback}\""),
                format!("control.kind=\"{controller}\""),
                format!("control.gains=\"{gains}\""),
                format!("estimation.feedback=\"{feedback}\""),
                format!("estimation.estimators=[\"{feedback}\"]"),
            ]);
            let run = path_run(source, &sets)?;
            if let Some(dir) = out {
                let summary = crate::run::summarize(&run.sim, &run.rec, &run.result, run.wall_s);
                let dir = dir.join(format!("{controller}_{feedback}"));
                crate::run::write_outputs(&dir, &run.rec, &summary)?;
            }
            let PathRun {
                rec,
                sim,
                stable,
                saturated_fraction,
                ..
            } = run;
            let g = sim
                .controller
                .as_ref()
                .map(|c| c.gains.clone())
                .unwrap_or_default();
            let (e_max, e_rms) = Summary::e_c_from(&rec);
            let dt = 1.0 / sim.scene.rates.control_hz;
            let (mut sum, mut n, mut u_chatter) = (0.0, 0usize, 0.0f64);
            for a in &sim.actuators {
                let u = rec.column(&format!("{}_u", a.name));
                u_chatter = u_chatter.max(chatter(&u, sim.scene.rates.control_hz));
                for w in u.windows(2) {
                    sum += ((w[1] - w[0]) / dt).powi(2);
                    n += 1;
                }
            }
            let predicted_damping = g
                .iter()
                .zip(table_i)
                .map(|(g, t)| {
                    (2.0 * t.delta_n + g.ka * t.k_qa_rad_s * t.omega_n_rad_s)
                        / (2.0 * (1.0 + g.kv * t.k_qa_rad_s).sqrt())
                })
                .collect();
            rows.push(CompareRow {
                controller: controller.into(),
                feedback: feedback.into(),
                kp: g.iter().map(|g| g.kp).collect(),
                ka: g.iter().map(|g| g.ka).collect(),
                stable,
                e_c_max_m: e_max.unwrap_or(f64::NAN),
                e_c_rms_m: e_rms.unwrap_or(f64::NAN),
                u_rate_rms: (sum / n.max(1) as f64).sqrt(),
                u_chatter,
                saturated_fraction,
                predicted_damping,
                ka_margin_linear: ka_margins(&sim, feedback, table_i),
            });
        }
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Rule: chatter keeps what a path asks for and measures what oscillates: a path-like command
    // (a rest-to-rest quintic of 0.3 over 3.25 s) scores below 1e-4, a 10 Hz sine of amplitude
    // 0.02 riding on it scores its RMS 0.0141 within 5 % (the 0.1 s average cancels one period).
    #[test]
    fn chatter_separates_oscillation_from_the_commanded_motion() {
        let rate = 500.0;
        let path: Vec<f64> = (0..(5.0 * rate) as usize)
            .map(|k| {
                let t = k as f64 / rate;
                0.3 * crate::control::quintic(((t - 0.5) / 3.25).clamp(0.0, 1.0)).0
            })
            .collect();
        assert!(chatter(&path, rate) < 1e-4, "{}", chatter(&path, rate));
        let shaken: Vec<f64> = path
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.02 * (std::f64::consts::TAU * 10.0 * k as f64 / rate).sin())
            .collect();
        let c = chatter(&shaken, rate);
        assert!((c / (0.02 / 2f64.sqrt()) - 1.0).abs() < 0.05, "{c}");
        assert_eq!(chatter(&shaken[..100], rate), 0.0);
    }
}
