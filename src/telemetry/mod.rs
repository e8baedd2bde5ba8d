//! Output at the edge: the loop emits one record per control tick into a [`Sink`]; sinks stream
//! CSV and the summary's statistics, keep the run in memory, or discard it.

use std::path::Path;

use serde::Serialize;

use crate::error::{Error, Result};

mod channel;
mod files;
pub mod stats;

pub use channel::{Channel, Columns, CylinderSignal, Quantity};
pub use files::{CsvSink, CsvWriter, StatsSink, Tee, FLUSH_EVERY};
pub use stats::{RunStats, StatsPlan};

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

    /// Writes the recording as CSV (as [`CsvWriter`] streams it).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut w = CsvWriter::create(path, &self.columns)?;
        for row in &self.rows {
            w.row(row)?;
        }
        w.finish()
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
/// out ([`crate::numerics::delay::Lag`], delays up to 0.1 s: 50 ticks at 500 Hz).
#[derive(Clone, Debug, Default, Serialize)]
pub struct EstimateSummary {
    pub qd_err_rms_rad_s: f64,
    pub qdd_err_rms_rad_s2: f64,
    pub qdd_lag_s: f64,
    pub qdd_residual_rms_rad_s2: f64,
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
    /// Scenes with faults: each fault, when it acted, when and by what it was flagged, and
    /// the largest e_c while it acted.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSummary>,
}

/// A fault's report in `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct FaultSummary {
    pub kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    pub start_s: f64,
    /// None: to the end of the run.
    pub end_s: Option<f64>,
    /// The first tick while it acted at which a monitor flagged something, and what.
    pub flagged_at_s: Option<f64>,
    pub flagged_by: Option<String>,
    /// flagged_at_s − start_s.
    pub detection_delay_s: Option<f64>,
    /// The largest e_c while it acted (path scenes; filled from the run's statistics).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub e_c_max_m: Option<f64>,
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
    /// (max, RMS) of the `e_c` column, if the run tracked a path.
    pub fn e_c_from(rec: &Recording) -> (Option<f64>, Option<f64>) {
        RunStats::of(StatsPlan::default(), rec).e_c()
    }

    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).expect("summary serialises");
        std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
    }
}
