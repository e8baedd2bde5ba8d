//! `boomlab._core`: the simulation stepped from Python. The Python package (`python/boomlab`)
//! wraps these classes with NumPy arrays and the Gymnasium environment; this layer passes
//! flat `f64` vectors (as little-endian bytes) and plain lists, so that it needs no NumPy
//! C API and works on every CPython ≥ 3.9 (abi3).
//!
//! Every error of boomlab is raised as `BoomlabError` with boomlab's one-line message; a Rust
//! panic (a bug) is raised as PyO3's `PanicException`; nothing here ends the interpreter.

use std::path::PathBuf;

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use boomlab::control::joint::Controller;
use boomlab::estimation::{EstimatorKind, JointEstimate};
use boomlab::experiments::toolkit::outputs::RunOutputs;
use boomlab::scene::{self, SceneSource};
use boomlab::telemetry::NullSink;
use boomlab::viz::RecordOptions;

mod testing;

pyo3::create_exception!(_core, BoomlabError, PyException);

fn raise(e: boomlab::Error) -> PyErr {
    BoomlabError::new_err(e.to_string())
}

fn refuse(msg: impl Into<String>) -> PyErr {
    BoomlabError::new_err(msg.into())
}

fn f64_bytes<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyBytes> {
    let mut b = Vec::with_capacity(v.len() * 8);
    for x in v {
        b.extend_from_slice(&x.to_le_bytes());
    }
    PyBytes::new(py, &b)
}

/// How a finished episode ended.
struct Finished {
    summary_json: String,
    error: Option<String>,
    write_errors: Vec<String>,
}

/// One simulation, stepped from Python.
#[pyclass(unsendable, module = "boomlab._core")]
struct Sim {
    sim: boomlab::sim::Sim,
    /// Whether the scene's own controller slot runs (`controller="builtin"`); otherwise it
    /// was detached and the valves follow `step`'s commands.
    builtin: bool,
    out: Option<PathBuf>,
    record: bool,
    outputs: Option<RunOutputs>,
    obs: Vec<f64>,
    tick: usize,
    ticks: usize,
    /// The error that ended the episode, if one did.
    error: Option<String>,
    /// Whether `close` ended the episode.
    closed: bool,
    finished: Option<Finished>,
}

impl Drop for Sim {
    /// A simulation dropped mid-episode finishes its outputs (status "ok" up to there), so
    /// that a script that stops early still leaves a summary and a valid recording.
    fn drop(&mut self) {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
    }
}

