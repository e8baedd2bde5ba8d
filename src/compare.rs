//! `boomlab compare`: the paper's experiment (Sect. III.B): the default path under P and state
//! feedback, each with encoder and MEMS feedback, on the same seed.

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
    /// Fraction of ticks with a saturated command.
    #[serde(skip)]
    pub saturated_fraction: f64,
    /// Closed-loop damping eq. (14) predicts from the identified Table I, per joint.
    #[serde(skip)]
    pub predicted_damping: Vec<f64>,
}

/// One path run with `sets` over the base scene: the recording, the finished simulation,
/// whether the loop stayed stable (ran to the end without a blow-up, at rest within 0.02 rad/s
/// in its last second, saturated less than 1 % of the time) and the saturated fraction.
pub fn path_run(source: &SceneSource, sets: &[String]) -> Result<(Recording, Sim, bool, f64)> {
    let (sc, model) = scene::load(source, sets)?;
    let mut sim = Sim::new(&sc, model)?;
    let mut rec = Recording::default();
    let ok = sim.run(&mut rec).is_ok();
    let (mut sat, mut settled) = (0usize, true);
    let tail = sc.rates.control_hz as usize;
    for a in &sim.actuators {
        sat += rec
            .column(&format!("{}_u", a.name))
            .iter()
            .filter(|v| v.abs() >= 0.999)
            .count();
        let qd = rec.column(&format!("{}_qd", a.name));
        settled &= qd.len() > tail && qd[qd.len() - tail..].iter().all(|v| v.abs() < 0.02);
    }
    let frac = sat as f64 / (rec.rows.len().max(1) * sim.actuators.len().max(1)) as f64;
    Ok((rec, sim, ok && settled && frac < 0.01, frac))
}

/// Runs the four configurations with the gain preset `gains` (`tuned` or `paper`).
pub fn compare(
    source: &SceneSource,
    gains: &str,
    table_i: &[JointFigures],
) -> Result<Vec<CompareRow>> {
    let mut rows = Vec::new();
    for controller in ["p", "sfc"] {
        for feedback in ["encoder", "mems"] {
            let sets = vec![
                format!("control.kind=\"{controller}\""),
                format!("control.gains=\"{gains}\""),
                format!("estimation.feedback=\"{feedback}\""),
                format!("estimation.estimators=[\"{feedback}\"]"),
            ];
            let (rec, sim, stable, saturated_fraction) = path_run(source, &sets)?;
            let g = sim
                .controller
                .as_ref()
                .map(|c| c.gains.clone())
                .unwrap_or_default();
            let (e_max, e_rms) = Summary::e_c_from(&rec);
            let dt = 1.0 / sim.scene.rates.control_hz;
            let (mut sum, mut n) = (0.0, 0usize);
            for a in &sim.actuators {
                let u = rec.column(&format!("{}_u", a.name));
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
                saturated_fraction,
                predicted_damping,
            });
        }
    }
    Ok(rows)
}
