//! Running a test file's cases on the sweep engine (parallel, deterministic, resumable: one
//! parameter point, one case per seed, each keeping its telemetry) and judging them.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use serde::Serialize;

use super::evaluate::{judge_case, label, over_seeds, CaseResult, Telemetry, Verdict};
use super::external::Driver;
use super::spec::{read, Subject, Test};
use crate::error::{Error, Result};
use crate::study::sweep::exec::{self, Keep, RunOptions};
use crate::study::sweep::results::{case_dir, read_record};
use crate::study::sweep::Sweep;

/// How `boomlab test` runs.
#[derive(Clone, Debug)]
pub struct TestOptions {
    /// Where each test's runs go (`DIR/<test name>/`).
    pub out: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// Replaces every test's `seeds`.
    pub seeds: Option<usize>,
    /// Rewrite the baseline of every failing tube from the test's first run.
    pub update_baselines: bool,
}

/// One run of a test: its seed, its folder and whether it finished.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// The run's scene seed.
    pub seed: u64,
    /// Where its outputs are.
    pub dir: PathBuf,
    /// `ok`, or why the run failed.
    pub status: String,
    /// Its wall time (s).
    pub wall_s: f64,
}

/// A test file's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct TestReport {
    /// The test's name.
    pub name: String,
    /// The test file.
    pub file: PathBuf,
    /// Each criterion's verdict, in the file's order.
    pub verdicts: Vec<Verdict>,
    /// The runs.
    pub runs: Vec<RunRecord>,
    /// The command that reruns one seed of this test alone (`{seed}` and `{out}` to fill).
    pub reproduce: String,
    /// For each seed a criterion failed on (built-in controllers), its run again with a Rerun
    /// recording that marks each violation on `events` at its time.
    pub recordings: Vec<(u64, PathBuf)>,
    /// Why the test did not run, when it did not (a Python controller outside Python).
    pub skipped: Option<String>,
}

impl TestReport {
    /// Whether every required criterion holds.
    pub fn passed(&self) -> bool {
        self.verdicts.iter().all(|v| v.pass || !v.required)
    }

    /// The runs' wall time in all (s; +0 without runs: an empty `sum` of floats is −0, which
    /// JUnit's time pattern refuses).
    pub fn wall_s(&self) -> f64 {
        self.runs.iter().fold(0.0, |a, r| a + r.wall_s.max(0.0))
    }
}

/// The test files under `paths` (files as given, folders searched recursively for `.toml`
/// files with a `[test]` table), sorted, each once.
pub fn find(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut stack = vec![p.clone()];
            while let Some(d) = stack.pop() {
                let entries = std::fs::read_dir(&d).map_err(|e| Error::io(&d, e))?;
                for e in entries {
                    let e = e.map_err(|e| Error::io(&d, e))?;
                    let path = e.path();
                    if path.is_dir() {
                        stack.push(path);
                    } else if super::spec::is_test_file(&path) {
                        out.push(path);
                    }
                }
            }
        } else if p.exists() {
            out.push(p.clone());
        } else {
            return Err(Error::io(
                p,
                std::io::Error::from(std::io::ErrorKind::NotFound),
            ));
        }
    }
    out.sort();
    out.dedup();
    Ok(out)
}

/// The sweep a test runs: one point, `seeds` cases, the test's scene and overrides.
fn sweep_text(test: &Test, seeds: usize) -> String {
    let t = &test.file.test;
    let mut s = toml::Table::new();
    s.insert("name".into(), toml::Value::String(test.name.clone()));
    s.insert("experiment".into(), toml::Value::String("run".into()));
    if let Some(p) = test.scene_path() {
        s.insert(
            "scene".into(),
            toml::Value::String(p.to_string_lossy().into()),
        );
    }
    s.insert("seed".into(), toml::Value::Integer(t.seed as i64));
    s.insert("seeds_per_point".into(), toml::Value::Integer(seeds as i64));
    s.insert(
        "set".into(),
        toml::Value::Array(t.set.iter().cloned().map(toml::Value::String).collect()),
    );
    // Each case's record holds its whole summary, which the criteria read; the sweep's own
    // table keeps the simulated time alone (a field a criterion names but the runs lack is
    // then reported against the test file's criterion, not the generated sweep).
    s.insert(
        "metrics".into(),
        toml::Value::Array(vec![toml::Value::String("sim_time_s".into())]),
    );
    let mut top = toml::Table::new();
    top.insert("sweep".into(), toml::Value::Table(s));
    format!(
        "# The runs of the test {} ({}), written by `boomlab test`.\n{}",
        test.name,
        test.path.display(),
        toml::to_string(&top).expect("toml")
    )
}

