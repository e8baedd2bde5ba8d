//! Output at the edge: the loop emits one record per control tick into a [`Sink`]; sinks write
//! CSV, keep the run in memory, or discard it.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::estimation::EstimatorKind;

mod channel;

pub use channel::{Channel, Columns, CylinderSignal, Quantity};

/// Receives the telemetry of a run: the column layout once, then one row per control tick.
pub trait Sink {
    fn begin(&mut self, columns: &Columns) -> Result<()>;
    fn row(&mut self, values: &[f64]) -> Result<()>;
    /// The `sensors.csv` columns (called once, after `begin`, when the run has sensors).
    fn begin_sensors(&mut self, _columns: &[String]) -> Result<()> {
        Ok(())
    }
    /// One `sensors.csv` row per control tick.
    fn sensor_row(&mut self, _values: &[f64]) -> Result<()> {
        Ok(())
    }
    /// Whether the sink uses rows at all (a headless run skips building them).
    fn wants_rows(&self) -> bool {
        true
    }
}

/// Discards everything (benchmarks, sweeps).
pub struct NullSink;

impl Sink for NullSink {
    fn begin(&mut self, _: &Columns) -> Result<()> {
        Ok(())
    }
    fn row(&mut self, _: &[f64]) -> Result<()> {
        Ok(())
    }
    fn wants_rows(&self) -> bool {
        false
    }
}

/// Keeps the whole run in memory, by row: the telemetry and, if any, the sensor table.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub columns: Vec<String>,
    /// The channel of each column (empty for the sensor table).
    pub channels: Vec<Channel>,
    pub rows: Vec<Vec<f64>>,
    pub sensors: Option<Box<Recording>>,
}

impl Sink for Recording {
    fn begin(&mut self, columns: &Columns) -> Result<()> {
        self.columns = columns.names.clone();
        self.channels = columns.channels.clone();
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        self.rows.push(values.to_vec());
        Ok(())
    }
    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        self.sensors = Some(Box::new(Recording {
            columns: columns.to_vec(),
            ..Default::default()
        }));
        Ok(())
    }
    fn sensor_row(&mut self, values: &[f64]) -> Result<()> {
        if let Some(s) = &mut self.sensors {
            s.rows.push(values.to_vec());
        }
        Ok(())
    }
}

impl Recording {
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// One column as a vector; panics on an unknown name (a test or internal error).
    pub fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .index(name)
            .unwrap_or_else(|| panic!("no telemetry column `{name}` in {:?}", self.columns));
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// The column of a channel, if the run has it.
    pub fn channel(&self, ch: Channel) -> Option<usize> {
        self.channels.iter().position(|c| *c == ch)
    }

    /// A channel's values over the run; panics if the run has no such channel (an internal
    /// error: the experiment asked for a quantity its scene does not log).
    pub fn series(&self, ch: Channel) -> Vec<f64> {
        self.try_series(ch)
            .unwrap_or_else(|| panic!("no telemetry channel {ch:?} in {:?}", self.columns))
    }

    /// A channel's values over the run, if the run has the channel.
    pub fn try_series(&self, ch: Channel) -> Option<Vec<f64>> {
        self.channel(ch)
            .map(|i| self.rows.iter().map(|r| r[i]).collect())
    }

    /// Writes the recording as CSV: a header row, then one row per tick, numbers in Rust's
    /// shortest round-trip form (so the same run gives the same bytes).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let file = std::fs::File::create(path).map_err(|e| Error::io(path, e))?;
        let mut w = std::io::BufWriter::new(file);
        let io = |e: std::io::Error| Error::io(path, e);
        writeln!(w, "{}", self.columns.join(",")).map_err(io)?;
        let mut line = String::with_capacity(16 * self.columns.len());
        for row in &self.rows {
            line.clear();
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{v}");
            }
            line.push('\n');
            w.write_all(line.as_bytes()).map_err(io)?;
        }
        w.flush().map_err(io)
    }
}

/// Per-joint figures of a run, in `summary.json`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct JointSummary {
    pub q_start_rad: f64,
    pub q_end_rad: f64,
    pub q_min_rad: f64,
    pub q_max_rad: f64,
    pub qd_max_abs_rad_s: f64,
    /// Present for actuated joints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u_max_abs: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pa_max_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub pb_max_pa: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cyl_force_max_abs_n: Option<f64>,
    /// Path runs: max and RMS of the joint error q_ref − q (rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_err_max_rad: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub q_err_rms_rad: Option<f64>,
    /// Each estimator's estimate of the joint (by estimator name) and what the controller
    /// received (`feedback`), against the true motion.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub estimates: std::collections::BTreeMap<String, EstimateSummary>,
}

