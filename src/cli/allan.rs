//! `boomlab allan`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::experiments::allan::{allan_experiment, AllanAxis};

/// The axis to record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Axis {
    /// The z accelerometer of a level chip (reads +g).
    Az,
    /// The x gyro.
    Gx,
}

impl From<Axis> for AllanAxis {
    fn from(a: Axis) -> Self {
        match a {
            Axis::Az => AllanAxis::Az,
            Axis::Gx => AllanAxis::Gx,
        }
    }
}
use boomlab::Error;

use super::source;

#[derive(clap::Args)]
pub struct Args {
    /// Scene whose sensor error model is used [default: the embedded default scene].
    pub scene: Option<PathBuf>,
    /// Axis to record.
    #[arg(long, value_enum, default_value = "az")]
    pub axis: Axis,
    /// Recorded time (s) [default: 20000 for az, 400000 for gx]; the floor needs about
    /// 20× the bias correlation time, and the gyro's lies under its white noise until ~2000 s.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sampling rate (Hz) [default: 200 for az, 50 for gx].
    #[arg(long)]
    pub rate: Option<f64>,
    /// Where to write the curve (CSV: tau_s, adev).
    #[arg(long, default_value = "runs/allan.csv")]
    pub out: PathBuf,
    #[command(flatten)]
    pub overrides: super::SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let src = source(&a.scene)?;
    let r = allan_experiment(
        &src,
        &a.overrides.sets,
        a.axis.into(),
        a.duration,
        a.rate,
        &a.out,
    )?;
    let unit = if a.axis == Axis::Az { "m/s²" } else { "rad/s" };
    println!(
        "{:?}: {} s at {} Hz, {} points written to {}",
        a.axis,
        r.duration_s,
        r.rate_hz,
        r.curve.len(),
        a.out.display()
    );
    println!(
        "noise density     fitted {:.4e} {unit}/√Hz   configured {:.4e}   ratio {:.3}",
        r.noise_density_fit,
        r.noise_density_configured,
        r.noise_density_fit / r.noise_density_configured
    );
    println!(
        "bias instability  fitted {:.4e} {unit}       configured {:.4e}   ratio {:.3}",
        r.bias_instability_fit,
        r.bias_instability_configured,
        r.bias_instability_fit / r.bias_instability_configured
    );
    Ok(ExitCode::SUCCESS)
}