/// Runs one test file's cases into `opts.out/<name>/` and judges them. A test whose controller
/// is a Python callable is skipped (it runs through [`run_test_driven`] with a [`Driver`]).
pub fn run_test(path: &Path, opts: &TestOptions, stop: &AtomicBool) -> Result<TestReport> {
    run_test_driven(path, opts, stop, None)
}

/// [`run_test`], with `driver` running the cases of a test whose controller is a Python
/// callable.
pub fn run_test_driven(
    path: &Path,
    opts: &TestOptions,
    stop: &AtomicBool,
    driver: Option<Driver>,
) -> Result<TestReport> {
    let test = read(path)?;
    let python = test
        .file
        .test
        .controller
        .as_ref()
        .and_then(|c| c.python.clone());
    if python.is_some() && driver.is_none() {
        return Ok(skipped(
            &test,
            "its controller is a Python callable: run it with pytest (the boomlab plugin) or boomlab.testing.run_test",
        ));
    }
    let seeds = opts.seeds.unwrap_or(test.file.test.seeds);
    let dir = opts.out.join(&test.name);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let file = dir.join("test_sweep.toml");
    let text = sweep_text(&test, seeds);
    // A folder of another version of the test starts afresh.
    if std::fs::read_to_string(&file).is_ok_and(|old| old != text) {
        let runs = dir.join("runs");
        let _ = std::fs::remove_dir_all(&runs);
    }
    std::fs::write(&file, &text).map_err(|e| Error::io(&file, e))?;
    let sweep = Sweep::load(&file, false).map_err(|e| Error::Test {
        file: path.to_path_buf(),
        msg: format!("the scene or its overrides: {e}"),
    })?;
    let runs_dir = dir.join("runs");
    let run_opts = RunOptions {
        out: runs_dir.clone(),
        jobs: opts.jobs,
        keep: Keep::Telemetry,
        shard: None,
    };
    match (&test.file.test.controller, python, driver) {
        (None, _, _) => {
            exec::run(&sweep, &run_opts, stop, &|_| {})?;
        }
        (Some(_), Some(python), Some(driver)) => {
            super::external::run_driven(&test, &sweep, &runs_dir, &python, driver, stop)?
        }
        (Some(c), _, _) => super::external::run_cases(&test, &sweep, &runs_dir, c)?,
    }
    crate::sim::check_stop()?;
    let test_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let baseline_path = |i: usize| match &test.subjects[i] {
        Subject::Tube(t) => Some(test_dir.join(&t.baseline)),
        _ => None,
    };
    let read_baselines = || -> Vec<Option<Telemetry>> {
        (0..test.subjects.len())
            .map(|i| baseline_path(i).and_then(|p| Telemetry::read(&p).ok()))
            .collect()
    };
    let mut baselines = read_baselines();
    let mut notes: Vec<Option<String>> = vec![None; test.subjects.len()];
    let judge_all =
        |baselines: &[Option<Telemetry>]| -> Result<(Vec<RunRecord>, Vec<Vec<(u64, CaseResult)>>)> {
            let mut runs = Vec::new();
            let mut per_case: Vec<Vec<(u64, CaseResult)>> = vec![Vec::new(); test.subjects.len()];
            for id in sweep.ids(None) {
                let rec = read_record(&runs_dir, id, &sweep.fingerprint)?;
                let cdir = case_dir(&runs_dir, id);
                runs.push(RunRecord {
                    seed: rec.seed,
                    dir: cdir.clone(),
                    status: rec.error.clone().unwrap_or_else(|| rec.status.clone()),
                    wall_s: rec.wall_s,
                });
                let tel = Telemetry::read(&cdir.join("telemetry.csv")).ok();
                for (i, (e, sub)) in test.file.expect.iter().zip(&test.subjects).enumerate() {
                    let r = if rec.status != "ok" {
                        CaseResult {
                            pass: false,
                            value: None,
                            violation: None,
                            actual: format!(
                                "the run failed: {}",
                                rec.error.clone().unwrap_or_default()
                            ),
                        }
                    } else {
                        judge_case(e, sub, &rec.result, tel.as_ref(), baselines[i].as_ref())
                            .map_err(|m| Error::Test {
                                file: path.to_path_buf(),
                                msg: format!("field `expect[{i}]` (`{}`): {m}", e.name),
                            })?
                    };
                    per_case[i].push((rec.seed, r));
                }
            }
            Ok((runs, per_case))
        };
    let (mut runs, mut per_case) = judge_all(&baselines)?;
    // A tube without its baseline, or a failing one under --update-baselines, gets one from the
    // first run, and the runs are judged again against it.
    let first = sweep.ids(None).first().map(|&id| case_dir(&runs_dir, id));
    let mut wrote = false;
    for i in 0..test.subjects.len() {
        let (Some(p), Subject::Tube(tb), Some(first)) =
            (baseline_path(i), &test.subjects[i], &first)
        else {
            continue;
        };
        let failed = per_case[i].iter().any(|(_, r)| !r.pass);
        let missing = baselines[i].is_none();
        if missing || (opts.update_baselines && failed) {
            let tel = Telemetry::read(&first.join("telemetry.csv"))?;
            write_baseline(&p, &tel, tb)?;
            notes[i] = Some(if missing {
                format!("no baseline: wrote {} (new; check it in)", p.display())
            } else {
                format!(
                    "baseline {} rewritten from seed {}",
                    p.display(),
                    per_case[i][0].0
                )
            });
            wrote = true;
        }
    }
    if wrote {
        let missing_before: Vec<bool> = baselines.iter().map(Option::is_none).collect();
        baselines = read_baselines();
        let (r, mut p) = judge_all(&baselines)?;
        // A baseline that was missing fails its criterion this time, as new.
        for (i, was_missing) in missing_before.iter().enumerate() {
            if *was_missing && matches!(test.subjects[i], Subject::Tube(_)) {
                for (_, c) in &mut p[i] {
                    c.pass = false;
                }
            }
        }
        runs = r;
        per_case = p;
    }
    let verdicts: Vec<Verdict> = test
        .file
        .expect
        .iter()
        .zip(&test.subjects)
        .zip(&per_case)
        .zip(&notes)
        .map(|(((e, sub), rs), note)| {
            let mut v = over_seeds(e, &label(sub), rs);
            if let Some(n) = note {
                v.actual = format!("{} ({n})", v.actual);
            }
            v
        })
        .collect();
    let recordings = if test.file.test.controller.is_none() {
        record_failures(&sweep, &dir, &verdicts_of(&test, &per_case, &verdicts))?
    } else {
        Vec::new()
    };
    let t = &test.file.test;
    // `boomlab run` reruns a seed with the scene's own controller: for a test of the user's
    // controller that would not reproduce it, so there is no command.
    let mut reproduce = String::from("boomlab run");
    if let Some(scene) = &t.scene {
        let p = test.path.parent().unwrap_or(Path::new(".")).join(scene);
        reproduce.push_str(&format!(" {}", shell_word(&p.to_string_lossy())));
    }
    reproduce.push_str(" --seed {seed}");
    for s in &t.set {
        reproduce.push_str(&format!(" --set {}", shell_word(s)));
    }
    reproduce.push_str(" --out {out}");
    if t.controller.is_some() {
        reproduce.clear();
    }
    Ok(TestReport {
        name: test.name.clone(),
        file: path.to_path_buf(),
        verdicts,
        runs,
        reproduce,
        recordings,
        skipped: None,
    })
}