impl Sim {
    /// Opens the episode's outputs (if any) and senses its first tick.
    fn start(&mut self) -> PyResult<()> {
        self.tick = 0;
        self.ticks = self.sim.total_ticks();
        self.error = None;
        self.closed = false;
        self.finished = None;
        if !self.builtin {
            self.sim.detach_controller();
        }
        if let Some(dir) = &self.out {
            std::fs::create_dir_all(dir).map_err(|e| raise(boomlab::Error::io(dir, e)))?;
            let record = RecordOptions {
                save: self.record.then(|| boomlab::viz::default_rrd_path(dir)),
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
    fn end(&mut self, result: boomlab::Result<()>) {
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

    fn is_done(&self) -> bool {
        self.error.is_some() || self.closed || self.tick >= self.ticks
    }
}

#[pymethods]
impl Sim {
    /// `scene`: a scene file, TOML text (`is_text`), or None for the embedded default;
    /// `sets`: `KEY=VALUE` overrides as `--set` takes them; `seed` after them.
    #[new]
    #[pyo3(signature = (scene=None, is_text=false, sets=Vec::new(), seed=None, out=None, record=false, controller="external"))]
    fn new(
        scene: Option<PathBuf>,
        is_text: bool,
        sets: Vec<String>,
        seed: Option<u64>,
        out: Option<PathBuf>,
        record: bool,
        controller: &str,
    ) -> PyResult<Self> {
        let builtin = match controller {
            "external" => false,
            "builtin" => true,
            other => {
                return Err(refuse(format!(
                    "controller: {other:?} is neither \"external\" (the valves follow step's commands) nor \"builtin\" (the scene's controller)"
                )))
            }
        };
        let source = match (scene, is_text) {
            (None, _) => SceneSource::embedded_default(),
            (Some(text), true) => SceneSource {
                path: PathBuf::from("<string>"),
                text: text.to_string_lossy().into_owned(),
                dir: std::env::current_dir().unwrap_or_default(),
            },
            (Some(p), false) => {
                let name = p.to_string_lossy().into_owned();
                match SceneSource::from_file(&p) {
                    Ok(s) => s,
                    // A shipped scene by its file name, where no such file is here.
                    Err(e) => match (p.exists(), SceneSource::builtin(&name)) {
                        (false, Some(s)) => s,
                        _ => return Err(raise(e)),
                    },
                }
            }
        };
        let (scene, model) = scene::load(&source, &sets).map_err(raise)?;
        let scene = match seed {
            Some(seed) => scene.patched(&model, |s| s.seed = seed).map_err(raise)?,
            None => scene,
        };
        let sim = boomlab::sim::Sim::new(&scene, model).map_err(raise)?;
        let mut s = Sim {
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
        s.start()?;
        Ok(s)
    }

    /// Back to the initial state (another seed if given), ending the episode's outputs
    /// (written again, over them, for the new episode).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) -> PyResult<()> {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
        match seed {
            Some(s) => self.sim.reset_with_seed(s),
            None => self.sim.reset(),
        }
        .map_err(raise)?;
        self.start()
    }

    /// One control tick with `u` (one command per valve, in `command_names` order) and the
    /// next tick's observation, as little-endian f64 bytes.
    fn step<'py>(&mut self, py: Python<'py>, u: Vec<f64>) -> PyResult<Bound<'py, PyBytes>> {
        if let Some(e) = &self.error {
            return Err(refuse(format!(
                "the episode ended with an error ({e}); reset it"
            )));
        }
        if self.closed {
            return Err(refuse(format!(
                "the episode was closed at t = {:.4} s; reset it",
                self.sim.time_s()
            )));
        }
        if self.tick >= self.ticks {
            return Err(refuse(format!(
                "the episode is over ({} ticks, {} s); reset it",
                self.ticks,
                self.sim.scene().duration_s
            )));
        }
        // A wrong count is refused before anything moves: the episode goes on.
        self.sim.check_inputs(&u).map_err(raise)?;
        let result = match self.outputs.as_mut() {
            Some(o) => self.sim.tick(&u, o),
            None => self.sim.tick(&u, &mut NullSink),
        };
        match result {
            Ok(()) => {
                self.tick += 1;
                if self.tick >= self.ticks {
                    // The outputs end where `boomlab run` ends them: before the next tick
                    // is sensed.
                    self.end(Ok(()));
                }
                self.sim.sense();
                self.sim.observe_into(&mut self.obs);
                Ok(f64_bytes(py, &self.obs))
            }
            Err(e) => {
                let msg = e.to_string();
                self.end(Err(e));
                Err(refuse(msg))
            }
        }
    }

    /// The observation of the current tick (little-endian f64 bytes).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        f64_bytes(py, &self.obs)
    }

    /// The observation's value names and its groups as (name, first, length).
    fn layout(&self) -> (Vec<String>, Vec<(String, usize, usize)>) {
        let l = self.sim.observation_layout();
        let groups = l
            .groups
            .iter()
            .map(|&(g, a, n)| (g.name().to_string(), a, n))
            .collect();
        (l.names, groups)
    }

    /// Ends the episode now (its outputs finished, status "ok" up to here).
    fn close(&mut self) {
        if self.outputs.is_some() {
            self.end(Ok(()));
        }
        self.closed = true;
    }

    /// The finished episode's `summary.json` (None before its end or without `out`).
    fn summary_json(&self) -> Option<String> {
        self.finished.as_ref().map(|f| f.summary_json.clone())
    }

    /// The finished episode's output problems: files or the recording that could not be
    /// written, and the error that ended it.
    fn output_errors(&self) -> Vec<String> {
        self.finished.as_ref().map_or_else(Vec::new, |f| {
            f.write_errors
                .iter()
                .cloned()
                .chain(f.error.clone())
                .collect()
        })
    }

    #[getter]
    fn command_names(&self) -> Vec<String> {
        self.sim.command_names()
    }
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.sim
            .model()
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }
    #[getter]
    fn estimator_names(&self) -> Vec<String> {
        self.sim
            .estimator_kinds()
            .iter()
            .map(|k| k.name().to_string())
            .collect()
    }
    #[getter]
    fn feedback_name(&self) -> String {
        self.sim.scene().estimation.feedback.name().to_string()
    }
    #[getter]
    fn engage_s(&self) -> f64 {
        self.sim.engage_s()
    }
    #[getter]
    fn control_hz(&self) -> f64 {
        self.sim.scene().rates.control_hz
    }
    #[getter]
    fn duration_s(&self) -> f64 {
        self.sim.scene().duration_s
    }
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time_s()
    }
    #[getter]
    fn tick(&self) -> usize {
        self.tick
    }
    #[getter]
    fn ticks(&self) -> usize {
        self.ticks
    }
    #[getter]
    fn done(&self) -> bool {
        self.is_done()
    }
    #[getter]
    fn error(&self) -> Option<String> {
        self.error.clone()
    }
    #[getter]
    fn scene_name(&self) -> String {
        self.sim.scene().name.clone()
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.sim.scene().seed
    }
    #[getter]
    fn has_path(&self) -> bool {
        self.sim.path().is_some()
    }

    /// The scene's joint-controller kind and gains per joint (`kp`, `kv`, `ka`, `ki`, `kd`),
    /// None without `[control]`.
    fn control(&self) -> Option<(String, Vec<(String, [f64; 5])>)> {
        let c = self.sim.scene().control.as_ref()?;
        let kind = serde_json::to_value(c.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let gains = self.sim.scene_gains()?;
        Some((
            kind,
            self.sim
                .model()
                .joints
                .iter()
                .zip(gains)
                .map(|(j, g)| (j.name.clone(), [g.kp, g.kv, g.ka, g.ki, g.kd]))
                .collect(),
        ))
    }

    /// The chips and the axes each reads, in the observation's order.
    fn chips(&self) -> Vec<(String, Vec<String>)> {
        self.sim.sensors().map_or_else(Vec::new, |s| {
            s.chips
                .iter()
                .map(|c| {
                    (
                        c.spec.name.clone(),
                        c.spec.axes.iter().map(|a| a.name().to_string()).collect(),
                    )
                })
                .collect()
        })
    }
}