/// The longest delay looked for between an acceleration estimate and the truth (s).
pub const MAX_ESTIMATE_LAG_S: f64 = 0.1;

/// How well one source estimates a joint's rate and acceleration over a run: the RMS errors,
/// and the acceleration's error split into its delay and the residual once the delay is taken
/// out ([`crate::numerics::delay::lag_and_residual`], delays up to 0.1 s).
#[derive(Clone, Debug, Default, Serialize)]
pub struct EstimateSummary {
    pub qd_err_rms_rad_s: f64,
    pub qdd_err_rms_rad_s2: f64,
    pub qdd_lag_s: f64,
    pub qdd_residual_rms_rad_s2: f64,
}

impl EstimateSummary {
    /// From the true and estimated rate and acceleration, sampled every `dt` s.
    pub fn of(qd: &[f64], qdd: &[f64], qd_est: &[f64], qdd_est: &[f64], dt: f64) -> Option<Self> {
        let rms = |a: &[f64], b: &[f64]| {
            (a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt()
        };
        let max_shift = (MAX_ESTIMATE_LAG_S / dt).round() as usize;
        let (lag, residual) = crate::numerics::delay::lag_and_residual(qdd, qdd_est, max_shift)?;
        Some(EstimateSummary {
            qd_err_rms_rad_s: rms(qd, qd_est),
            qdd_err_rms_rad_s2: rms(qdd, qdd_est),
            qdd_lag_s: lag * dt,
            qdd_residual_rms_rad_s2: residual,
        })
    }
}

/// e_c over one path segment.
#[derive(Clone, Debug, Serialize)]
pub struct SegmentSummary {
    pub t_start_s: f64,
    pub t_end_s: f64,
    pub e_c_max_m: f64,
    pub e_c_rms_m: f64,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub scene: String,
    pub seed: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub realtime_factor: f64,
    pub status: String,
    pub error: Option<String>,
    pub control_ticks: usize,
    pub physics_steps: u64,
    /// Tracking error e_c (eq. 22) of a path run: max and RMS over the run (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_c_max_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_c_rms_m: Option<f64>,
    /// Path runs with actuated joints: the stability test of `tune` and `compare` (no
    /// blow-up, every valve command's chatter below 0.01, every joint at rest within
    /// 0.02 rad/s in the last second, commands saturated in less than 1 % of the ticks), the
    /// largest chatter and the saturated fraction.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stable: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u_chatter_max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub saturated_fraction: Option<f64>,
    /// Path runs: e_c per segment.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub segments: Vec<SegmentSummary>,
    pub joints: std::collections::BTreeMap<String, JointSummary>,
    /// Linear-drive runs: the reference sensor's final position against the set point (m,
    /// signed), whether the set-point compensation was on, and the integrals of eq. (1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_error_m: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compensation: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub h_a_m_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub h_b_m_s: Option<f64>,
    /// The model's final set point x of eq. (2) (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corrected_set_point_m: Option<f64>,
    /// Machines with compliant joints: each hinge's spring and its deflection over the run.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub compliance: std::collections::BTreeMap<String, ComplianceSummary>,
    /// Machines with compliant joints: the linearised machine's frequencies at the initial
    /// equilibrium (Hz, ascending).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub modes_hz: Vec<f64>,
}

/// A compliant joint's spring, as built, and its deflection over the run.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ComplianceSummary {
    /// N m/rad (N/m), and N m s/rad (N s/m).
    pub stiffness: f64,
    pub damping: f64,
    /// The clamped mode (every other coordinate held at the initial pose): frequency (Hz)
    /// and damping ratio, the figures `compliance.<joint>` sets.
    pub clamped_frequency_hz: f64,
    pub damping_ratio: f64,
    /// Deflection at the start (the static sag, or the pluck) and its largest magnitude and
    /// its range (max − min) over the run (rad or m).
    pub deflection_initial: f64,
    pub deflection_max_abs: f64,
    pub deflection_range: f64,
}