/// A test not run, each criterion listed as skipped with the reason.
fn skipped(test: &Test, why: &str) -> TestReport {
    let verdicts = test
        .file
        .expect
        .iter()
        .zip(&test.subjects)
        .map(|(e, sub)| Verdict {
            criterion: e.name.clone(),
            required: e.required,
            expected: label(sub),
            actual: format!("skipped: {why}"),
            pass: true,
            failing_seeds: Vec::new(),
            violation: None,
        })
        .collect();
    TestReport {
        name: test.name.clone(),
        file: test.path.clone(),
        verdicts,
        runs: Vec::new(),
        reproduce: String::new(),
        recordings: Vec::new(),
        skipped: Some(why.to_string()),
    }
}

/// Per failing seed, the markers of the criteria it failed: `(seed, [(t_s, text)])`; a
/// criterion without a violation time is marked at the run's end (`None`).
type SeedMarks = Vec<(u64, Vec<(Option<f64>, String)>)>;

fn verdicts_of(
    test: &Test,
    per_case: &[Vec<(u64, CaseResult)>],
    verdicts: &[Verdict],
) -> SeedMarks {
    let mut out: SeedMarks = Vec::new();
    for (i, v) in verdicts.iter().enumerate() {
        let Some((seed, _)) = v.failing_seeds.first() else {
            continue;
        };
        let case = per_case[i].iter().find(|(s, _)| s == seed);
        let t = case.and_then(|(_, r)| r.violation).map(|x| x.t_s);
        let text = format!(
            "{} `{}` {}: {} (expected {})",
            super::evaluate::verdict_word(false, v.required),
            test.name,
            v.criterion,
            case.map_or(v.actual.clone(), |(_, r)| r.actual.clone()),
            v.expected
        );
        match out.iter_mut().find(|(s, _)| s == seed) {
            Some((_, m)) => m.push((t, text)),
            None => out.push((*seed, vec![(t, text)])),
        }
    }
    out
}

