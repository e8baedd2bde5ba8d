//! `boomlab run`: a scene from file (or the embedded default) to `telemetry.csv` and
//! `summary.json`. A run that fails mid-way still writes what it computed.

use std::path::PathBuf;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::experiments::toolkit::outputs::{check_row_memory, summarize, write_outputs_all};
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::{Recording, Summary};
use crate::viz::{self, RecordOptions, RerunSink, Scenery};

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

/// What a run produced.
pub struct RunOutcome {
    pub out_dir: PathBuf,
    pub summary: Summary,
    pub recording: Recording,
    /// The error that stopped the simulation, if any (the outputs are written regardless).
    pub error: Option<Error>,
    /// The `.rrd` file written, if any.
    pub rrd: Option<PathBuf>,
    /// Rerun sinks that were asked for but could not be used (the run went on without them).
    pub sink_errors: Vec<String>,
    /// Output files that could not be written (the others were).
    pub write_errors: Vec<String>,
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
    check_row_memory(source, &sim)?;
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

/// Runs a built simulation with the Rerun sinks of `record` (none: no recording) and writes
/// its outputs into `out_dir` (which exists).
pub fn run_loaded(sim: &mut Sim, out_dir: PathBuf, record: &RecordOptions) -> RunOutcome {
    let scene = sim.scene().clone();
    let (stream, mut sink_errors) = viz::open_stream(&scene.name, record);
    let rrd = stream
        .as_ref()
        .and(record.save.clone())
        .filter(|p| p.exists());
    let start = Instant::now();
    let live = record.spawn || record.connect.is_some();
    let (result, recording, mut rerun) = match stream {
        Some(stream) => {
            let scenery = Scenery::of(sim);
            let mut sink = RerunSink::new(stream, scenery, scene.rates.control_hz, live);
            let result = sim.run(&mut sink);
            if let Err(e) = &result {
                sink.note_error(sim.time_s(), &e.to_string());
            }
            sink.flush();
            (result, std::mem::take(&mut sink.recording), Some(sink))
        }
        None => {
            let mut recording = Recording::default();
            (sim.run(&mut recording), recording, None)
        }
    };
    let wall = start.elapsed().as_secs_f64();
    let summary = summarize(sim, &recording, &result, wall);
    let write_errors = write_outputs_all(&out_dir, &recording, &summary);
    // The recording thread has been encoding while the CSV files were written. Finalise it,
    // after an error too, so that it is valid up to there.
    if let Some(sink) = rerun.as_mut() {
        if let Err(e) = sink.finish() {
            sink_errors.push(e.to_string());
        }
    }
    RunOutcome {
        out_dir,
        summary,
        recording,
        error: result.err(),
        rrd,
        sink_errors,
        write_errors,
    }
}
