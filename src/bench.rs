//! `boomlab bench`: the plant's speed, headless (no sink), as a real-time factor.

use std::time::Instant;

use serde::Serialize;

use crate::error::Result;
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::NullSink;

#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    pub scene: String,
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
/// median.
pub fn bench(source: &SceneSource, sets: &[String], repeats: usize) -> Result<BenchResult> {
    let (scene, model) = scene::load(source, sets)?;
    let repeats = repeats.max(1);
    let mut walls = Vec::with_capacity(repeats);
    let (mut steps, mut sim_time) = (0, 0.0);
    for _ in 0..repeats {
        let mut sim = Sim::new(&scene, model.clone())?;
        let start = Instant::now();
        sim.run(&mut NullSink)?;
        walls.push(start.elapsed().as_secs_f64());
        steps = sim.physics_steps;
        sim_time = sim.t_s;
    }
    walls.sort_by(f64::total_cmp);
    let median = walls[walls.len() / 2];
    Ok(BenchResult {
        scene: scene.name,
        repeats,
        sim_time_s: sim_time,
        physics_steps: steps,
        wall_time_s: median,
        realtime_factor: sim_time / median,
        us_per_physics_step: median / steps as f64 * 1e6,
        best_realtime_factor: sim_time / walls[0],
    })
}
