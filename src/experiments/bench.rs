//! `boomlab bench`: a scene's speed as a real-time factor, headless (no sink), keeping the rows
//! (as `boomlab run --no-record` does), or also streaming them to a Rerun file.

use std::time::Instant;

use serde::Serialize;

use crate::error::{Error, Result};
use crate::estimation::EstimatorKind;
use crate::experiments::toolkit::outputs::check_row_memory;
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::{NullSink, Recording};
use crate::viz::{self, RecordOptions, RerunSink, Scenery};

/// What the timed runs write to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BenchSink {
    /// Nothing: no rows are built.
    #[default]
    Null,
    /// The rows kept in memory, as `boomlab run --no-record` does before writing the CSV.
    Rows,
    /// The rows kept and streamed to a Rerun `.rrd` file (in the temp folder), as `boomlab run`
    /// does by default.
    Rerun,
}

#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub scene: String,
    pub sink: BenchSink,
    pub repeats: usize,
    pub sim_time_s: f64,
    pub physics_steps: u64,
    /// Median wall time of one run (s).
    pub wall_time_s: f64,
    pub realtime_factor: f64,
    /// Wall time per multibody step, hydraulics and loop included (µs).
    pub us_per_physics_step: f64,
    /// Fastest run's real-time factor.
    pub best_realtime_factor: f64,
}

/// Runs a scene `repeats` times (building the simulation outside the timing) and reports the
/// median. `plant`: the plant alone, without sensors and with only the `truth` estimator.
pub fn bench(
    source: &SceneSource,
    sets: &[String],
    repeats: usize,
    sink: BenchSink,
    plant: bool,
) -> Result<BenchResult> {
    let (scene, model) = scene::load(source, sets)?;
    let scene = if plant {
        scene.patched(&model, |s| {
            s.sensors.enabled = false;
            s.estimation.estimators = Some(vec![EstimatorKind::Truth]);
            s.estimation.feedback = EstimatorKind::Truth;
        })?
    } else {
        scene
    };
    let repeats = repeats.max(1);
    let mut walls = Vec::with_capacity(repeats);
    let (mut steps, mut sim_time) = (0, 0.0);
    for _ in 0..repeats {
        let mut sim = Sim::new(&scene, model.clone())?;
        if sink != BenchSink::Null {
            check_row_memory(source, &sim)?;
        }
        match sink {
            BenchSink::Null => {
                let start = Instant::now();
                sim.run(&mut NullSink)?;
                walls.push(start.elapsed().as_secs_f64());
            }
            BenchSink::Rows => {
                let start = Instant::now();
                let mut rec = Recording::default();
                sim.run(&mut rec)?;
                walls.push(start.elapsed().as_secs_f64());
            }
            BenchSink::Rerun => {
                let path =
                    std::env::temp_dir().join(format!("boomlab-bench-{}.rrd", std::process::id()));
                let start = Instant::now();
                let opts = RecordOptions {
                    save: Some(path.clone()),
                    ..Default::default()
                };
                let (stream, errors) = viz::open_stream(&scene.name, &opts);
                let Some(stream) = stream else {
                    return Err(Error::Recording(errors.join("; ")));
                };
                let control_hz = scene.rates.control_hz;
                let mut rs = RerunSink::new(stream, Scenery::of(&sim), control_hz, false);
                sim.run(&mut rs)?;
                rs.finish()?;
                drop(rs);
                walls.push(start.elapsed().as_secs_f64());
                let _ = std::fs::remove_file(&path);
            }
        }
        steps = sim.physics_steps();
        sim_time = sim.time_s();
    }
    walls.sort_by(f64::total_cmp);
    let median = walls[walls.len() / 2];
    Ok(BenchResult {
        scene: scene.name,
        sink,
        repeats,
        sim_time_s: sim_time,
        physics_steps: steps,
        wall_time_s: median,
        realtime_factor: sim_time / median,
        us_per_physics_step: median / steps as f64 * 1e6,
        best_realtime_factor: sim_time / walls[0],
    })
}
