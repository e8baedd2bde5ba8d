//! One FMU instance as FMI 2.0's co-simulation state machine sees it, in Rust types: the FMU's
//! library (`fmu/`) turns each `fmi2…` call into one of these methods and each `Err` into
//! `fmi2Error` with the message through the logger. Instances share nothing.
//!
//! The parameters (the seed, `sets`, `out` and the scene keys) apply when the episode is built:
//! at the first output read in initialization mode or at `fmi2ExitInitializationMode`,
//! whichever comes first; a parameter set after that (in initialization mode) builds it again.
//! Each scene key is a `--set KEY=VALUE` after the FMU's own overrides and those of `sets`.

use std::path::{Path, PathBuf};

use super::interface::{Interface, Kind, Start};
use super::package::Manifest;
use crate::experiments::toolkit::episode::Episode;

/// Where an instance is in FMI's state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping (`fmi2DoStep`).
    StepMode,
    /// After `fmi2Terminate`.
    Terminated,
    /// After an error: only `fmi2Reset`, `fmi2Terminate` and `fmi2FreeInstance` are accepted.
    Failed,
}

/// How a communication step ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepEnd {
    /// Every tick of the step ran.
    Complete,
    /// The episode reached its end (the scene's duration, or the stop time) before or during
    /// the step: FMI's `fmi2Discard`, with `fmi2Terminated` true.
    Ended,
}

/// A parameter's or an input's current value.
#[derive(Clone, Debug, PartialEq)]
enum Value {
    Real(f64),
    Integer(i64),
    Str(String),
    None,
}

/// One instance of the FMU.
pub struct Instance {
    manifest: Manifest,
    resources: PathBuf,
    /// The variables, built from the resources' scene at instantiation.
    pub iface: Interface,
    values: Vec<Value>,
    phase: Phase,
    stop_time: Option<f64>,
    episode: Option<Episode>,
    /// The tick the importer's time is at (the episode's).
    t: f64,
}

fn start_value(s: &Start) -> Value {
    match s {
        Start::None => Value::None,
        Start::Real(x) => Value::Real(*x),
        Start::Integer(n) => Value::Integer(*n),
        Start::Str(t) => Value::Str(t.clone()),
    }
}

impl Instance {
    /// An instance of the FMU whose resources are in `resources` (the folder `resources/` of
    /// the unpacked FMU); `guid` must be the description's.
    pub fn new(resources: &Path, guid: &str) -> Result<Instance, String> {
        let manifest = Manifest::read(resources)?;
        if manifest.guid != guid {
            return Err(format!(
                "the GUID {guid} is not this FMU's ({}): the modelDescription.xml and the resources are of different exports",
                manifest.guid
            ));
        }
        let (sim, iface) = manifest.build(resources, &[], None)?;
        drop(sim);
        let values = iface.vars.iter().map(|v| start_value(&v.start)).collect();
        Ok(Instance {
            manifest,
            resources: resources.to_path_buf(),
            iface,
            values,
            phase: Phase::Instantiated,
            stop_time: None,
            episode: None,
            t: 0.0,
        })
    }

    /// Where the instance is.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Marks the instance failed (after an error the importer must reset it).
    pub fn fail(&mut self) {
        self.phase = Phase::Failed;
    }

    fn expect_phase(&self, ok: &[Phase], what: &str) -> Result<(), String> {
        if ok.contains(&self.phase) {
            Ok(())
        } else {
            Err(format!(
                "{what} is not allowed now (the instance is {:?})",
                self.phase
            ))
        }
    }

