//! `boomlab tune`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::experiments::tune::{
    check_preset_path, paper_gains_text, paper_procedure, tune_with, write_preset, TuneOptions,
};
use boomlab::Error;

use super::{print_json, source_or};

#[derive(clap::Args)]
pub struct Args {
    /// Base scene (machine, hydraulics, sensors) [default: scenes/hiab_path_p_encoder.toml].
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub common: super::JsonSets,
    /// Write the result as the `tuned` preset (scenes/presets/tuned_gains.toml; rebuild to embed it).
    #[arg(long)]
    pub write: Option<PathBuf>,
    /// Instead: the paper's literal procedure (Sect. III.A) on each joint's step tests: Kp at the
    /// P limit, then Kp raised 10 % at a time with the smallest Ka that removes the oscillation,
    /// until no Ka removes it; prints each round.
    #[arg(long, conflicts_with = "write")]
    pub paper_procedure: bool,
    /// Also count noise-driven valve motion as instability (the paper's encoder Ka limit): a
    /// gain fails when the valve command's rate RMS, moving or holding, exceeds this many
    /// times that of the same loop fed the true motion.
    #[arg(long)]
    pub valve_noise_ratio: Option<f64>,
    /// Only the P stage (each joint's P limit and P gain, checked on the path); the SFC
    /// columns are left at 0. Seconds instead of tens of seconds.
    #[arg(long, conflicts_with_all = ["write", "paper_procedure"])]
    pub p_only: bool,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    // SIGINT or SIGTERM stop the run in progress at its next tick; the command ends with
    // exit 130 / 143 and writes nothing half-done.
    super::stop_runs_on_signals()?;
    let src = source_or(&a.scene, "hiab_path_p_encoder.toml")?;
    // The folder is checked before the tuning's minutes, the file written after the table.
    if let Some(path) = &a.write {
        check_preset_path(path)?;
    }
    if a.paper_procedure {
        let rounds = paper_procedure(&src, &a.common.sets, None)?;
        boomlab::sim::check_stop()?;
        if a.common.json {
            print_json(&rounds);
        } else {
            println!("{:<8} {:<6} {:>5} {:>10} {:>10}   (each round: Kp raised 10 %, the smallest Ka that stops the oscillation; the last round is the result)", "feedback", "joint", "round", "Kp", "Ka");
            for (fb, per) in &rounds {
                for (j, rs) in per {
                    for (i, r) in rs.iter().enumerate() {
                        println!("{:<8} {:<6} {:>5} {:>10.3} {:>10.4}", fb, j, i, r.kp, r.ka);
                    }
                }
            }
        }
        return Ok(ExitCode::SUCCESS);
    }
    let t = tune_with(
        &src,
        &a.common.sets,
        &TuneOptions {
            valve_noise_ratio: a.valve_noise_ratio,
            p_only: a.p_only,
        },
    )?;
    boomlab::sim::check_stop()?;
    if a.common.json {
        print_json(&t);
    } else {
        println!(
            "{:<8} {:<6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>12} {:>10}   paper (Table II, Sect. III.A)",
            "feedback", "joint", "P Kp lim", "P Kp", "SFC Kp", "SFC Ka", "Ka ceil", "SFC Kp lim", "Kp at ceil", "path scale"
        );
        for (fb, per) in &t {
            for (j, g) in per {
                println!(
                    "{:<8} {:<6} {:>9.3} {:>9.3} {:>9.3} {:>9.4} {:>9.4} {:>11.3} {:>12.3} {:>10.3}   {}",
                    fb,
                    j,
                    g.p_kp_limit,
                    g.p_kp,
                    g.sfc_kp,
                    g.sfc_ka,
                    g.sfc_ka_ceiling,
                    g.sfc_kp_limit,
                    g.sfc_kp_edge,
                    g.sfc_path_scale,
                    paper_gains_text(j, fb)
                );
            }
        }
    }
    // The table is out before the file is written, so a failed write loses nothing.
    if let Some(path) = &a.write {
        write_preset(path, &t)?;
        if a.common.json {
            eprintln!("wrote {}", path.display());
        } else {
            println!("wrote {}", path.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
