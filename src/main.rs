//! The `boomlab` command line: one module per command in `cli/`, each parsing its arguments,
//! calling one library function and printing.

mod cli;

use boomlab::Error;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// mimalloc: Rapier allocates and frees its solver buffers every step, which glibc malloc makes
/// ≈1.7 k instructions of a 48 k-instruction tick.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "boomlab",
    version,
    about = "A testbed for hydraulic manipulators with MEMS-based motion sensing"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene (default: the embedded scenes/hiab_path_sfc_mems.toml) and write its outputs.
    #[command(allow_negative_numbers = true)]
    Run(cli::run::Args),
    /// Identify Table I (ω_n, δ_n, K_qa per joint) on the simulated machine.
    #[command(allow_negative_numbers = true)]
    Identify(cli::identify::Args),
    /// Open-loop frequency response of the machine: each valve to every joint's angular
    /// acceleration, beside eq. (12) with the paper's Table I.
    #[command(allow_negative_numbers = true)]
    Freqresp(cli::freqresp::Args),
    /// Measure the plant's speed on a scene, headless (real-time factor, µs per physics step).
    #[command(allow_negative_numbers = true)]
    Bench(cli::bench::Args),
    /// Record a static MEMS axis and compare its Allan deviation with the configured noise.
    #[command(allow_negative_numbers = true)]
    Allan(cli::allan::Args),
    /// Tune P and state-feedback gains on the simulated machine the way the paper did.
    #[command(allow_negative_numbers = true)]
    Tune(cli::tune::Args),
    /// Rybarczyk's calibration of the set-point compensation on the simulated linear drive:
    /// repeated moves, tables of h_a and h_b, fits of c_a and c_u.
    #[command(allow_negative_numbers = true)]
    CalibrateCompensation(cli::calibrate::Args),
    /// Identify an ARX model of the linear drive from its draw-wire sensor (the draw-wire paper).
    #[command(allow_negative_numbers = true)]
    Sysid(cli::RecordArgs),
    /// Ziegler–Nichols ultimate gain and period on the ARX model and on the simulated drive,
    /// and the P, PI, PD and PID gains of the paper's Table 1.
    #[command(allow_negative_numbers = true)]
    TuneZn(cli::RecordArgs),
    /// The paper's experiment: the default path with P and SFC, encoder and MEMS feedback.
    #[command(allow_negative_numbers = true)]
    Compare(cli::compare::Args),
    /// Run an experiment over parameter points and seeds on every core (resumable; shards for
    /// a cluster); `sweep merge` combines shards, `sweep plot` draws points.csv.
    #[command(allow_negative_numbers = true)]
    Sweep(cli::sweep::Args),
    /// Studies built on sweeps: `study claims` (the HIAB paper's claims over the admissible
    /// machines).
    Study(cli::study::Args),
    /// Validate a scene, a sweep file or a URDF without running it.
    #[command(allow_negative_numbers = true)]
    Check(cli::check::Args),
    /// Print the JSON Schema of a scene, sweep or gain preset file (what editors validate
    /// against), or its key reference; `--write docs` regenerates the guide's.
    Schema(cli::schema::Args),
    /// Run test files (what runs must achieve) and judge them: a table of verdicts, JUnit XML
    /// for CI, exit 1 when a required criterion fails.
    #[command(allow_negative_numbers = true)]
    Test(cli::test::Args),
    /// Write the scene as an FMI 2.0 co-simulation FMU (for Simulink, Modelica tools, FMPy):
    /// the observation as outputs, the valve commands as inputs.
    #[command(allow_negative_numbers = true)]
    Fmu(cli::fmu::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return cli::clap_error(e),
    };
    let result = match cli.command {
        Command::Run(a) => cli::run::run(a),
        Command::Identify(a) => cli::identify::run(a),
        Command::Freqresp(a) => cli::freqresp::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Allan(a) => cli::allan::run(a),
        Command::Tune(a) => cli::tune::run(a),
        Command::CalibrateCompensation(a) => cli::calibrate::run(a),
        Command::Sysid(a) => cli::sysid::run(a),
        Command::TuneZn(a) => cli::tune_zn::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::Sweep(a) => cli::sweep::run(a),
        Command::Study(a) => cli::study::run(a),
        Command::Check(a) => cli::check::run(a),
        Command::Schema(a) => cli::schema::run(a),
        Command::Test(a) => cli::test::run(a),
        Command::Fmu(a) => cli::fmu::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            match e {
                Error::Interrupted { signal, .. } => ExitCode::from((128 + signal) as u8),
                e if e.is_bad_input() => ExitCode::from(2),
                _ => ExitCode::from(1),
            }
        }
    }
}
