//! The test file: what a run must achieve. A `[test]` table names the scene (a file, or the
//! embedded default), its `set` overrides and how many seeds it runs; each `[[expect]]` is one
//! criterion on the runs' outputs: a bound on a `summary.json` field, a step-response figure, a
//! temporal assessment of a telemetry channel (always, eventually, stays within), or a
//! trigger–response. Every table refuses unknown keys; [`read`] checks every criterion and
//! names the file and the field at fault.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{one_line, Error, Result};
use crate::numerics::assess::Bound;

/// A test file as written.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TestFile {
    /// What runs.
    pub test: TestTable,
    /// The criteria, each a `[[expect]]` table; at least one.
    pub expect: Vec<Expect>,
}

/// The `[test]` table: the case the criteria judge.
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TestTable {
    /// The test's name in reports (default: the file stem).
    #[serde(default)]
    pub name: String,
    /// What the test is for (a note for the reader).
    #[serde(default)]
    pub description: String,
    /// The scene, relative to the test file (default: the embedded default scene,
    /// `scenes/hiab_path_sfc_mems.toml`).
    #[serde(default)]
    pub scene: Option<PathBuf>,
    /// `KEY=VALUE` overrides of the scene (as `--set`).
    #[serde(default)]
    pub set: Vec<String>,
    /// How many runs, each with its own seed (≥ 1; `--seeds` overrides it).
    #[serde(default = "one")]
    pub seeds: usize,
    /// The test's seed: run r's scene seed derives from it and r, as a sweep's cases do.
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// The user's own controller instead of the scene's: a command started for each run and
    /// handed the lockstep socket's address (default: the scene's built-in controller).
    #[serde(default)]
    pub controller: Option<ControllerSpec>,
}

/// The user's own controller under test, one of two kinds. `command`: `boomlab test` starts it
/// for each run, in the test file's folder, with `{address}` in its arguments (and the
/// environment variable `BOOMLAB_ADDRESS`) set to the address the run listens on
/// (`tcp://127.0.0.1:PORT`); the run drives its valves from the command's frames (the lockstep
/// socket, as `boomlab run --controller`), and the command's output goes to `controller.log` in
/// the run's folder. `python`: a Python callable that drives the Python package's `Sim`, run by
/// the pytest plugin (or `boomlab.testing.run_test`); `boomlab test` skips such a test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The program and its arguments, e.g. `["python3", "my_controller.py", "{address}"]`.
    #[serde(default)]
    pub command: Vec<String>,
    /// A Python callable, `module:function` (the module importable from the test file's folder)
    /// or `path/to/file.py:function` (relative to the test file). It is called with each run's
    /// `boomlab.Sim` and either returns the per-tick controller (`observation -> commands`),
    /// which then runs the episode, or drives the `Sim` to its end itself and returns None.
    #[serde(default)]
    pub python: Option<String>,
    /// The socket's frames: `binary` (default) or `json`.
    #[serde(default)]
    pub format: FrameFormat,
    /// How long the command may take to exit after its run has ended (s; default 10); then it
    /// is killed.
    #[serde(default = "ten_s")]
    pub exit_timeout_s: f64,
}

fn ten_s() -> f64 {
    10.0
}

/// The lockstep socket's frames.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum FrameFormat {
    /// Little-endian binary frames with a 20-byte header.
    #[default]
    Binary,
    /// One JSON object per line.
    Json,
}

fn one() -> usize {
    1
}

fn one_u64() -> u64 {
    1
}

fn yes() -> bool {
    true
}

