//! `boomlab compare`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::control::presets::GainPreset;
use boomlab::experiments::compare::{compare_experiment, envelope, EnvelopeCell, ENVELOPE_KA};
use boomlab::scene::SceneSource;
use boomlab::Error;

#[derive(clap::Args)]
pub struct Args {
    /// Gain preset: tuned, edge (the stability edge `tune` found, no margins) or paper.
    #[arg(long, default_value = "tuned")]
    pub gains: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Instead: the state-feedback envelope, SFC with Kp at 1–3× the tuned P limits and Ka
    /// 0–0.025 on both joints, whether each run is stable and its max e_c.
    #[arg(long, conflicts_with_all = ["gains", "out"])]
    pub envelope: bool,
    /// Also write each run's telemetry.csv, sensors.csv and summary.json to
    /// DIR/<controller>_<feedback>/, the table to DIR/compare.json, and the four runs to
    /// DIR/compare.rrd, each a recording of its own of the application "boomlab compare".
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Also write the paper's figures from the four runs to DIR: Fig. 5 (fed-back α̂,
    /// encoder and MEMS), Fig. 7 (tip velocities), Fig. 8 (e_c), Figs. 9-10 (controller
    /// outputs), each as SVG, PNG and the CSV of its plotted numbers.
    #[arg(long, value_name = "DIR", conflicts_with = "envelope")]
    pub figures: Option<PathBuf>,
    /// The seed of all four runs (default: the scene's, 1).
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64), conflicts_with = "envelope")]
    pub seed: Option<u64>,
    /// Override a field of the four runs' scene (the default path scene), as for `run`; the
    /// controller, gains and feedback of each configuration are set after these. The
    /// damping column keeps the Table I identified on the built-in machine.
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "envelope")]
    pub sets: Vec<String>,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    // SIGINT or SIGTERM stop the run in progress at its next tick; the command ends with
    // exit 130 / 143 and writes nothing half-done.
    super::stop_runs_on_signals()?;
    let sets = a.sets;
    let gains = match a.gains.as_str() {
        "tuned" => GainPreset::Tuned,
        "edge" => GainPreset::Edge,
        "paper" => GainPreset::Paper,
        other => {
            return Err(Error::experiment(
                "compare",
                format!("--gains must be tuned, edge or paper, got `{other}`"),
            ))
        }
    };
    if a.envelope {
        let src = SceneSource::builtin("hiab_path_p_encoder.toml").expect("built in");
        let cells = envelope(&src)?;
        if a.json {
            println!("{}", serde_json::json!({ "cells": cells }));
        } else {
            print_envelope(&cells);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let report = compare_experiment(gains, a.out.as_deref(), a.figures.as_deref(), &sets, a.seed)?;
    boomlab::sim::check_stop()?;
    let rows = &report.rows;
    if a.json {
        println!("{}", serde_json::json!({ "rows": rows }));
        return Ok(ExitCode::SUCCESS);
    }
    let t = &report.table_i;
    println!(
        "The default path, {} gains (damping: eq. 14 with the identified Table I; open loop δ_n {:.3} / {:.3})",
        report.gains, t[0].delta_n, t[1].delta_n
    );
    println!(
        "{:<4} {:<8} {:>15} {:>17} {:>7} {:>10} {:>10} {:>10} {:>9} {:>15}",
        "ctrl",
        "feedback",
        "Kp lift/tilt",
        "Ka lift/tilt",
        "stable",
        "e_c max m",
        "e_c rms m",
        "u rate rms",
        "u chatter",
        "damping l/t"
    );
    for r in rows {
        println!(
            "{:<4} {:<8} {:>7.3}/{:<7.3} {:>8.4}/{:<8.4} {:>7} {:>10.4} {:>10.4} {:>10.3} {:>9.4} {:>7.3}/{:<7.3}",
            r.controller, r.feedback, r.kp[0], r.kp[1], r.ka[0], r.ka[1], r.stable, r.e_c_max_m, r.e_c_rms_m, r.u_rate_rms, r.u_chatter, r.predicted_damping[0], r.predicted_damping[1]
        );
    }
    for f in ["encoder", "mems"] {
        println!(
            "SFC against P, {f}: max e_c {:+.0} %",
            100.0 * (report.e_c_max("sfc", f) / report.e_c_max("p", f) - 1.0)
        );
    }
    for c in ["p", "sfc"] {
        println!(
            "MEMS against encoder, {c}: max e_c {:+.0} %",
            100.0 * (report.e_c_max(c, "mems") / report.e_c_max(c, "encoder") - 1.0)
        );
    }
    for f in ["encoder", "mems"] {
        if let Some(r) = rows.iter().find(|r| r.feedback == f) {
            let m: Vec<String> = r
                .ka_margin_linear
                .iter()
                .map(|k| k.map_or("none".into(), |k| format!("{k:.3}")))
                .collect();
            println!(
                "Ka the acceleration loop takes on the linear model (Kp = 0, one joint), {f}: {}",
                m.join(" / ")
            );
        }
    }
    if let Some(dir) = &a.figures {
        println!(
            "figures in {}: fig5_alpha, fig7_path_velocity, fig8_tracking_error, fig9_p_outputs, fig10_sfc_outputs (.svg, .png, .csv)",
            dir.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `compare --envelope`: max e_c per (Kp factor, Ka), `-` where unstable, and the best run of
/// each feedback source against P control at its limit (factor 1, Ka 0).
fn print_envelope(cells: &[EnvelopeCell]) {
    println!("State feedback on the default path: max e_c (m) with Kp = factor × the tuned P limits and Ka on both joints; - = not stable");
    let mut sources: Vec<&str> = cells.iter().map(|c| c.feedback.as_str()).collect();
    sources.dedup();
    for fb in sources {
        let mine: Vec<_> = cells.iter().filter(|c| c.feedback == fb).collect();
        print!("{fb:<8} Kp factor");
        for ka in ENVELOPE_KA {
            print!(" {:>7}", format!("Ka {ka}"));
        }
        println!();
        for row in mine.chunks(ENVELOPE_KA.len()) {
            print!("{:<8} {:>9.1}", "", row[0].kp_factor);
            for c in row {
                if c.stable {
                    print!(" {:>7.3}", c.e_c_max_m);
                } else {
                    print!(" {:>7}", "-");
                }
            }
            println!();
        }
        let p = mine.iter().find(|c| c.kp_factor == 1.0 && c.ka == 0.0);
        let best = mine
            .iter()
            .filter(|c| c.stable)
            .min_by(|a, b| a.e_c_max_m.total_cmp(&b.e_c_max_m));
        if let (Some(p), Some(b)) = (p, best) {
            println!(
                "{fb}: best stable {:.3} m at Kp ×{:.1}, Ka {}: {:+.0} % against P at its limit ({:.3} m{})",
                b.e_c_max_m,
                b.kp_factor,
                b.ka,
                100.0 * (b.e_c_max_m / p.e_c_max_m - 1.0),
                p.e_c_max_m,
                if p.stable { "" } else { ", not stable" }
            );
        }
    }
}
