//! `boomlab test`: runs test files and judges them; exit 0 when every required criterion
//! holds, 1 when one fails, 2 on bad input.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::study::judge::{self, report, TestOptions};
use boomlab::Error;

#[derive(clap::Args)]
pub struct Args {
    /// Test files, or folders searched for them (`.toml` files with a `[test]` table and an `[[expect]]`)
    /// [default: tests/scenarios].
    pub paths: Vec<PathBuf>,
    /// Worker threads for each test's runs [default: every core].
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write the verdicts as JUnit XML to this file (one testsuite per test file, one testcase
    /// per criterion).
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Print the verdicts as JSON instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Run only the tests whose name or file contains TEXT.
    #[arg(long, value_name = "TEXT")]
    pub filter: Option<String>,
    /// Run every test with N seeds instead of its own `seeds`.
    #[arg(long, value_name = "N")]
    pub seeds: Option<usize>,
    /// Where the runs go, each test in DIR/<test name>/ (its runs' telemetry kept, so a failure
    /// can be opened at once).
    #[arg(long, value_name = "DIR", default_value = "test-runs")]
    pub out: PathBuf,
    /// Rewrite the baseline of every failing tube criterion from its test's first run (a tube
    /// without a baseline gets one written, as new, whatever this flag).
    #[arg(long)]
    pub update_baselines: bool,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    if a.jobs == Some(0) || a.seeds == Some(0) {
        return Err(Error::Flag {
            flag: if a.jobs == Some(0) {
                "--jobs"
            } else {
                "--seeds"
            }
            .into(),
            msg: "must be at least 1".into(),
        });
    }
    let paths = if a.paths.is_empty() {
        vec![PathBuf::from("tests/scenarios")]
    } else {
        a.paths.clone()
    };
    let mut files = judge::find(&paths)?;
    // Every file is read and checked before anything runs.
    let mut names = Vec::new();
    for f in &files {
        names.push(judge::spec::read(f)?.name);
    }
    if let Some(text) = &a.filter {
        let keep: Vec<bool> = files
            .iter()
            .zip(&names)
            .map(|(f, n)| n.contains(text.as_str()) || f.to_string_lossy().contains(text.as_str()))
            .collect();
        let mut k = keep.iter();
        files.retain(|_| *k.next().unwrap());
    }
    if files.is_empty() {
        return Err(Error::Flag {
            flag: "PATH".into(),
            msg: format!(
                "no test files (TOML files with a [test] table and an [[expect]]) under {}{}",
                paths
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
                a.filter
                    .as_ref()
                    .map_or(String::new(), |f| format!(" matching `{f}`"))
            ),
        });
    }
    let stop = super::stop_runs_on_signals()?;
    let opts = TestOptions {
        out: a.out.clone(),
        jobs: a
            .jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        seeds: a.seeds,
        update_baselines: a.update_baselines,
    };
    let mut reports = Vec::new();
    for f in &files {
        reports.push(judge::run_test(f, &opts, &stop.stop)?);
    }
    if let Some(path) = &a.junit {
        std::fs::write(path, report::junit(&reports)).map_err(|e| Error::io(path, e))?;
    }
    if a.json {
        super::print_json(&report::json(&reports));
    } else {
        print!("{}", report::table(&reports));
        for r in &reports {
            for v in r.verdicts.iter().filter(|v| !v.pass) {
                if let Some((seed, _)) = v.failing_seeds.first() {
                    let out = a.out.join(&r.name).join(format!("seed_{seed}"));
                    if r.reproduce.is_empty() {
                        println!(
                            "{} `{}` {}: seed {seed} failed (your controller: run it on that seed to reproduce)",
                            report::verdict_word(false, v.required),
                            r.name,
                            v.criterion
                        );
                    } else {
                        println!(
                            "{} `{}` {}: reproduce seed {seed} with: {}",
                            report::verdict_word(false, v.required),
                            r.name,
                            v.criterion,
                            r.reproduce
                                .replace("{seed}", &seed.to_string())
                                .replace("{out}", &out.display().to_string())
                        );
                    }
                    if let Some(run) = r.runs.iter().find(|run| run.seed == *seed) {
                        println!(
                            "    its telemetry: {}",
                            run.dir.join("telemetry.csv").display()
                        );
                    }
                    if let Some((_, rrd)) = r.recordings.iter().find(|(s, _)| s == seed) {
                        println!(
                            "    its recording, the violation marked on `events`: rerun {}",
                            rrd.display()
                        );
                    }
                }
            }
        }
        let failed = reports.iter().filter(|r| !r.passed()).count();
        let skipped = reports.iter().filter(|r| r.skipped.is_some()).count();
        println!(
            "{} of {} tests passed{}{}",
            reports.len() - failed - skipped,
            reports.len() - skipped,
            if skipped > 0 {
                format!(", {skipped} skipped")
            } else {
                String::new()
            },
            a.junit
                .as_ref()
                .map_or(String::new(), |j| format!("; JUnit in {}", j.display()))
        );
    }
    Ok(if reports.iter().all(|r| r.passed()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