/// One criterion (`[[expect]]`): exactly one subject (`summary`, `step`, `always`,
/// `eventually`, `stays`, `trigger` or `tube`) and the bound (`le`, `ge`, `within`) it is held
/// to (a tube has its own tolerances instead).
#[derive(Clone, Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// The criterion's name in reports.
    pub name: String,
    /// A failing required criterion fails the test (exit 1); an optional one warns.
    #[serde(default = "yes")]
    pub required: bool,
    /// A field of the run's `summary.json` by dotted path (e.g. `e_c_max_m`,
    /// `joints.lift.q_err_rms_rad`, `stable`: a boolean is 1 when true), held to the bound.
    #[serde(default)]
    pub summary: Option<String>,
    /// A step-response figure of a telemetry channel.
    #[serde(default)]
    pub step: Option<StepSpec>,
    /// A telemetry channel every sample of which, from `after_s` (to `until_s`), holds the bound.
    #[serde(default)]
    pub always: Option<String>,
    /// A telemetry channel some sample of which, from `after_s` (to `until_s`), holds the bound.
    #[serde(default)]
    pub eventually: Option<String>,
    /// A telemetry channel that, after `after_s`, enters the bound and stays within it for at
    /// least `hold_s`.
    #[serde(default)]
    pub stays: Option<String>,
    /// Trigger–response: whenever the trigger channel has moved, the response channel holds the
    /// bound within `within_s`.
    #[serde(default)]
    pub trigger: Option<TriggerSpec>,
    /// A tube around a stored baseline of chosen channels.
    #[serde(default)]
    pub tube: Option<TubeSpec>,
    /// Temporal assessments: the window's start (s; default 0).
    #[serde(default)]
    pub after_s: f64,
    /// Temporal assessments: the window's end (s; default the run's end).
    #[serde(default)]
    pub until_s: Option<f64>,
    /// `stays`: how long the channel must stay within the bound (s).
    #[serde(default)]
    pub hold_s: Option<f64>,
    /// Upper bound: the value must be ≤ this.
    #[serde(default)]
    pub le: Option<f64>,
    /// Lower bound: the value must be ≥ this.
    #[serde(default)]
    pub ge: Option<f64>,
    /// The value must lie in [lo, hi].
    #[serde(default)]
    pub within: Option<[f64; 2]>,
    /// How the seeds' results combine (default: every seed must pass).
    #[serde(default)]
    pub over_seeds: OverSeeds,
}

/// A step response to measure (as MATLAB's `stepinfo`): over [`t0_s`, `t1_s`] of `channel`,
/// initial value at t0, final value at t1; rise time 10–90 %, settling time into a band of
/// `band` times the step, overshoot and undershoot as fractions of the step, steady-state
/// error against `reference`'s value at t1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// The telemetry channel (a `telemetry.csv` column, e.g. `lift_q`).
    pub channel: String,
    /// Where the step starts (s).
    pub t0_s: f64,
    /// Where it ends: the final value is read here (s).
    pub t1_s: f64,
    /// The settling band, a fraction of the step (default 0.02).
    #[serde(default = "two_percent")]
    pub band: f64,
    /// A channel whose value at t1 is the target, for the steady-state error (e.g. `lift_q_ref`).
    #[serde(default)]
    pub reference: Option<String>,
    /// The figure held to the bound.
    pub figure: StepFigure,
}

fn two_percent() -> f64 {
    0.02
}

/// A step-response figure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StepFigure {
    /// From 10 % to 90 % of the step (s).
    RiseTimeS,
    /// From t0 until the channel stays within the band around its final value (s).
    SettlingTimeS,
    /// The peak beyond the final value, a fraction of the step.
    Overshoot,
    /// The largest excursion against the step's direction, a fraction of the step.
    Undershoot,
    /// |reference − final value| at t1 (the channel's unit).
    SteadyStateError,
}

impl StepFigure {
    /// The figure's name as written.
    pub fn name(self) -> &'static str {
        match self {
            StepFigure::RiseTimeS => "rise_time_s",
            StepFigure::SettlingTimeS => "settling_time_s",
            StepFigure::Overshoot => "overshoot",
            StepFigure::Undershoot => "undershoot",
            StepFigure::SteadyStateError => "steady_state_error",
        }
    }
}

/// A trigger and the response it asks for.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TriggerSpec {
    /// The trigger channel (e.g. `lift_q_ref`).
    pub channel: String,
    /// The trigger fires when the channel has moved by more than this since it last fired.
    pub moved: f64,
    /// The response channel held to the bound (e.g. `e_c`).
    pub response: String,
    /// How long after the trigger the response may take (s).
    pub within_s: f64,
}

