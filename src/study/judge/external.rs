//! The user's own controller under test: for each run, the scene runs with its controller slot
//! emptied and listens on the lockstep socket (`boomlab run --controller`); the test's command
//! is started once the run listens, handed the address, and drives the valves. The runs go one
//! after another, each into the folder and record a sweep's case would have, so that judging
//! reads them alike.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::spec::{ControllerSpec, FrameFormat, Test};
use crate::error::{Error, Result};
use crate::experiments::run::{run_scene, Announce, ExternalController, RunOptions};
use crate::experiments::toolkit::lockstep::{protocol::Format, Address};
use crate::study::sweep::results::{case_dir, open_folder, write_record, CaseRecord};
use crate::study::sweep::Sweep;

/// One run of a test whose controller is a Python callable: the test's scene (None: the
/// embedded default), its overrides and the run's seed, into `out`; `python` the callable as
/// the file names it, `test_dir` the test file's folder.
pub struct DrivenCase {
    /// The scene file (absolute), or None for the embedded default.
    pub scene: Option<PathBuf>,
    /// The test's `set` overrides.
    pub sets: Vec<String>,
    /// The run's scene seed.
    pub seed: u64,
    /// Where the run writes its outputs.
    pub out: PathBuf,
    /// `module:function` or `file.py:function`.
    pub python: String,
    /// The test file's folder.
    pub test_dir: PathBuf,
}

/// What runs a [`DrivenCase`] (the Python package's plugin): the run's `summary.json` (None
/// when it wrote none) and why the run failed, if it did.
pub type Driver<'a> = &'a mut dyn FnMut(&DrivenCase) -> (Option<serde_json::Value>, Option<String>);

/// Runs every case of `sweep` (the test's seeds) with the command in `c` as the controller.
pub fn run_cases(test: &Test, sweep: &Sweep, runs_dir: &Path, c: &ControllerSpec) -> Result<()> {
    open_folder(runs_dir, sweep, None)?;
    let cwd = test.path.parent().unwrap_or(Path::new(".")).to_path_buf();
    for id in sweep.ids(None) {
        let case = sweep.case(id);
        let out = case_dir(runs_dir, id);
        std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
        let log = out.join("controller.log");
        let child: Arc<Mutex<Option<std::io::Result<Child>>>> = Arc::new(Mutex::new(None));
        let spawn = {
            let (child, cmd, cwd, log) =
                (child.clone(), c.command.clone(), cwd.clone(), log.clone());
            move |address: &str| {
                let args: Vec<String> = cmd[1..]
                    .iter()
                    .map(|a| a.replace("{address}", address))
                    .collect();
                let started = std::fs::File::create(&log).and_then(|f| {
                    let err = f.try_clone()?;
                    Command::new(&cmd[0])
                        .args(&args)
                        .current_dir(&cwd)
                        .env("BOOMLAB_ADDRESS", address)
                        .stdin(Stdio::null())
                        .stdout(Stdio::from(f))
                        .stderr(Stdio::from(err))
                        .spawn()
                });
                *child.lock().expect("child") = Some(started);
            }
        };
        let opts = RunOptions {
            out_dir: Some(out.clone()),
            seed: Some(case.seed),
            sets: sweep.file.sweep.set.clone(),
            no_record: true,
            controller: Some(ExternalController {
                address: Address::parse("tcp://127.0.0.1:0")?,
                format: match c.format {
                    FrameFormat::Binary => Format::Binary,
                    FrameFormat::Json => Format::Json,
                },
                announce: Announce(Arc::new(spawn)),
            }),
            ..Default::default()
        };
        let start = Instant::now();
        let outcome = run_scene(&sweep.base, &opts);
        let wall_s = start.elapsed().as_secs_f64();
        // The command had its end frame; it gets `exit_timeout_s` to finish, then is killed.
        let started = child.lock().expect("child").take();
        let exit = match started {
            Some(Ok(mut ch)) => wait(&mut ch, c.exit_timeout_s),
            Some(Err(e)) => Some(format!(
                "the controller `{}` did not start: {e}",
                c.command[0]
            )),
            None => None,
        };
        let (status, error, result) = match outcome {
            Ok(o) => {
                let mut errs: Vec<String> = o.error.iter().map(|e| e.to_string()).collect();
                errs.extend(o.write_errors);
                errs.extend(exit);
                let result = serde_json::to_value(&o.summary).expect("json");
                if errs.is_empty() {
                    ("ok", None, result)
                } else {
                    ("failed", Some(errs.join("; ")), result)
                }
            }
            Err(e) => (
                "failed",
                Some(
                    [Some(e.to_string()), exit]
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                        .join("; "),
                ),
                serde_json::Value::Null,
            ),
        };
        record(runs_dir, sweep, id, wall_s, status, error, result)?;
    }
    Ok(())
}

