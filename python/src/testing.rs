//! `boomlab.testing`'s core: the criteria of `boomlab test` (the same code, so the same
//! numbers and words) over outputs held in Python, and whole test files run with a Python
//! callable as the controller. Values cross as JSON text and plain lists.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use pyo3::prelude::*;

use boomlab::numerics::assess;
use boomlab::study::judge::evaluate::{judge_case, label, over_seeds, CaseResult, Telemetry};
use boomlab::study::judge::external::DrivenCase;
use boomlab::study::judge::spec::{self, check_expect, Expect};
use boomlab::study::judge::{report, run::run_test_driven, TestOptions};

use pyo3::types::PyBytes;

use super::{f64_bytes, raise, refuse};

fn expect_of(expect_json: &str) -> PyResult<Expect> {
    let e: Expect =
        serde_json::from_str(expect_json).map_err(|e| refuse(format!("the criterion: {e}")))?;
    Ok(e)
}

fn telemetry(columns: HashMap<String, Vec<f64>>) -> Telemetry {
    let columns: BTreeMap<String, Vec<f64>> = columns.into_iter().collect();
    let t = columns.get("t").cloned().unwrap_or_default();
    Telemetry { t, columns }
}

/// Whether the file is a test file (a `.toml` file with a `[test]` table), as `boomlab test`
/// decides it.
#[pyfunction]
pub fn is_test_file(path: PathBuf) -> bool {
    spec::is_test_file(&path)
}

/// A test file, read and checked: `{"name", "file", "seeds", "python", "criteria": [{"name",
/// "required", "label"}]}` as JSON.
#[pyfunction]
pub fn read_test(path: PathBuf) -> PyResult<String> {
    let t = spec::read(&path).map_err(raise)?;
    let criteria: Vec<serde_json::Value> = t
        .file
        .expect
        .iter()
        .zip(&t.subjects)
        .map(
            |(e, s)| serde_json::json!({"name": e.name, "required": e.required, "label": label(s)}),
        )
        .collect();
    Ok(serde_json::json!({
        "name": t.name,
        "file": t.path,
        "seeds": t.file.test.seeds,
        "python": t.file.test.controller.as_ref().and_then(|c| c.python.clone()),
        "criteria": criteria,
    })
    .to_string())
}

/// A CSV of numbers by column, as `boomlab test` reads a run's telemetry and a baseline
/// (booleans and empty cells as NaN): each column's name (in name order) and values as
/// little-endian f64 bytes.
#[pyfunction]
pub fn read_csv<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<Vec<(String, Bound<'py, PyBytes>)>> {
    let t = Telemetry::read(&path).map_err(raise)?;
    Ok(t.columns
        .iter()
        .map(|(n, v)| (n.clone(), f64_bytes(py, v)))
        .collect())
}

/// One criterion (an `[[expect]]` table as JSON) judged on one run: its summary (JSON) and
/// telemetry columns (by name, with `t`), and a tube's baseline columns. Returns the result
/// (`pass`, `value`, `violation`, `actual`) with the criterion's `label` and `expected`.
#[pyfunction]
#[pyo3(signature = (expect_json, summary_json, columns, baseline=None))]
pub fn judge(
    expect_json: &str,
    summary_json: &str,
    columns: HashMap<String, Vec<f64>>,
    baseline: Option<HashMap<String, Vec<f64>>>,
) -> PyResult<String> {
    let e = expect_of(expect_json)?;
    let subject = check_expect(&e, &|f| format!("`{f}`")).map_err(refuse)?;
    let summary: serde_json::Value =
        serde_json::from_str(summary_json).map_err(|e| refuse(format!("the summary: {e}")))?;
    let tel = telemetry(columns);
    let base = baseline.map(telemetry);
    let r = judge_case(&e, &subject, &summary, Some(&tel), base.as_ref()).map_err(refuse)?;
    let what = label(&subject);
    let v = over_seeds(&e, &what, &[(0, r.clone())]);
    let mut out = serde_json::to_value(&r).expect("json");
    out["label"] = what.into();
    out["expected"] = v.expected.into();
    Ok(out.to_string())
}

/// A criterion's verdict over seeds: `results_json` a list of `[seed, result]` as [`judge`]
/// gave them. Returns the verdict as `boomlab test --json` writes it.
#[pyfunction]
pub fn verdict(expect_json: &str, results_json: &str) -> PyResult<String> {
    let e = expect_of(expect_json)?;
    let subject = check_expect(&e, &|f| format!("`{f}`")).map_err(refuse)?;
    let results: Vec<(u64, CaseResult)> =
        serde_json::from_str(results_json).map_err(|e| refuse(format!("the results: {e}")))?;
    let v = over_seeds(&e, &label(&subject), &results);
    Ok(serde_json::to_string(&v).expect("json"))
}