    /// `fmi2SetupExperiment`: the start time must be 0; a stop time past the scene's duration
    /// lengthens the episode.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), String> {
        self.expect_phase(&[Phase::Instantiated], "fmi2SetupExperiment")?;
        if start != 0.0 {
            return Err(format!(
                "the start time must be 0 (the scene starts at rest at t = 0), not {start}"
            ));
        }
        if let Some(s) = stop {
            if !(s > 0.0 && s.is_finite()) {
                return Err(format!(
                    "the stop time must be a positive number of seconds, not {s}"
                ));
            }
        }
        self.stop_time = stop;
        Ok(())
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), String> {
        self.expect_phase(&[Phase::Instantiated], "fmi2EnterInitializationMode")?;
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// The overrides the parameters make, after the FMU's own: `sets`, then every scene key
    /// whose value differs from its start, then the stop time.
    fn overrides(&self) -> Result<Vec<String>, String> {
        let mut sets = Vec::new();
        for (v, val) in self.iface.vars.iter().zip(&self.values) {
            match (&v.kind, val) {
                (Kind::Sets, Value::Str(s)) => sets.extend(
                    s.split([';', '\n'])
                        .map(str::trim)
                        .filter(|l| !l.is_empty())
                        .map(str::to_string),
                ),
                (Kind::SceneKey(k), Value::Real(x)) if Some(*x) != v.start_real() => {
                    sets.push(format!("{k}={}", toml_number(*x)));
                }
                _ => {}
            }
        }
        Ok(sets)
    }

    fn seed(&self) -> Option<u64> {
        self.iface
            .vars
            .iter()
            .zip(&self.values)
            .find_map(|(v, val)| match (&v.kind, val, &v.start) {
                // Where it differs from its start (else the scene's seed, or that of `sets`).
                (Kind::Seed, Value::Integer(n), Start::Integer(s)) if n != s => Some(*n as u64),
                _ => None,
            })
    }

    fn out_dir(&self) -> Option<PathBuf> {
        self.iface
            .vars
            .iter()
            .zip(&self.values)
            .find_map(|(v, val)| match (&v.kind, val) {
                (Kind::Out, Value::Str(s)) if !s.is_empty() => Some(PathBuf::from(s)),
                _ => None,
            })
    }

    /// Builds the episode from the parameters; its variables must be the description's.
    fn build(&mut self) -> Result<(), String> {
        let mut sets = self.overrides()?;
        // A stop time past the episode's end (after the overrides) lengthens it; an earlier one
        // ends it at fmi2Terminate (a scene may not end before its path does).
        if let Some(stop) = self.stop_time {
            if stop > self.manifest.duration(&self.resources, &sets)? {
                sets.push(format!("duration_s={}", toml_number(stop)));
            }
        }
        let (sim, iface) = self.manifest.build(&self.resources, &sets, self.seed())?;
        let same = iface.vars.len() == self.iface.vars.len()
            && iface
                .vars
                .iter()
                .zip(&self.iface.vars)
                .all(|(a, b)| a.name == b.name && a.kind == b.kind);
        if !same {
            return Err(format!(
                "the overrides ({}) change the FMU's variables: export an FMU of the scene with them instead (boomlab fmu --set …)",
                sets.join("; ")
            ));
        }
        self.episode =
            Some(Episode::new(sim, false, self.out_dir(), false).map_err(|e| e.to_string())?);
        self.t = 0.0;
        Ok(())
    }

    /// `fmi2ExitInitializationMode`: the episode is built (if no output was read yet).
    pub fn exit_initialization(&mut self) -> Result<(), String> {
        self.expect_phase(&[Phase::Initialization], "fmi2ExitInitializationMode")?;
        if self.episode.is_none() {
            self.build()?;
        }
        self.phase = Phase::StepMode;
        Ok(())
    }

    /// `fmi2DoStep`: `h / T` control ticks with the inputs held, from `t` (the instance's
    /// time); [`StepEnd::Ended`] when the episode reaches its end first.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepEnd, String> {
        self.expect_phase(&[Phase::StepMode], "fmi2DoStep")?;
        let period = self.iface.control_period_s;
        let k = (h / period).round();
        if !(h > 0.0 && h.is_finite()) || k < 1.0 || (k * period - h).abs() > 1e-9 * period.max(h) {
            return Err(format!(
                "the communication step {h} s is not a positive multiple of the control period {period} s"
            ));
        }
        if (t - self.t).abs() > 1e-9 * period.max(t.abs()) {
            return Err(format!(
                "the step starts at t = {t} s but the FMU is at t = {} s",
                self.t
            ));
        }
        let u: Vec<f64> = self.values
            [self.iface.n_outputs..self.iface.n_outputs + self.iface.n_inputs]
            .iter()
            .map(|v| match v {
                Value::Real(x) => *x,
                _ => 0.0,
            })
            .collect();
        let ep = self.episode.as_mut().expect("an episode in step mode");
        for _ in 0..k as usize {
            if ep.is_done() && ep.error().is_none() {
                return Ok(StepEnd::Ended);
            }
            if let Err(e) = ep.step(&u) {
                self.t = ep.sim().time_s();
                return Err(format!("at t = {:.4} s: {e}", self.t));
            }
            self.t = ep.sim().time_s();
        }
        Ok(StepEnd::Complete)
    }

    /// The instance's time (s): the tick the episode is at.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Whether the episode has reached its end.
    pub fn terminated(&self) -> bool {
        self.episode.as_ref().is_some_and(Episode::is_done)
    }

    /// `fmi2Terminate`: the episode's outputs are finished.
    pub fn terminate(&mut self) -> Result<(), String> {
        if let Some(e) = self.episode.as_mut() {
            e.close();
        }
        if self.phase != Phase::Failed {
            self.phase = Phase::Terminated;
        }
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation, every variable at its start.
    pub fn reset(&mut self) {
        self.episode = None;
        self.values = self
            .iface
            .vars
            .iter()
            .map(|v| start_value(&v.start))
            .collect();
        self.stop_time = None;
        self.phase = Phase::Instantiated;
        self.t = 0.0;
    }

    fn var(&self, vr: u32, ty: &str) -> Result<usize, String> {
        match self.iface.var(vr) {
            Some(v) if v.type_name() == ty => Ok(vr as usize),
            Some(v) => Err(format!(
                "value reference {vr} is `{}`, a {}, not a {ty}",
                v.name,
                v.type_name()
            )),
            None => Err(format!("no variable has value reference {vr}")),
        }
    }

    /// `fmi2GetReal` of one variable.
    pub fn get_real(&mut self, vr: u32) -> Result<f64, String> {
        let i = self.var(vr, "Real")?;
        if let Kind::Output(k) = self.iface.vars[i].kind {
            self.expect_phase(
                &[Phase::Initialization, Phase::StepMode, Phase::Terminated],
                "reading an output",
            )?;
            if self.episode.is_none() {
                self.build()?;
            }
            return Ok(self.episode.as_ref().expect("built").observation()[k]);
        }
        match &self.values[i] {
            Value::Real(x) => Ok(*x),
            _ => Err(format!("`{}` has no value", self.iface.vars[i].name)),
        }
    }

    fn set(&mut self, i: usize, v: Value) -> Result<(), String> {
        let var = &self.iface.vars[i];
        match var.kind {
            Kind::Output(_) => {
                return Err(format!("`{}` is an output: it cannot be set", var.name))
            }
            Kind::Input(_) => {}
            _ => {
                self.expect_phase(
                    &[Phase::Instantiated, Phase::Initialization],
                    &format!("setting the parameter `{}`", var.name),
                )?;
                // A parameter set in initialization mode after an output was read builds the
                // episode again from the new values.
                self.episode = None;
            }
        }
        self.values[i] = v;
        Ok(())
    }

    /// `fmi2SetReal` of one variable (inputs must be finite).
    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<(), String> {
        let i = self.var(vr, "Real")?;
        if !x.is_finite() {
            return Err(format!(
                "`{}`: {x} is not a finite number",
                self.iface.vars[i].name
            ));
        }
        self.set(i, Value::Real(x))
    }

    /// `fmi2GetInteger` of one variable.
    pub fn get_integer(&self, vr: u32) -> Result<i64, String> {
        let i = self.var(vr, "Integer")?;
        match &self.values[i] {
            Value::Integer(n) => Ok(*n),
            _ => Err(format!("`{}` has no value", self.iface.vars[i].name)),
        }
    }

    /// `fmi2SetInteger` of one variable (the seed must be ≥ 0).
    pub fn set_integer(&mut self, vr: u32, n: i64) -> Result<(), String> {
        let i = self.var(vr, "Integer")?;
        if n < 0 {
            return Err(format!(
                "`{}`: must be ≥ 0, not {n}",
                self.iface.vars[i].name
            ));
        }
        self.set(i, Value::Integer(n))
    }

    /// `fmi2GetString` of one variable.
    pub fn get_string(&self, vr: u32) -> Result<&str, String> {
        let i = self.var(vr, "String")?;
        match &self.values[i] {
            Value::Str(s) => Ok(s),
            _ => Err(format!("`{}` has no value", self.iface.vars[i].name)),
        }
    }

    /// `fmi2SetString` of one variable.
    pub fn set_string(&mut self, vr: u32, s: &str) -> Result<(), String> {
        let i = self.var(vr, "String")?;
        self.set(i, Value::Str(s.to_string()))
    }
}

impl super::interface::Variable {
    fn start_real(&self) -> Option<f64> {
        match self.start {
            Start::Real(x) => Some(x),
            _ => None,
        }
    }
}

/// A number as a TOML value (integers keep a decimal point so that a float key reads it).
fn toml_number(x: f64) -> String {
    format!("{x:?}")
}
