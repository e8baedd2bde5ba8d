//! One episode stepped from outside, a control tick at a time (the Python package's `Sim`,
//! the FMU): the simulation, its outputs (`telemetry.csv`, `sensors.csv`, `summary.json` and
//! the recording, as `boomlab run` writes them) and the observation of the current tick.
//!
//! The episode's outputs end where `boomlab run` ends them, before the next tick is sensed,
//! so that a run stepped from outside with the built-in controller's arithmetic writes the same
//! files byte for byte; an episode dropped or closed mid-way finishes them with status "ok" up
//! to there.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::sim::Sim;
use crate::telemetry::NullSink;
use crate::viz::RecordOptions;

use super::outputs::RunOutputs;

/// How a finished episode's outputs ended.
#[derive(Clone, Debug)]
pub struct Finished {
    /// Its `summary.json`.
    pub summary_json: String,
    /// The error that ended the episode, if one did.
    pub error: Option<String>,
    /// Output files, the recording or a sink that could not be written.
    pub write_errors: Vec<String>,
}

/// One episode: a [`Sim`] stepped by [`Episode::step`], with its outputs.
pub struct Episode {
    sim: Sim,
    builtin: bool,
    out: Option<PathBuf>,
    record: bool,
    outputs: Option<RunOutputs>,
    obs: Vec<f64>,
    tick: usize,
    ticks: usize,
    error: Option<String>,
    closed: bool,
    finished: Option<Finished>,
}

impl Drop for Episode {
    /// An episode dropped mid-way finishes its outputs (status "ok" up to there), so that a
    /// script that stops early still leaves a summary and a valid recording.
    fn drop(&mut self) {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
    }
}

impl Episode {
    /// Starts an episode of `sim`: `builtin` keeps the scene's controller slot (else the valves
    /// follow [`Episode::step`]'s commands alone); `out` a folder for the outputs, `record`
    /// also the recording there.
    pub fn new(sim: Sim, builtin: bool, out: Option<PathBuf>, record: bool) -> Result<Episode> {
        let mut e = Episode {
            sim,
            builtin,
            out,
            record,
            outputs: None,
            obs: Vec::new(),
            tick: 0,
            ticks: 0,
            error: None,
            closed: false,
            finished: None,
        };
        e.start()?;
        Ok(e)
    }

    /// Opens the episode's outputs (if any) and senses its first tick.
    fn start(&mut self) -> Result<()> {
        self.tick = 0;
        self.ticks = self.sim.total_ticks();
        self.error = None;
        self.closed = false;
        self.finished = None;
        if !self.builtin {
            self.sim.detach_controller();
        }
        if let Some(dir) = &self.out {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            let record = RecordOptions {
                save: self.record.then(|| crate::viz::default_rrd_path(dir)),
                ..Default::default()
            };
            let mut outputs = RunOutputs::open(&self.sim, dir.clone(), &record);
            let began = self.sim.begin(&mut outputs);
            self.outputs = Some(outputs);
            if let Err(e) = began {
                self.end(Err(e));
            }
        }
        self.sim.sense();
        self.sim.observe_into(&mut self.obs);
        Ok(())
    }

    /// Ends the episode: the outputs finished with `result`.
    fn end(&mut self, result: Result<()>) {
        if let Err(e) = &result {
            self.error = Some(e.to_string());
        }
        if let Some(o) = self.outputs.take() {
            let outcome = o.finish(&self.sim, result);
            self.finished = Some(Finished {
                summary_json: serde_json::to_string(&outcome.summary).unwrap_or_default(),
                error: outcome.error.map(|e| e.to_string()),
                write_errors: outcome
                    .write_errors
                    .into_iter()
                    .chain(outcome.sink_errors)
                    .collect(),
            });
        }
    }

    /// Back to the initial state (another seed if given), ending the episode's outputs (written
    /// again, over them, for the new episode).
    pub fn reset(&mut self, seed: Option<u64>) -> Result<()> {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
        match seed {
            Some(s) => self.sim.reset_with_seed(s),
            None => self.sim.reset(),
        }?;
        self.start()
    }

    /// One control tick with `u` (one command per valve, in [`Sim::command_names`] order); the
    /// observation is then the next tick's. A refusal (the episode over, closed or failed, a
    /// wrong number of commands) changes nothing; a tick that fails ends the episode, its
    /// outputs written up to there, and its message is returned.
    pub fn step(&mut self, u: &[f64]) -> std::result::Result<(), String> {
        if let Some(e) = &self.error {
            return Err(format!("the episode ended with an error ({e}); reset it"));
        }
        if self.closed {
            return Err(format!(
                "the episode was closed at t = {:.4} s; reset it",
                self.sim.time_s()
            ));
        }
        if self.tick >= self.ticks {
            return Err(format!(
                "the episode is over ({} ticks, {} s); reset it",
                self.ticks,
                self.sim.scene().duration_s
            ));
        }
        self.sim.check_inputs(u).map_err(|e| e.to_string())?;
        let result = match self.outputs.as_mut() {
            Some(o) => self.sim.tick(u, o),
            None => self.sim.tick(u, &mut NullSink),
        };
        match result {
            Ok(()) => {
                self.tick += 1;
                if self.tick >= self.ticks {
                    self.end(Ok(()));
                }
                self.sim.sense();
                self.sim.observe_into(&mut self.obs);
                Ok(())
            }
            Err(e) => {
                let msg = e.to_string();
                self.end(Err(e));
                Err(msg)
            }
        }
    }

    /// Ends the episode now (its outputs finished, status "ok" up to here).
    pub fn close(&mut self) {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
        self.closed = true;
    }

    /// The current tick's observation, in [`Sim::observation_layout`]'s order.
    pub fn observation(&self) -> &[f64] {
        &self.obs
    }

    /// The simulation.
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The current tick.
    pub fn tick(&self) -> usize {
        self.tick
    }

    /// The ticks in the scene's duration.
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// The error that ended the episode, if one did.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    /// Whether the duration is reached, the episode was closed, or a tick failed.
    pub fn is_done(&self) -> bool {
        self.error.is_some() || self.closed || self.tick >= self.ticks
    }

    /// How the outputs ended, once they have.
    pub fn finished(&self) -> Option<&Finished> {
        self.finished.as_ref()
    }
}