/// A tube around a baseline: each channel of every run within max(`atol`, `rtol`·|baseline|)
/// of the stored baseline, the run's value allowed to match the baseline anywhere within
/// ±`time_tol_s`. A missing baseline fails the criterion and is written from the first seed's
/// run, as new; `boomlab test --update-baselines` rewrites the baseline of a failing tube.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TubeSpec {
    /// The telemetry channels compared (e.g. `["lift_q", "tilt_q"]`).
    pub channels: Vec<String>,
    /// The baseline CSV (`t` and the channels), relative to the test file.
    pub baseline: PathBuf,
    /// Absolute tolerance, in each channel's unit (≥ 0).
    #[serde(default)]
    pub atol: f64,
    /// Relative tolerance, a fraction of |baseline| (≥ 0).
    #[serde(default)]
    pub rtol: f64,
    /// Time tolerance (s, ≥ 0).
    #[serde(default)]
    pub time_tol_s: f64,
    /// The baseline keeps every n-th tick of the run (and the last), so that its diff stays
    /// small and readable (default 10).
    #[serde(default = "ten")]
    pub decimate: usize,
}

fn ten() -> usize {
    10
}

/// How a criterion's results over the seeds combine.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OverSeeds {
    /// Pass when the lower end of the Wilson score interval of the seeds' pass rate is at least
    /// this (0–1), instead of every seed passing.
    #[serde(default)]
    pub pass_rate: Option<f64>,
    /// The interval's confidence (default 0.95).
    #[serde(default)]
    pub confidence: Option<f64>,
    /// Hold this quantile (0–1) of the value over the seeds to the bound, instead of each seed's
    /// value (`summary` and `step` criteria).
    #[serde(default)]
    pub quantile: Option<f64>,
}

/// What a criterion looks at, once checked.
#[derive(Clone, Debug, PartialEq)]
pub enum Subject {
    /// A `summary.json` field.
    Summary(String),
    /// A step-response figure.
    Step(StepSpec),
    /// Always, eventually or stays, on a channel.
    Temporal {
        /// Which assessment.
        kind: Temporal,
        /// The channel.
        channel: String,
    },
    /// A trigger and its response.
    Trigger(TriggerSpec),
    /// A tube around a baseline.
    Tube(TubeSpec),
}

/// A temporal assessment's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Temporal {
    /// Every sample in the window holds the bound.
    Always,
    /// Some sample in the window holds it.
    Eventually,
    /// The channel enters the bound and stays for `hold_s`.
    Stays,
}

impl Expect {
    /// The bound the criterion's value is held to.
    pub fn bound(&self) -> Bound {
        Bound {
            le: self.le,
            ge: self.ge,
            within: self.within,
        }
    }

    /// The criterion's one subject, checked; the message names the field.
    pub fn subject(&self) -> std::result::Result<Subject, String> {
        let mut given = Vec::new();
        if let Some(f) = &self.summary {
            given.push(Subject::Summary(f.clone()));
        }
        if let Some(s) = &self.step {
            given.push(Subject::Step(s.clone()));
        }
        for (kind, c) in [
            (Temporal::Always, &self.always),
            (Temporal::Eventually, &self.eventually),
            (Temporal::Stays, &self.stays),
        ] {
            if let Some(c) = c {
                given.push(Subject::Temporal {
                    kind,
                    channel: c.clone(),
                });
            }
        }
        if let Some(t) = &self.trigger {
            given.push(Subject::Trigger(t.clone()));
        }
        if let Some(t) = &self.tube {
            given.push(Subject::Tube(t.clone()));
        }
        match given.len() {
            1 => Ok(given.remove(0)),
            0 => {
                Err("give one of summary, step, always, eventually, stays, trigger or tube".into())
            }
            _ => Err(
                "give only one of summary, step, always, eventually, stays, trigger or tube".into(),
            ),
        }
    }
}