/// `stepinfo`'s figures of (t, y) over [t0, t1] as JSON (NaN as null); None without a step.
#[pyfunction]
#[pyo3(signature = (t, y, t0, t1, band=0.02, reference=None))]
pub fn step_info(
    t: Vec<f64>,
    y: Vec<f64>,
    t0: f64,
    t1: f64,
    band: f64,
    reference: Option<f64>,
) -> Option<String> {
    assess::step_info(&t, &y, t0, t1, band, reference)
        .map(|s| serde_json::to_string(&s).expect("json"))
}

/// The lower end of the Wilson score interval of k passes in n at `confidence`.
#[pyfunction]
pub fn wilson_lower(k: usize, n: usize, confidence: f64) -> PyResult<f64> {
    if k > n || !(confidence > 0.0 && confidence < 1.0) {
        return Err(refuse(format!(
            "wilson_lower: needs k ≤ n and confidence in (0, 1), got k = {k}, n = {n}, confidence = {confidence}"
        )));
    }
    Ok(assess::wilson_lower(k, n, confidence))
}

/// The q-quantile of the values (linear between order statistics, as NumPy's default).
#[pyfunction]
pub fn quantile(values: Vec<f64>, q: f64) -> PyResult<f64> {
    if !(0.0..=1.0).contains(&q) {
        return Err(refuse(format!("quantile: q must be in [0, 1], got {q}")));
    }
    Ok(assess::quantile(&values, q))
}

/// Runs a test file as `boomlab test` does, with `driver(scene, sets, seed, out, python,
/// test_dir) -> (summary_json or None, error or None)` running each case of a test whose
/// controller is a Python callable. Returns the test's report as `boomlab test --json` writes it.
#[pyfunction]
#[pyo3(signature = (path, out, jobs, seeds=None, update_baselines=false, driver=None))]
pub fn run_test(
    py: Python<'_>,
    path: PathBuf,
    out: PathBuf,
    jobs: usize,
    seeds: Option<usize>,
    update_baselines: bool,
    driver: Option<Py<PyAny>>,
) -> PyResult<String> {
    if jobs == 0 || seeds == Some(0) {
        return Err(refuse("run_test: jobs and seeds must be at least 1"));
    }
    let opts = TestOptions {
        out,
        jobs,
        seeds,
        update_baselines,
    };
    let stop = AtomicBool::new(false);
    // An interrupt (KeyboardInterrupt, SystemExit: not an Exception) inside the controller
    // stops the test between runs and is raised again here.
    let interrupted: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let report = py.detach(|| {
        let mut drive = |c: &DrivenCase| -> (Option<serde_json::Value>, Option<String>) {
            Python::attach(|py| {
                let d = driver.as_ref().expect("a driver").bind(py);
                let args = (
                    c.scene.as_ref().map(|p| p.to_string_lossy().into_owned()),
                    c.sets.clone(),
                    c.seed,
                    c.out.to_string_lossy().into_owned(),
                    c.python.clone(),
                    c.test_dir.to_string_lossy().into_owned(),
                );
                match d
                    .call1(args)
                    .and_then(|r| r.extract::<(Option<String>, Option<String>)>())
                {
                    Ok((summary, error)) => {
                        (summary.and_then(|s| serde_json::from_str(&s).ok()), error)
                    }
                    Err(e) if !e.is_instance_of::<pyo3::exceptions::PyException>(py) => {
                        stop.store(true, std::sync::atomic::Ordering::Relaxed);
                        let msg = format!("interrupted: {e}");
                        *interrupted.lock().expect("interrupt") = Some(e);
                        (None, Some(msg))
                    }
                    Err(e) => (None, Some(format!("the Python controller raised {e}"))),
                }
            })
        };
        let d: Option<&mut dyn FnMut(&DrivenCase) -> _> = match &driver {
            Some(_) => Some(&mut drive),
            None => None,
        };
        run_test_driven(&path, &opts, &stop, d)
    });
    if let Some(e) = interrupted.lock().expect("interrupt").take() {
        return Err(e);
    }
    let report = report.map_err(raise)?;
    let json = report::json(std::slice::from_ref(&report));
    Ok(json["tests"][0].to_string())
}

/// Adds the functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(is_test_file, m)?)?;
    m.add_function(wrap_pyfunction!(read_csv, m)?)?;
    m.add_function(wrap_pyfunction!(read_test, m)?)?;
    m.add_function(wrap_pyfunction!(judge, m)?)?;
    m.add_function(wrap_pyfunction!(verdict, m)?)?;
    m.add_function(wrap_pyfunction!(step_info, m)?)?;
    m.add_function(wrap_pyfunction!(wilson_lower, m)?)?;
    m.add_function(wrap_pyfunction!(quantile, m)?)?;
    m.add_function(wrap_pyfunction!(run_test, m)?)?;
    Ok(())
}
