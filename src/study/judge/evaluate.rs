//! Judging runs: each criterion on one run's outputs (its `summary.json` and telemetry), then
//! over the seeds (every seed, a pass rate's Wilson lower bound, or a quantile of the value).

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::spec::{Expect, StepFigure, Subject, Temporal};
use crate::error::{Error, Result};
use crate::numerics::assess::{self, fmt_num, Violation};

/// A run's telemetry: each column by name, and the time column.
pub struct Telemetry {
    /// `t` (s).
    pub t: Vec<f64>,
    /// Every column by its name.
    pub columns: BTreeMap<String, Vec<f64>>,
}

impl Telemetry {
    /// Reads `telemetry.csv`; booleans and empty cells read as NaN.
    pub fn read(path: &Path) -> Result<Telemetry> {
        let mut r = csv::Reader::from_path(path).map_err(|e| Error::Data {
            what: path.display().to_string(),
            msg: e.to_string(),
        })?;
        let names: Vec<String> = r
            .headers()
            .map_err(|e| Error::Data {
                what: path.display().to_string(),
                msg: e.to_string(),
            })?
            .iter()
            .map(str::to_string)
            .collect();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for rec in r.records() {
            let rec = rec.map_err(|e| Error::Data {
                what: path.display().to_string(),
                msg: e.to_string(),
            })?;
            for (c, v) in cols.iter_mut().zip(rec.iter()) {
                c.push(v.parse().unwrap_or(f64::NAN));
            }
        }
        let columns: BTreeMap<String, Vec<f64>> = names.into_iter().zip(cols).collect();
        let t = columns.get("t").cloned().unwrap_or_default();
        Ok(Telemetry { t, columns })
    }

    fn column(&self, name: &str) -> std::result::Result<&[f64], String> {
        self.columns.get(name).map(Vec::as_slice).ok_or_else(|| {
            format!(
                "no telemetry column `{name}` (the run has: {})",
                self.columns.keys().cloned().collect::<Vec<_>>().join(", ")
            )
        })
    }
}

/// One criterion on one run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CaseResult {
    /// Whether the run meets the criterion.
    pub pass: bool,
    /// The criterion's figure on this run, where it has one (a summary field, a step figure).
    pub value: Option<f64>,
    /// The first violation (temporal assessments, triggers): its time and value.
    pub violation: Option<Violation>,
    /// What the run did, in words ("e_c max 0.163", "e_c 0.31 at t = 4.20 s").
    pub actual: String,
}

/// A summary field's value: a number, or a boolean as 1 / 0.
fn summary_value(summary: &serde_json::Value, path: &str) -> std::result::Result<f64, String> {
    let mut v = summary;
    for part in path.split('.') {
        v = v
            .get(part)
            .ok_or_else(|| format!("summary.json has no field `{path}`"))?;
    }
    match v {
        serde_json::Value::Number(n) => Ok(n.as_f64().unwrap_or(f64::NAN)),
        serde_json::Value::Bool(b) => Ok(if *b { 1.0 } else { 0.0 }),
        serde_json::Value::Null => Ok(f64::NAN),
        _ => Err(format!(
            "summary.json's `{path}` is not a number or a boolean"
        )),
    }
}