/// A checked test file: its path, its name and the file as written.
#[derive(Clone, Debug)]
pub struct Test {
    /// The file.
    pub path: PathBuf,
    /// The test's name (the `[test]` table's, or the file stem).
    pub name: String,
    /// The file as written.
    pub file: TestFile,
    /// Each criterion's subject, in order.
    pub subjects: Vec<Subject>,
}

impl Test {
    /// The test's scene file, absolute (None: the embedded default).
    pub fn scene_path(&self) -> Option<PathBuf> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let scene = self.file.test.scene.as_ref()?;
        Some(std::path::absolute(dir.join(scene)).unwrap_or_else(|_| dir.join(scene)))
    }
}

/// Whether a TOML file is a test file: it has a `[test]` table and an `[[expect]]` (so that
/// another project's TOML with a `[test]` table is not taken for one).
pub fn is_test_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "toml")
        && std::fs::read_to_string(path).is_ok_and(|t| {
            t.lines().any(|l| l.trim() == "[test]") && t.lines().any(|l| l.trim() == "[[expect]]")
        })
}

/// Reads and checks a test file; a bad one is refused in one line naming the file and field.
pub fn read(path: &Path) -> Result<Test> {
    let bad = |msg: String| Error::Test {
        file: path.to_path_buf(),
        msg,
    };
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let table = toml::from_str::<toml::Table>(&text)
        .map_err(|e| bad(format!("not valid TOML: {}", one_line(e.message()))))?;
    let file: TestFile =
        serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
            let at = e.path().to_string();
            let inner = one_line(&e.into_inner().to_string());
            if at == "." || at.is_empty() {
                bad(inner)
            } else {
                bad(format!("field `{at}`: {inner}"))
            }
        })?;
    let t = &file.test;
    if t.seeds == 0 {
        return Err(bad("field `test.seeds`: must be at least 1".into()));
    }
    if let Some(c) = &t.controller {
        match (&c.python, c.command.is_empty()) {
            (Some(_), false) => {
                return Err(bad(
                    "field `test.controller.python`: give command or python, not both".into(),
                ))
            }
            (Some(p), true) => {
                let (module, function) = p.rsplit_once(':').unwrap_or(("", ""));
                if module.is_empty() || function.is_empty() {
                    return Err(bad(format!(
                        "field `test.controller.python`: {p:?} is not `module:function` or `file.py:function`"
                    )));
                }
            }
            (None, _) if c.command.is_empty() || c.command[0].is_empty() => {
                return Err(bad(
                    "field `test.controller.command`: name the program to start (or give python = \"module:function\")".into(),
                ))
            }
            (None, _) => {}
        }
        if !(c.exit_timeout_s > 0.0 && c.exit_timeout_s.is_finite()) {
            return Err(bad(
                "field `test.controller.exit_timeout_s`: must be > 0".into()
            ));
        }
    }
    if file.expect.is_empty() {
        return Err(bad(
            "field `expect`: give at least one [[expect]] criterion".into(),
        ));
    }
    let mut subjects = Vec::new();
    for (i, e) in file.expect.iter().enumerate() {
        let at = |f: &str| format!("field `expect[{i}].{f}` (`{}`)", e.name);
        subjects.push(check_expect(e, &at).map_err(bad)?);
    }
    let name = if t.name.is_empty() {
        path.file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default()
    } else {
        t.name.clone()
    };
    Ok(Test {
        path: path.to_path_buf(),
        name,
        file,
        subjects,
    })
}

