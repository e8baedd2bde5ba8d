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
use boomlab::experiments::toolkit::episode::Episode;
use boomlab::scene::{self, SceneSource};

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

/// One simulation, stepped from Python: an [`Episode`] of boomlab's, with its outputs.
#[pyclass(unsendable, module = "boomlab._core")]
struct Sim {
    ep: Episode,
}

impl Sim {
    fn sim(&self) -> &boomlab::sim::Sim {
        self.ep.sim()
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
        Ok(Sim {
            ep: Episode::new(sim, builtin, out, record).map_err(raise)?,
        })
    }

    /// Back to the initial state (another seed if given), ending the episode's outputs
    /// (written again, over them, for the new episode).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, seed: Option<u64>) -> PyResult<()> {
        self.ep.reset(seed).map_err(raise)
    }

    /// One control tick with `u` (one command per valve, in `command_names` order) and the
    /// next tick's observation, as little-endian f64 bytes.
    fn step<'py>(&mut self, py: Python<'py>, u: Vec<f64>) -> PyResult<Bound<'py, PyBytes>> {
        self.ep.step(&u).map_err(refuse)?;
        Ok(f64_bytes(py, self.ep.observation()))
    }

    /// The observation of the current tick (little-endian f64 bytes).
    fn observation<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        f64_bytes(py, self.ep.observation())
    }

    /// The observation's value names and its groups as (name, first, length).
    fn layout(&self) -> (Vec<String>, Vec<(String, usize, usize)>) {
        let l = self.sim().observation_layout();
        let groups = l
            .groups
            .iter()
            .map(|&(g, a, n)| (g.name().to_string(), a, n))
            .collect();
        (l.names, groups)
    }

    /// Ends the episode now (its outputs finished, status "ok" up to here).
    fn close(&mut self) {
        self.ep.close();
    }

    /// The finished episode's `summary.json` (None before its end or without `out`).
    fn summary_json(&self) -> Option<String> {
        self.ep.finished().map(|f| f.summary_json.clone())
    }

    /// The finished episode's output problems: files or the recording that could not be
    /// written, and the error that ended it.
    fn output_errors(&self) -> Vec<String> {
        self.ep.finished().map_or_else(Vec::new, |f| {
            f.write_errors
                .iter()
                .cloned()
                .chain(f.error.clone())
                .collect()
        })
    }

    #[getter]
    fn command_names(&self) -> Vec<String> {
        self.sim().command_names()
    }
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.sim()
            .model()
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect()
    }
    #[getter]
    fn estimator_names(&self) -> Vec<String> {
        self.sim()
            .estimator_kinds()
            .iter()
            .map(|k| k.name().to_string())
            .collect()
    }
    #[getter]
    fn feedback_name(&self) -> String {
        self.sim().scene().estimation.feedback.name().to_string()
    }
    #[getter]
    fn engage_s(&self) -> f64 {
        self.sim().engage_s()
    }
    #[getter]
    fn control_hz(&self) -> f64 {
        self.sim().scene().rates.control_hz
    }
    #[getter]
    fn duration_s(&self) -> f64 {
        self.sim().scene().duration_s
    }
    #[getter]
    fn time(&self) -> f64 {
        self.sim().time_s()
    }
    #[getter]
    fn tick(&self) -> usize {
        self.ep.tick()
    }
    #[getter]
    fn ticks(&self) -> usize {
        self.ep.ticks()
    }
    #[getter]
    fn done(&self) -> bool {
        self.ep.is_done()
    }
    #[getter]
    fn error(&self) -> Option<String> {
        self.ep.error().map(str::to_string)
    }
    #[getter]
    fn scene_name(&self) -> String {
        self.sim().scene().name.clone()
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.sim().scene().seed
    }
    #[getter]
    fn has_path(&self) -> bool {
        self.sim().path().is_some()
    }

    /// The scene's joint-controller kind and gains per joint (`kp`, `kv`, `ka`, `ki`, `kd`),
    /// None without `[control]`.
    fn control(&self) -> Option<(String, Vec<(String, [f64; 5])>)> {
        let c = self.sim().scene().control.as_ref()?;
        let kind = serde_json::to_value(c.kind)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let gains = self.sim().scene_gains()?;
        Some((
            kind,
            self.sim()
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
        self.sim().sensors().map_or_else(Vec::new, |s| {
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
            stage: sim.sim().estimator_stage(kind).map_err(raise)?,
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
            stage: sim.sim().feedback_stage(),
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
            controller: sim.sim().controller_stage().map_err(raise)?,
            dt: 1.0 / sim.sim().scene().rates.control_hz,
            joints: sim.sim().model().joints.len(),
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
