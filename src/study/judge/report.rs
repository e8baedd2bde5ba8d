//! The verdicts written out: the table `boomlab test` prints, JUnit XML (one testsuite per
//! test file, one testcase per criterion, flat, plain decimal seconds, no control characters)
//! and JSON.

use std::fmt::Write;

pub use super::evaluate::verdict_word;
use super::run::TestReport;

/// The table of every criterion: test, criterion, expected, actual, verdict.
pub fn table(reports: &[TestReport]) -> String {
    let mut rows: Vec<[String; 5]> = vec![[
        "test".into(),
        "criterion".into(),
        "expected".into(),
        "actual".into(),
        "verdict".into(),
    ]];
    for r in reports {
        for v in &r.verdicts {
            rows.push([
                r.name.clone(),
                v.criterion.clone(),
                v.expected.clone(),
                v.actual.clone(),
                if r.skipped.is_some() {
                    "SKIP".into()
                } else {
                    verdict_word(v.pass, v.required).into()
                },
            ]);
        }
    }
    let width = |c: usize| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0);
    let w: Vec<usize> = (0..4).map(|c| width(c).min(60)).collect();
    let mut s = String::new();
    for r in &rows {
        for (c, cell) in r.iter().enumerate() {
            if c < 4 {
                let n = cell.chars().count();
                let _ = write!(s, "{cell}{}  ", " ".repeat(w[c].saturating_sub(n)));
            } else {
                let _ = writeln!(s, "{cell}");
            }
        }
    }
    s
}

/// Text safe in an XML element's body.
fn text(s: &str) -> String {
    crate::telemetry::xml::xml_escape(s, false)
}

/// Text safe in an XML attribute (a line break kept as a character reference).
fn attr(s: &str) -> String {
    crate::telemetry::xml::xml_escape(s, true)
}

/// JUnit XML: one `<testsuite>` per test file (`name` the test, `file` its path), one
/// `<testcase>` per criterion (`classname` the test file), a failed required criterion a
/// `<failure message="…">` naming what it asked and what the runs gave, its failing seeds in the
/// body; a failed optional one passes with the warning in `<system-out>`; a test not run has
/// each criterion `<skipped message="…">`.
pub fn junit(reports: &[TestReport]) -> String {
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let failures: usize = reports
        .iter()
        .map(|r| r.verdicts.iter().filter(|v| !v.pass && v.required).count())
        .sum();
    let tests: usize = reports.iter().map(|r| r.verdicts.len()).sum();
    let skips = |r: &TestReport| r.skipped.as_ref().map_or(0, |_| r.verdicts.len());
    let time: f64 = reports.iter().fold(0.0, |a, r| a + r.wall_s());
    let _ = writeln!(
        s,
        "<testsuites name=\"boomlab test\" tests=\"{tests}\" failures=\"{failures}\" errors=\"0\" time=\"{time:.3}\">"
    );
    for r in reports {
        let f = r.verdicts.iter().filter(|v| !v.pass && v.required).count();
        let file = attr(&r.file.display().to_string());
        let _ = writeln!(
            s,
            "  <testsuite name=\"{}\" file=\"{file}\" tests=\"{}\" failures=\"{f}\" errors=\"0\" skipped=\"{}\" time=\"{:.3}\">",
            attr(&r.name),
            r.verdicts.len(),
            skips(r),
            r.wall_s()
        );
        let per = if r.verdicts.is_empty() {
            0.0
        } else {
            r.wall_s() / r.verdicts.len() as f64
        };
        for v in &r.verdicts {
            let _ = write!(
                s,
                "    <testcase classname=\"{file}\" name=\"{}\" time=\"{per:.3}\"",
                attr(&v.criterion)
            );
            if let Some(why) = &r.skipped {
                let _ = writeln!(
                    s,
                    ">\n      <skipped message=\"{}\"/>\n    </testcase>",
                    attr(why)
                );
                continue;
            }
            if v.pass {
                s.push_str("/>\n");
                continue;
            }
            s.push_str(">\n");
            let message = format!("{} (expected {})", v.actual, v.expected);
            let mut body = String::new();
            for (seed, what) in &v.failing_seeds {
                let _ = writeln!(body, "seed {seed}: {what}");
            }
            if let Some((seed, _)) = v.failing_seeds.first().filter(|_| !r.reproduce.is_empty()) {
                let _ = writeln!(
                    body,
                    "reproduce: {}",
                    r.reproduce
                        .replace("{seed}", &seed.to_string())
                        .replace("{out}", &format!("runs/{}_{seed}", r.name))
                );
            }
            if v.required {
                let _ = writeln!(
                    s,
                    "      <failure message=\"{}\" type=\"criterion\">{}</failure>",
                    attr(&message),
                    text(&body)
                );
            } else {
                let _ = writeln!(
                    s,
                    "      <system-out>warning (optional criterion): {}\n{}</system-out>",
                    text(&message),
                    text(&body)
                );
            }
            s.push_str("    </testcase>\n");
        }
        s.push_str("  </testsuite>\n");
    }
    s.push_str("</testsuites>\n");
    s
}

/// The reports as JSON: per test its name, file, runs, verdicts and whether it passed.
pub fn json(reports: &[TestReport]) -> serde_json::Value {
    serde_json::json!({
        "passed": reports.iter().all(TestReport::passed),
        "tests": reports.iter().map(|r| serde_json::json!({
            "name": r.name,
            "file": r.file,
            "passed": r.passed(),
            "skipped": r.skipped,
            "runs": r.runs,
            "reproduce": r.reproduce,
            "recordings": r.recordings.iter().map(|(s, p)| serde_json::json!({"seed": s, "rrd": p})).collect::<Vec<_>>(),
            "verdicts": r.verdicts,
        })).collect::<Vec<_>>(),
    })
}
