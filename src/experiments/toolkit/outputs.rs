//! Run outputs: the summary of a run and its files (shared by `run`, `compare` and `bench`).

use std::path::Path;

use crate::error::{Error, Invalid, Result};
use crate::experiments::toolkit::path::stability;
use crate::scene::SceneSource;
use crate::sim::Sim;
use crate::telemetry::{Channel, ComplianceSummary, Quantity, Recording, Summary};

/// The memory the rows of one run may take (bytes): a quarter of a 24 GB machine's memory.
pub const MAX_ROW_BYTES: f64 = 6e9;

/// Refuses a run whose rows, kept in memory until they are written, would take more than
/// [`MAX_ROW_BYTES`].
pub fn check_row_memory(source: &SceneSource, sim: &Sim) -> Result<()> {
    let scene = sim.scene();
    let columns = sim.columns().len() + sim.sensor_columns().len();
    let bytes = sim.total_ticks() as f64 * columns as f64 * std::mem::size_of::<f64>() as f64;
    if bytes > MAX_ROW_BYTES {
        return Err(Error::scene(
            &source.path,
            Invalid::at(
                "duration_s",
                format!(
                "{} s at {} Hz keeps {} rows of {columns} columns ({:.1} GB) in memory, more than the {:.0} GB a run may use; shorten the run or lower rates.control_hz",
                scene.duration_s,
                scene.rates.control_hz,
                sim.total_ticks(),
                bytes / 1e9,
                MAX_ROW_BYTES / 1e9
            ),
            ),
        ));
    }
    Ok(())
}

/// `summary.json` of a finished (or stopped) simulation: `result` is how `Sim::run` ended,
/// `wall_s` the wall time it took.
pub fn summarize(sim: &Sim, recording: &Recording, result: &Result<()>, wall_s: f64) -> Summary {
    let sim_time = sim.time_s();
    let e_c = Summary::e_c_from(recording);
    let drive = sim.drive_outcome();
    let joints: Vec<String> = sim.model().joints.iter().map(|j| j.name.clone()).collect();
    let closed_loop = (sim.path().is_some() && !sim.actuators().is_empty())
        .then(|| stability(sim, recording, result));
    Summary {
        scene: sim.scene().name.clone(),
        seed: sim.scene().seed,
        sim_time_s: sim_time,
        wall_time_s: wall_s,
        realtime_factor: if wall_s > 0.0 {
            sim_time / wall_s
        } else {
            f64::INFINITY
        },
        status: match result {
            Ok(()) => "ok",
            Err(Error::Interrupted { .. }) => "interrupted",
            Err(_) => "error",
        }
        .into(),
        error: result.as_ref().err().map(|e| e.to_string()),
        control_ticks: recording.rows.len(),
        physics_steps: sim.physics_steps(),
        e_c_max_m: e_c.0,
        e_c_rms_m: e_c.1,
        stable: closed_loop.map(|s| s.stable),
        u_chatter_max: closed_loop.map(|s| s.chatter_max),
        saturated_fraction: closed_loop.map(|s| s.saturated_fraction),
        segments: sim
            .path()
            .map(|p| {
                let mut t0 = p.start_s;
                let bounds: Vec<(f64, f64)> = p
                    .durations
                    .iter()
                    .map(|d| {
                        let b = (t0, t0 + d);
                        t0 += d;
                        b
                    })
                    .collect();
                Summary::segments_from(recording, &bounds)
            })
            .unwrap_or_default(),
        joints: Summary::joints_from(recording, &joints),
        final_error_m: drive.map(|d| d.ref_position_m - d.set_point_m),
        compensation: drive.map(|d| if d.compensation { "on" } else { "off" }.into()),
        h_a_m_s: drive.map(|d| d.h_a),
        h_b_m_s: drive.map(|d| d.h_b),
        corrected_set_point_m: drive.map(|d| d.corrected_set_point_m),
        compliance: compliance_summary(sim, recording),
        modes_hz: sim.modes_hz().to_vec(),
    }
}

/// Each compliant joint's spring and its deflection over the recorded rows.
fn compliance_summary(
    sim: &Sim,
    recording: &Recording,
) -> std::collections::BTreeMap<String, ComplianceSummary> {
    let nj = sim.model().joints.len();
    sim.compliance_modes()
        .into_iter()
        .enumerate()
        .map(|(i, (name, stiffness, damping, f, zeta))| {
            let q = recording
                .try_series(Channel::Joint(nj + i, Quantity::Q))
                .unwrap_or_default();
            let (lo, hi) = q
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            let initial = q.first().copied().unwrap_or(sim.coords().0[nj + i]);
            let summary = ComplianceSummary {
                stiffness,
                damping,
                clamped_frequency_hz: f,
                damping_ratio: zeta,
                deflection_initial: initial,
                deflection_max_abs: q.iter().fold(initial.abs(), |m, v| m.max(v.abs())),
                deflection_range: if q.is_empty() { 0.0 } else { hi - lo },
            };
            (name, summary)
        })
        .collect()
}

/// Writes `telemetry.csv`, `sensors.csv` (when the run had sensors) and `summary.json` into
/// `dir`, creating it.
pub fn write_outputs(dir: &Path, recording: &Recording, summary: &Summary) -> Result<()> {
    match write_outputs_all(dir, recording, summary).as_slice() {
        [] => Ok(()),
        errors => Err(Error::Outputs(errors.to_vec())),
    }
}

/// Writes every output file it can, each independently of the others' failures, and returns
/// the messages of those it could not.
pub fn write_outputs_all(dir: &Path, recording: &Recording, summary: &Summary) -> Vec<String> {
    if let Err(e) = std::fs::create_dir_all(dir) {
        return vec![Error::io(dir, e).to_string()];
    }
    let mut errors = Vec::new();
    let mut keep = |r: Result<()>| {
        if let Err(e) = r {
            errors.push(e.to_string());
        }
    };
    keep(recording.write_csv(&dir.join("telemetry.csv")));
    if let Some(sensors) = &recording.sensors {
        keep(sensors.write_csv(&dir.join("sensors.csv")));
    }
    keep(summary.write(&dir.join("summary.json")));
    errors
}
