//! `boomlab bench`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::experiments::bench::{bench, BenchSink};

/// What the timed runs write to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Sink {
    /// Nothing: no rows are built.
    Null,
    /// The rows kept in memory, as `boomlab run --no-record` does before writing the CSV.
    Rows,
    /// The rows kept and streamed to a Rerun `.rrd` file (in the temp folder), as `boomlab run`
    /// does by default.
    Rerun,
}

impl From<Sink> for BenchSink {
    fn from(s: Sink) -> Self {
        match s {
            Sink::Null => BenchSink::Null,
            Sink::Rows => BenchSink::Rows,
            Sink::Rerun => BenchSink::Rerun,
        }
    }
}
use boomlab::Error;

use super::{print_json, source};

#[derive(clap::Args)]
pub struct Args {
    /// Scene [default: the embedded default scene].
    pub scene: Option<PathBuf>,
    /// Number of timed runs (the median is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub repeat: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// The plant alone: no sensors, only the `truth` estimator.
    #[arg(long)]
    pub plant: bool,
    /// What the runs write to: nothing, the rows in memory, or also a Rerun file.
    #[arg(long, value_enum, default_value = "null")]
    pub sink: Sink,
    #[command(flatten)]
    pub overrides: super::SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let src = source(&a.scene)?;
    let r = bench(&src, &a.overrides.sets, a.repeat, a.sink.into(), a.plant)?;
    if a.json {
        print_json(&r);
    } else {
        println!(
            "{} (sink {:?}): {:.1} s simulated, {} physics steps; median of {} runs: {:.4} s wall, {:.0}x real time (best {:.0}x), {:.2} us per physics step",
            r.scene, r.sink, r.sim_time_s, r.physics_steps, r.repeats, r.wall_time_s, r.realtime_factor, r.best_realtime_factor, r.us_per_physics_step
        );
    }
    Ok(ExitCode::SUCCESS)
}