/// Judges one run. An `Err` is a criterion that cannot be evaluated on this run (a field or a
/// channel the run does not have): bad input, named.
pub fn judge_case(
    e: &Expect,
    subject: &Subject,
    summary: &serde_json::Value,
    tel: Option<&Telemetry>,
    baseline: Option<&Telemetry>,
) -> std::result::Result<CaseResult, String> {
    let bound = e.bound();
    let tel = || tel.ok_or_else(|| "the run wrote no telemetry".to_string());
    let figure = |v: f64, what: &str| CaseResult {
        pass: bound.holds(v),
        value: Some(v),
        violation: None,
        actual: format!("{what} {}", fmt_num(v)),
    };
    Ok(match subject {
        Subject::Summary(path) => figure(summary_value(summary, path)?, path),
        Subject::Step(s) => {
            let tel = tel()?;
            let y = tel.column(&s.channel)?;
            let reference = match &s.reference {
                Some(r) => {
                    let r = tel.column(r)?;
                    Some(assess::interp(&tel.t, r, s.t1_s))
                }
                None => None,
            };
            let info = assess::step_info(&tel.t, y, s.t0_s, s.t1_s, s.band, reference).ok_or_else(
                || {
                    format!(
                        "`{}` makes no step over [{}, {}] s",
                        s.channel, s.t0_s, s.t1_s
                    )
                },
            )?;
            let v = match s.figure {
                StepFigure::RiseTimeS => info.rise_time_s,
                StepFigure::SettlingTimeS => info.settling_time_s,
                StepFigure::Overshoot => info.overshoot,
                StepFigure::Undershoot => info.undershoot,
                StepFigure::SteadyStateError => info.steady_state_error,
            };
            figure(v, &format!("{} {}", s.channel, s.figure.name()))
        }
        Subject::Temporal { kind, channel } => {
            let tel = tel()?;
            let y = tel.column(channel)?;
            let fail = |v: Violation, how: &str| CaseResult {
                pass: false,
                value: None,
                violation: Some(v),
                actual: format!(
                    "{channel} {} at t = {} s{how}",
                    fmt_num(v.value),
                    fmt_num(v.t_s)
                ),
            };
            match kind {
                Temporal::Always => match assess::always(&tel.t, y, &bound, e.after_s, e.until_s) {
                    None => CaseResult {
                        pass: true,
                        value: None,
                        violation: None,
                        actual: "held throughout".into(),
                    },
                    Some(v) => fail(v, ""),
                },
                Temporal::Eventually => {
                    match assess::eventually(&tel.t, y, &bound, e.after_s, e.until_s) {
                        Ok(t) => CaseResult {
                            pass: true,
                            value: Some(t),
                            violation: None,
                            actual: format!("reached at t = {} s", fmt_num(t)),
                        },
                        Err(v) => fail(v, ", never reached"),
                    }
                }
                Temporal::Stays => {
                    let hold = e.hold_s.unwrap_or(0.0);
                    match assess::stays_within(&tel.t, y, &bound, e.after_s, hold) {
                        Ok(t) => CaseResult {
                            pass: true,
                            value: Some(t),
                            violation: None,
                            actual: format!("within from t = {} s", fmt_num(t)),
                        },
                        Err(v) => fail(v, ""),
                    }
                }
            }
        }
        Subject::Tube(tb) => {
            let tel = tel()?;
            let Some(base) = baseline else {
                return Ok(CaseResult {
                    pass: false,
                    value: None,
                    violation: None,
                    actual: format!("no baseline {}", tb.baseline.display()),
                });
            };
            let mut worst: Option<(String, assess::TubeResult)> = None;
            for c in &tb.channels {
                let y = tel.column(c)?;
                let yr = base
                    .column(c)
                    .map_err(|m| format!("the baseline {}: {m}", tb.baseline.display()))?;
                // Judged at the baseline's instants, against the run there (the run is at
                // full rate: decimating the baseline costs no accuracy), so the "value" of the
                // result is the baseline's and its "reference" the run's.
                let r = assess::tube(&base.t, yr, &tel.t, y, tb.atol, tb.rtol, tb.time_tol_s);
                let worse = match &worst {
                    None => true,
                    Some((_, w)) => !r.passed && (w.passed || r.worst_excess > w.worst_excess),
                };
                if worse {
                    worst = Some((c.clone(), r));
                }
            }
            let (c, r) = worst.expect("at least one channel");
            CaseResult {
                pass: r.passed,
                value: Some(r.max_deviation),
                violation: (!r.passed).then_some(Violation {
                    t_s: r.worst_t_s,
                    value: r.worst_reference,
                }),
                actual: if r.passed {
                    format!(
                        "within the tube (largest deviation {})",
                        fmt_num(r.max_deviation)
                    )
                } else {
                    format!(
                        "{c} {} at t = {} s, baseline {} (beyond the tube by {})",
                        fmt_num(r.worst_reference),
                        fmt_num(r.worst_t_s),
                        fmt_num(r.worst_value),
                        fmt_num(r.worst_excess)
                    )
                },
            }
        }
        Subject::Trigger(tr) => {
            let tel = tel()?;
            let trig = tel.column(&tr.channel)?;
            let resp = tel.column(&tr.response)?;
            match assess::trigger_response(&tel.t, trig, tr.moved, resp, &bound, tr.within_s) {
                Ok(times) => CaseResult {
                    pass: true,
                    value: None,
                    violation: None,
                    actual: format!("{} triggers answered", times.len()),
                },
                Err(v) => CaseResult {
                    pass: false,
                    value: None,
                    violation: Some(v),
                    actual: format!(
                        "{} trigger at t = {} s unanswered ({} best {})",
                        tr.channel,
                        fmt_num(v.t_s),
                        tr.response,
                        fmt_num(v.value)
                    ),
                },
            }
        }
    })
}