/// One of the simulation's built-in estimators, fed from outside.
#[pyclass(unsendable, module = "boomlab._core")]
struct Estimator {
    stage: boomlab::sim::stages::EstimatorStage,
}

#[pymethods]
impl Estimator {
    /// A fresh estimator `name` (`mems`, `mems_kf`, `encoder`, `truth`) built as `sim` builds
    /// its own.
    #[new]
    fn new(sim: &Sim, name: &str) -> PyResult<Self> {
        let kind = EstimatorKind::ALL
            .into_iter()
            .find(|k| k.name() == name)
            .ok_or_else(|| {
                refuse(format!(
                    "estimator: no estimator {name:?} (mems, mems_kf, encoder, truth)"
                ))
            })?;
        Ok(Estimator {
            stage: sim.sim.estimator_stage(kind).map_err(raise)?,
        })
    }

    /// One tick: `chips` per chip [ax, ay, az, gx] (axes a chip lacks are ignored),
    /// `encoders` per joint, the true q, qd, qdd (read by `truth` only). Returns (q, qd, qdd)
    /// per joint.
    #[pyo3(signature = (t, chips, encoders, q_true, qd_true, qdd_true))]
    fn update(
        &mut self,
        t: f64,
        chips: Vec<[f64; 4]>,
        encoders: Vec<f64>,
        q_true: Vec<f64>,
        qd_true: Vec<f64>,
        qdd_true: Vec<f64>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let est = self
            .stage
            .update(t, &chips, &encoders, (&q_true, &qd_true, &qdd_true))
            .map_err(raise)?;
        Ok(split(est))
    }
}

