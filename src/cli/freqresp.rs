//! `boomlab freqresp`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::experiments::freqresp::{freqresp, FreqRespOptions};
use boomlab::Error;

use super::{print_json, source_or};

#[derive(clap::Args)]
pub struct Args {
    /// Base scene: machine, hydraulics and pose [default: the built-in scenes/hiab_valve_steps.toml].
    pub scene: Option<PathBuf>,
    /// Print JSON: {"<driven joint>": {"bias", "points": [{"freq_hz", "joints": {"<joint>": {"gain", "phase_deg"}}, "model"}]}}.
    #[arg(long)]
    pub json: bool,
    /// Frequencies (Hz), comma-separated [default: 1 to 30 Hz, 17 points].
    #[arg(long, value_delimiter = ',')]
    pub freqs: Vec<f64>,
    /// Amplitude of the sine on the valve (normalised input).
    #[arg(long, default_value_t = 0.03)]
    pub amplitude: f64,
    /// Constant input under the sine, which keeps the cylinder sliding (normalised).
    #[arg(long, default_value_t = 0.1)]
    pub bias: f64,
    #[command(flatten)]
    pub overrides: super::SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let src = source_or(&a.scene, "hiab_valve_steps.toml")?;
    let mut opts = FreqRespOptions {
        amplitude: a.amplitude,
        bias: a.bias,
        ..Default::default()
    };
    if !a.freqs.is_empty() {
        opts.freqs_hz = a.freqs;
    }
    let sweeps = freqresp(&src, &a.overrides.sets, &opts)?;
    if a.json {
        print_json(&sweeps);
        return Ok(ExitCode::SUCCESS);
    }
    for (driven, sweep) in &sweeps {
        let names: Vec<&String> = sweep.points[0].joints.keys().collect();
        println!(
            "valve `{driven}`: {bias:+} + {amplitude} sin(2πft), other valves closed; |α/u| per unit input in rad/s² (m/s² for a sliding joint), phase in degrees",
            bias = sweep.bias,
            amplitude = opts.amplitude
        );
        let mut head = format!("{:>7}", "f Hz");
        for n in &names {
            head += &format!(" {:>11} {:>7}", format!("|{n}|"), "phase");
        }
        head += &format!(" {:>15}", "eq. (12)×jω");
        println!("{head}");
        for p in &sweep.points {
            let mut line = format!("{:>7.2}", p.freq_hz);
            for n in &names {
                let r = &p.joints[*n];
                line += &format!(" {:>11.2} {:>7.1}", r.gain, r.phase_deg);
            }
            match &p.model {
                Some(m) => line += &format!(" {:>15.2}", m.gain),
                None => line += &format!(" {:>15}", "-"),
            }
            println!("{line}");
        }
        let peaks: Vec<String> = sweep
            .peaks(driven)
            .iter()
            .map(|f| format!("{f} Hz"))
            .collect();
        println!(
            "peaks of |{driven}| on this grid: {}\n",
            if peaks.is_empty() {
                "none".to_string()
            } else {
                peaks.join(", ")
            }
        );
    }
    Ok(ExitCode::SUCCESS)
}
