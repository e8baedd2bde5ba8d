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
            let (sc, model) = scene::load(source, &sets)?;
            let mut sim = Sim::new(&sc, model)?;
            let mut rec = Recording::default();
            let ok = sim.run(&mut rec).is_ok();
            let g = sim
                .controller
                .as_ref()
                .map(|c| c.gains.clone())
                .unwrap_or_default();
            let (e_max, e_rms) = Summary::e_c_from(&rec);
            let dt = 1.0 / sc.rates.control_hz;
            let (mut sum, mut n, mut sat) = (0.0, 0usize, 0usize);
            let mut settled = true;
            for a in &sim.actuators {
                let u = rec.column(&format!("{}_u", a.name));
                for w in u.windows(2) {
                    sum += ((w[1] - w[0]) / dt).powi(2);
                    n += 1;
                }
                sat += u.iter().filter(|v| v.abs() >= 0.999).count();
                let qd = rec.column(&format!("{}_qd", a.name));
                let tail = (sc.rates.control_hz) as usize;
                settled &= qd.len() > tail && qd[qd.len() - tail..].iter().all(|v| v.abs() < 0.02);
            }
            let ticks = rec.rows.len().max(1) * sim.actuators.len().max(1);
            let saturated_fraction = sat as f64 / ticks as f64;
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
                stable: ok && settled && saturated_fraction < 0.01,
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