/// Runs each failing seed again into `dir/seed_<S>/` with a recording whose `events` mark the
/// violations, so that a user opens the failure at once.
fn record_failures(sweep: &Sweep, dir: &Path, marks: &SeedMarks) -> Result<Vec<(u64, PathBuf)>> {
    let mut out = Vec::new();
    if marks.is_empty() {
        return Ok(out);
    }
    let end = test_end(sweep)?;
    for (seed, m) in marks {
        let seed_dir = dir.join(format!("seed_{seed}"));
        let rrd = seed_dir.join("recording.rrd");
        let opts = crate::experiments::run::RunOptions {
            out_dir: Some(seed_dir.clone()),
            seed: Some(*seed),
            sets: sweep.file.sweep.set.clone(),
            record: crate::viz::RecordOptions {
                save: Some(rrd.clone()),
                markers: m
                    .iter()
                    .map(|(t, text)| (t.unwrap_or(end), text.clone()))
                    .collect(),
                ..Default::default()
            },
            ..Default::default()
        };
        let o = crate::experiments::run::run_scene(&sweep.base, &opts)?;
        if let Some(p) = o.rrd {
            out.push((*seed, p));
        }
    }
    Ok(out)
}

/// The test's runs' simulated end (s).
fn test_end(sweep: &Sweep) -> Result<f64> {
    let (scene, _) = crate::scene::load(&sweep.base, &sweep.file.sweep.set)?;
    Ok(scene.duration_s)
}

/// Writes a tube's baseline: `t` and its channels from a run's telemetry, every `decimate`-th
/// tick and the last, each number in its shortest form that reads back to the same value.
fn write_baseline(path: &Path, tel: &Telemetry, tb: &super::spec::TubeSpec) -> Result<()> {
    let mut cols = vec![("t".to_string(), tel.t.as_slice())];
    for c in &tb.channels {
        let y = tel.columns.get(c).ok_or_else(|| Error::Test {
            file: path.to_path_buf(),
            msg: format!("no telemetry column `{c}` for the baseline"),
        })?;
        cols.push((c.clone(), y.as_slice()));
    }
    let mut s = cols
        .iter()
        .map(|(n, _)| n.as_str())
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    for i in crate::numerics::assess::decimate_indices(tel.t.len(), tb.decimate) {
        let row: Vec<String> = cols.iter().map(|(_, y)| format!("{}", y[i])).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}

/// A word quoted for a POSIX shell where it needs it.
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}