impl Summary {
    /// e_c per segment, for segments [t0, t1) given as boundaries.
    pub fn segments_from(rec: &Recording, bounds: &[(f64, f64)]) -> Vec<SegmentSummary> {
        let (Some(ie), Some(it)) = (
            rec.channel(Channel::TrackingError),
            rec.channel(Channel::Time),
        ) else {
            return Vec::new();
        };
        bounds
            .iter()
            .map(|&(t0, t1)| {
                let e: Vec<f64> = rec
                    .rows
                    .iter()
                    .filter(|r| r[it] >= t0 && r[it] < t1)
                    .map(|r| r[ie])
                    .collect();
                SegmentSummary {
                    t_start_s: t0,
                    t_end_s: t1,
                    e_c_max_m: e.iter().copied().fold(0.0, f64::max),
                    e_c_rms_m: (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64)
                        .sqrt(),
                }
            })
            .collect()
    }

    /// (max, RMS) of the `e_c` column, if the run tracked a path.
    pub fn e_c_from(rec: &Recording) -> (Option<f64>, Option<f64>) {
        let Some(i) = rec.channel(Channel::TrackingError) else {
            return (None, None);
        };
        if rec.rows.is_empty() {
            return (None, None);
        }
        let max = rec.rows.iter().map(|r| r[i]).fold(0.0, f64::max);
        let rms =
            (rec.rows.iter().map(|r| r[i] * r[i]).sum::<f64>() / rec.rows.len() as f64).sqrt();
        (Some(max), Some(rms))
    }

    /// Joint figures from a recording's joint channels; `joints` are the model's joint names.
    pub fn joints_from(
        rec: &Recording,
        joints: &[String],
    ) -> std::collections::BTreeMap<String, JointSummary> {
        let mut out = std::collections::BTreeMap::new();
        let max_abs = |ch: Channel| -> Option<f64> {
            rec.channel(ch)
                .map(|i| rec.rows.iter().map(|r| r[i].abs()).fold(0.0, f64::max))
        };
        let max = |ch: Channel| -> Option<f64> {
            rec.channel(ch).map(|i| {
                rec.rows
                    .iter()
                    .map(|r| r[i])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
        };
        let col = |ch: Channel| rec.try_series(ch);
        let dt = match (col(Channel::Time), rec.rows.len()) {
            (Some(t), n) if n > 1 => (t[n - 1] - t[0]) / (n - 1) as f64,
            _ => 0.0,
        };
        for (jn, j) in joints.iter().enumerate() {
            let q = col(Channel::Joint(jn, Quantity::Q));
            let Some(q) = q.filter(|q| !q.is_empty()) else {
                continue;
            };
            let q_err: Option<Vec<f64>> = rec
                .channel(Channel::Reference(jn))
                .map(|i| rec.rows.iter().zip(&q).map(|(r, qv)| r[i] - qv).collect());
            let cyl = |s| Channel::Cylinder(jn, s);
            let mut estimates = std::collections::BTreeMap::new();
            if let (Some(qd), Some(qdd)) = (
                col(Channel::Joint(jn, Quantity::Qd)),
                col(Channel::Joint(jn, Quantity::Qdd)),
            ) {
                let sources = EstimatorKind::ALL
                    .iter()
                    .map(|&e| {
                        (
                            e.name(),
                            Channel::Estimate(e, jn, Quantity::Qd),
                            Channel::Estimate(e, jn, Quantity::Qdd),
                        )
                    })
                    .chain([(
                        "feedback",
                        Channel::FedBack(jn, Quantity::Qd),
                        Channel::FedBack(jn, Quantity::Qdd),
                    )]);
                for (name, cqd, cqdd) in sources {
                    if let (Some(a), Some(b)) = (col(cqd), col(cqdd)) {
                        if let Some(s) = EstimateSummary::of(&qd, &qdd, &a, &b, dt) {
                            estimates.insert(name.to_string(), s);
                        }
                    }
                }
            }
            out.insert(
                j.clone(),
                JointSummary {
                    q_start_rad: q[0],
                    q_end_rad: *q.last().unwrap(),
                    q_min_rad: q.iter().copied().fold(f64::INFINITY, f64::min),
                    q_max_rad: q.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    qd_max_abs_rad_s: max_abs(Channel::Joint(jn, Quantity::Qd)).unwrap_or(0.0),
                    u_max_abs: max_abs(cyl(CylinderSignal::Command)),
                    pa_max_pa: max(cyl(CylinderSignal::PressureA)),
                    pb_max_pa: max(cyl(CylinderSignal::PressureB)),
                    cyl_force_max_abs_n: max_abs(cyl(CylinderSignal::Force)),
                    q_err_max_rad: q_err
                        .as_ref()
                        .map(|e| e.iter().fold(0.0, |m, v| f64::max(m, v.abs()))),
                    q_err_rms_rad: q_err
                        .as_ref()
                        .map(|e| (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()),
                    estimates,
                },
            );
        }
        out
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("summary serialises");
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }
}