/// A criterion's verdict over the seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    /// The criterion's name.
    pub criterion: String,
    /// Whether a failure fails the test.
    pub required: bool,
    /// What it asks, in words ("e_c_max_m <= 0.15 on every seed").
    pub expected: String,
    /// What the runs gave, in words.
    pub actual: String,
    /// Whether it holds.
    pub pass: bool,
    /// The seeds on which the run failed the criterion, each with what it did.
    pub failing_seeds: Vec<(u64, String)>,
    /// The first failing seed's first violation, if the criterion has one.
    pub violation: Option<Violation>,
}

/// What a criterion looks at, in words (`e_c_max_m`, `lift_q settling_time_s`, `always e_c`).
pub fn label(subject: &Subject) -> String {
    match subject {
        Subject::Summary(p) => p.clone(),
        Subject::Step(s) => format!("{} {}", s.channel, s.figure.name()),
        Subject::Temporal { kind, channel } => format!(
            "{} {channel}",
            match kind {
                Temporal::Always => "always",
                Temporal::Eventually => "eventually",
                Temporal::Stays => "stays",
            }
        ),
        Subject::Trigger(t) => format!("{} after {} moves", t.response, t.channel),
        Subject::Tube(t) => format!("tube {}", t.channels.join(", ")),
    }
}

/// Combines one criterion's results over the runs (`(seed, result)` in run order); `what` is
/// the criterion's [`label`].
pub fn over_seeds(e: &Expect, what: &str, results: &[(u64, CaseResult)]) -> Verdict {
    let n = results.len();
    let k = results.iter().filter(|(_, r)| r.pass).count();
    let failing: Vec<(u64, String)> = results
        .iter()
        .filter(|(_, r)| !r.pass)
        .map(|(s, r)| (*s, r.actual.clone()))
        .collect();
    let violation = results
        .iter()
        .find(|(_, r)| !r.pass)
        .and_then(|(_, r)| r.violation);
    let bound = match &e.tube {
        Some(t) => format!(
            "{what} within max({}, {}·|ref|), ±{} s",
            fmt_num(t.atol),
            fmt_num(t.rtol),
            fmt_num(t.time_tol_s)
        ),
        None => format!("{what} {}", e.bound().describe()),
    };
    let o = &e.over_seeds;
    let (pass, expected, actual) = if let Some(q) = o.quantile {
        let values: Vec<f64> = results.iter().filter_map(|(_, r)| r.value).collect();
        let v = assess::quantile(&values, q);
        (
            e.bound().holds(v),
            format!("q{} over {n} seeds {bound}", fmt_num(q)),
            format!("q{} = {}", fmt_num(q), fmt_num(v)),
        )
    } else if let Some(p) = o.pass_rate {
        let c = o.confidence.unwrap_or(0.95);
        let lo = assess::wilson_lower(k, n, c);
        (
            lo >= p,
            format!(
                "{bound}; pass rate's {}% lower bound >= {}",
                fmt_num(100.0 * c),
                fmt_num(p)
            ),
            format!("{k}/{n} pass, lower bound {}", fmt_num(lo)),
        )
    } else {
        let actual = if n == 1 {
            results[0].1.actual.clone()
        } else if failing.is_empty() {
            let values: Vec<f64> = results.iter().filter_map(|(_, r)| r.value).collect();
            if values.is_empty() {
                format!("{n}/{n} pass")
            } else {
                // The worst is the largest under an upper bound or a tube, else the smallest.
                let larger_worse = e.le.is_some() || e.tube.is_some();
                let worst = values.iter().copied().fold(f64::NAN, |a, b| {
                    if a.is_nan() || (larger_worse && b > a) || (!larger_worse && b < a) {
                        b
                    } else {
                        a
                    }
                });
                format!("{n}/{n} pass (worst {})", fmt_num(worst))
            }
        } else {
            format!("{k}/{n} pass; seed {}: {}", failing[0].0, failing[0].1)
        };
        (
            k == n && n > 0,
            if n == 1 {
                bound.clone()
            } else {
                format!("{bound} on every seed ({n})")
            },
            actual,
        )
    };
    Verdict {
        criterion: e.name.clone(),
        required: e.required,
        expected,
        actual,
        pass,
        failing_seeds: failing,
        violation,
    }
}

/// PASS, FAIL or WARN (an optional criterion that fails).
pub fn verdict_word(pass: bool, required: bool) -> &'static str {
    match (pass, required) {
        (true, _) => "PASS",
        (false, true) => "FAIL",
        (false, false) => "WARN",
    }
}