fn split(est: &[JointEstimate]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    (
        est.iter().map(|e| e.q).collect(),
        est.iter().map(|e| e.qd).collect(),
        est.iter().map(|e| e.qdd).collect(),
    )
}

fn joined(q: &[f64], qd: &[f64], qdd: &[f64], what: &str) -> PyResult<Vec<JointEstimate>> {
    if q.len() != qd.len() || q.len() != qdd.len() {
        return Err(refuse(format!(
            "{what}: q, qd and qdd need one value per joint each ({}, {}, {} given)",
            q.len(),
            qd.len(),
            qdd.len()
        )));
    }
    Ok(q.iter()
        .zip(qd)
        .zip(qdd)
        .map(|((&q, &qd), &qdd)| JointEstimate { q, qd, qdd })
        .collect())
}

/// The simulation's feedback filter (the paper's GMA filter and dead zone on the
/// acceleration), fed from outside.
#[pyclass(unsendable, module = "boomlab._core")]
struct FeedbackFilter {
    stage: boomlab::sim::stages::FeedbackStage,
}

#[pymethods]
impl FeedbackFilter {
    #[new]
    fn new(sim: &Sim) -> Self {
        FeedbackFilter {
            stage: sim.sim.feedback_stage(),
        }
    }

    /// One tick: the filtered (q, qd, qdd) of an estimate (per joint).
    fn apply(
        &mut self,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
    ) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let est = joined(&q, &qd, &qdd, "feedback filter")?;
        Ok(split(self.stage.apply(&est).map_err(raise)?))
    }
}

/// The scene's joint controllers (`[control]`: P, SFC or PID with its gains, valve signs and
/// computation delay), fed from outside.
#[pyclass(module = "boomlab._core")]
struct JointController {
    controller: Controller,
    dt: f64,
    joints: usize,
}

#[pymethods]
impl JointController {
    #[new]
    fn new(sim: &Sim) -> PyResult<Self> {
        Ok(JointController {
            controller: sim.sim.controller_stage().map_err(raise)?,
            dt: 1.0 / sim.sim.scene().rates.control_hz,
            joints: sim.sim.model().joints.len(),
        })
    }

    /// One tick: the valve command per joint (±1) from the references and the fed-back
    /// q, qd, qdd per joint.
    fn update(
        &mut self,
        q_ref: Vec<f64>,
        q: Vec<f64>,
        qd: Vec<f64>,
        qdd: Vec<f64>,
    ) -> PyResult<Vec<f64>> {
        let fb = joined(&q, &qd, &qdd, "joint controller")?;
        if fb.len() != self.joints || q_ref.len() != self.joints {
            return Err(refuse(format!(
                "joint controller: {} joints, got {} references and {} estimates",
                self.joints,
                q_ref.len(),
                fb.len()
            )));
        }
        let mut u = vec![0.0; self.joints];
        self.controller.update(&q_ref, &fb, self.dt, &mut u);
        Ok(u)
    }
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("BoomlabError", m.py().get_type::<BoomlabError>())?;
    m.add_class::<Sim>()?;
    m.add_class::<Estimator>()?;
    m.add_class::<FeedbackFilter>()?;
    m.add_class::<JointController>()?;
    testing::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
