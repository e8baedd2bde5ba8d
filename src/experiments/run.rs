//! `boomlab run`: a scene from file (or the embedded default) to `telemetry.csv` and
//! `summary.json`. A run that fails mid-way still writes what it computed.

use std::path::PathBuf;

use crate::error::{Error, Result};
pub use crate::experiments::toolkit::outputs::{run_loaded, RunOutcome};
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::viz::{self, RecordOptions};

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Output folder (default `runs/<scene name>/`).
    pub out_dir: Option<PathBuf>,
    /// Overrides the scene's seed (after the `--set`s).
    pub seed: Option<u64>,
    /// `KEY=VALUE` overrides.
    pub sets: Vec<String>,
    /// Rerun sinks; without `save` the recording goes to `DIR/recording.rrd`.
    pub record: RecordOptions,
    /// No default `DIR/recording.rrd`.
    pub no_record: bool,
}

/// Loads, runs and writes a scene. `Err` means bad input (nothing was simulated).
pub fn run_scene(source: &SceneSource, opts: &RunOptions) -> Result<RunOutcome> {
    let (scene, model) = scene::load(source, &opts.sets)?;
    let scene = match opts.seed {
        Some(seed) => scene.patched(&model, |s| s.seed = seed)?,
        None => scene,
    };
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join(&scene.name));
    let mut sim = Sim::new(&scene, model)?;
    if out_dir.exists() && !out_dir.is_dir() {
        return Err(Error::Flag {
            flag: format!("output folder {}", out_dir.display()),
            msg: "is a file, not a folder".into(),
        });
    }
    std::fs::create_dir_all(&out_dir).map_err(|e| Error::io(&out_dir, e))?;

    let mut record = opts.record.clone();
    if record.save.is_none() && !opts.no_record {
        record.save = Some(viz::default_rrd_path(&out_dir));
    }
    Ok(run_loaded(&mut sim, out_dir, &record))
}