/// Checks one criterion and gives its subject; `at(field)` names a field in the message (as
/// ``field `expect[0].le` (`max e_c`)``).
pub fn check_expect(
    e: &Expect,
    at: &dyn Fn(&str) -> String,
) -> std::result::Result<Subject, String> {
    let s = e.subject().map_err(|m| format!("{}: {m}", at("summary")))?;
    let b = e.bound();
    if let Subject::Tube(tb) = &s {
        if !b.is_empty() {
            return Err(format!(
                "{}: a tube takes atol, rtol and time_tol_s, not le, ge or within",
                at("le")
            ));
        }
        let ok = |v: f64| v.is_finite() && v >= 0.0;
        if tb.channels.is_empty() {
            return Err(format!(
                "{}: name at least one channel",
                at("tube.channels")
            ));
        }
        if !(ok(tb.atol) && ok(tb.rtol) && ok(tb.time_tol_s)) || tb.atol + tb.rtol == 0.0 {
            return Err(format!(
                "{}: atol, rtol and time_tol_s must be ≥ 0, and atol or rtol > 0",
                at("tube")
            ));
        }
        if tb.decimate == 0 {
            return Err(format!("{}: must be at least 1", at("tube.decimate")));
        }
    } else if b.is_empty() {
        return Err(format!("{}: give le, ge or within", at("le")));
    }
    if let Some([lo, hi]) = e.within {
        if !(lo <= hi) {
            return Err(format!("{}: [{lo}, {hi}] is empty", at("within")));
        }
    }
    for (f, v) in [("le", e.le), ("ge", e.ge)] {
        if v.is_some_and(|v| !v.is_finite()) {
            return Err(format!("{}: must be finite", at(f)));
        }
    }
    if !(e.after_s >= 0.0 && e.after_s.is_finite()) {
        return Err(format!("{}: must be ≥ 0", at("after_s")));
    }
    if e.until_s.is_some_and(|u| !(u > e.after_s)) {
        return Err(format!("{}: must be after after_s", at("until_s")));
    }
    match &s {
        Subject::Temporal {
            kind: Temporal::Stays,
            ..
        } => {
            if !e.hold_s.is_some_and(|h| h > 0.0 && h.is_finite()) {
                return Err(format!("{}: `stays` needs hold_s > 0", at("hold_s")));
            }
        }
        _ if e.hold_s.is_some() => {
            return Err(format!("{}: only `stays` takes hold_s", at("hold_s")));
        }
        _ => {}
    }
    if let Subject::Step(st) = &s {
        if !(st.t1_s > st.t0_s && st.t0_s >= 0.0) {
            return Err(format!("{}: needs 0 ≤ t0_s < t1_s", at("step")));
        }
        if !(st.band > 0.0 && st.band < 1.0) {
            return Err(format!("{}: band must be in (0, 1)", at("step.band")));
        }
        if st.figure == StepFigure::SteadyStateError && st.reference.is_none() {
            return Err(format!(
                "{}: steady_state_error needs a reference channel",
                at("step.reference")
            ));
        }
    }
    if let Subject::Trigger(tr) = &s {
        if !(tr.moved > 0.0 && tr.within_s > 0.0) {
            return Err(format!(
                "{}: needs moved > 0 and within_s > 0",
                at("trigger")
            ));
        }
    }
    let o = &e.over_seeds;
    if o.pass_rate.is_some() && o.quantile.is_some() {
        return Err(format!(
            "{}: give pass_rate or quantile, not both",
            at("over_seeds")
        ));
    }
    if o.pass_rate.is_some_and(|p| !(0.0..=1.0).contains(&p)) {
        return Err(format!("{}: must be in [0, 1]", at("over_seeds.pass_rate")));
    }
    if o.confidence.is_some_and(|c| !(c > 0.0 && c < 1.0)) {
        return Err(format!(
            "{}: must be in (0, 1)",
            at("over_seeds.confidence")
        ));
    }
    if let Some(q) = o.quantile {
        if !(0.0..=1.0).contains(&q) {
            return Err(format!("{}: must be in [0, 1]", at("over_seeds.quantile")));
        }
        if !matches!(s, Subject::Summary(_) | Subject::Step(_)) {
            return Err(format!(
                "{}: a quantile needs a value per seed (summary or step)",
                at("over_seeds.quantile")
            ));
        }
    }
    Ok(s)
}

/// The test file's JSON Schema (draft 7).
pub fn test_schema() -> serde_json::Value {
    crate::scene::schema::root_schema::<TestFile>(
        "boomlab test file",
        "A test: a scene run over seeds and the criteria its runs must meet (`boomlab test FILE`).",
    )
}