/// Writes a case's record as the sweep engine would, so that judging reads it alike.
fn record(
    runs_dir: &Path,
    sweep: &Sweep,
    id: usize,
    wall_s: f64,
    status: &str,
    error: Option<String>,
    result: serde_json::Value,
) -> Result<()> {
    let case = sweep.case(id);
    write_record(
        runs_dir,
        &CaseRecord {
            fingerprint: sweep.fingerprint.clone(),
            id,
            point: case.point,
            seed: case.seed,
            parameters: Vec::new(),
            status: status.into(),
            error,
            wall_s,
            sim_s: result["wall_time_s"].as_f64(),
            metrics: Vec::new(),
            result,
        },
    )
}

/// Runs every case of `sweep` with `driver` (a Python callable driving the package's `Sim`),
/// stopping between cases once `stop` is set (the driver saw an interrupt).
pub fn run_driven(
    test: &Test,
    sweep: &Sweep,
    runs_dir: &Path,
    python: &str,
    driver: Driver,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<()> {
    open_folder(runs_dir, sweep, None)?;
    let test_dir = test.path.parent().unwrap_or(Path::new(".")).to_path_buf();
    for id in sweep.ids(None) {
        let out = case_dir(runs_dir, id);
        std::fs::create_dir_all(&out).map_err(|e| Error::io(&out, e))?;
        let case = DrivenCase {
            scene: test.scene_path(),
            sets: sweep.file.sweep.set.clone(),
            seed: sweep.case(id).seed,
            out,
            python: python.to_string(),
            test_dir: test_dir.clone(),
        };
        let start = Instant::now();
        let (summary, error) = driver(&case);
        let wall_s = start.elapsed().as_secs_f64();
        let error = match (&summary, error) {
            (None, None) => Some("the run wrote no summary.json".to_string()),
            (_, e) => e,
        };
        let status = if error.is_none() { "ok" } else { "failed" };
        record(
            runs_dir,
            sweep,
            id,
            wall_s,
            status,
            error,
            summary.unwrap_or(serde_json::Value::Null),
        )?;
        crate::sim::check_stop()?;
        if stop.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Interrupted {
                t_s: None,
                signal: 2,
            });
        }
    }
    Ok(())
}

/// Waits for the command to exit (polling), up to `timeout_s`; kills it after. Returns why it
/// counts against the run, if it does: killed, or a non-zero exit.
fn wait(ch: &mut Child, timeout_s: f64) -> Option<String> {
    let deadline = Instant::now() + Duration::from_secs_f64(timeout_s);
    loop {
        match ch.try_wait() {
            Ok(Some(s)) if s.success() => return None,
            Ok(Some(s)) => return Some(format!("the controller exited with {s}")),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            _ => {
                let _ = ch.kill();
                let _ = ch.wait();
                return Some(format!(
                    "the controller did not exit within {timeout_s} s of the run's end and was killed"
                ));
            }
        }
    }
}
