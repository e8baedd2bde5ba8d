//! The `boomlab` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use boomlab::run::{run_scene, RunOptions};
use boomlab::scene::SceneSource;
use boomlab::Error;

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
    Run {
        /// Scene file (TOML).
        scene: Option<PathBuf>,
        /// Output folder [default: runs/<scene name>/].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override the scene's seed (0 … 2^63 − 1, as a TOML integer holds).
        #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64))]
        seed: Option<u64>,
        /// Override a scene field by its dotted path, e.g. hydraulics.supply_pressure_pa=15e6.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Do not write the default Rerun recording DIR/recording.rrd.
        #[arg(long, conflicts_with = "save")]
        no_record: bool,
        /// Write the Rerun recording here instead of DIR/recording.rrd.
        #[arg(long, value_name = "FILE.rrd")]
        save: Option<PathBuf>,
        /// Start a Rerun viewer (`rerun` on PATH) and stream the run to it live.
        #[arg(long)]
        spawn: bool,
        /// Stream the run live to a running Rerun viewer [default URL: rerun+http://127.0.0.1:9876/proxy].
        #[arg(long, value_name = "URL", num_args = 0..=1, default_missing_value = boomlab::viz::DEFAULT_URL)]
        connect: Option<String>,
    },
    /// Identify Table I (ω_n, δ_n, K_qa per joint) on the simulated machine.
    #[command(allow_negative_numbers = true)]
    Identify {
        /// Base scene: machine, hydraulics and pose [default: the built-in scenes/hiab_valve_steps.toml].
        scene: Option<PathBuf>,
        /// Print JSON: {"lift": {"omega_n_rad_s", "delta_n", "k_qa_rad_s"}, ...}.
        #[arg(long)]
        json: bool,
        /// Magnitude of the open-loop valve input.
        #[arg(long, default_value_t = 0.25)]
        input: f64,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Open-loop frequency response of the machine: each valve to every joint's angular
    /// acceleration, beside eq. (12) with the paper's Table I.
    #[command(allow_negative_numbers = true)]
    Freqresp {
        /// Base scene: machine, hydraulics and pose [default: the built-in scenes/hiab_valve_steps.toml].
        scene: Option<PathBuf>,
        /// Print JSON: {"<driven joint>": {"bias", "points": [{"freq_hz", "joints": {"<joint>": {"gain", "phase_deg"}}, "model"}]}}.
        #[arg(long)]
        json: bool,
        /// Frequencies (Hz), comma-separated [default: 1 to 30 Hz, 17 points].
        #[arg(long, value_delimiter = ',')]
        freqs: Vec<f64>,
        /// Amplitude of the sine on the valve (normalised input).
        #[arg(long, default_value_t = 0.03)]
        amplitude: f64,
        /// Constant input under the sine, which keeps the cylinder sliding (normalised).
        #[arg(long, default_value_t = 0.1)]
        bias: f64,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Measure the plant's speed on a scene, headless (real-time factor, µs per physics step).
    #[command(allow_negative_numbers = true)]
    Bench {
        /// Scene [default: the embedded default scene].
        scene: Option<PathBuf>,
        /// Number of timed runs (the median is reported).
        #[arg(long, default_value_t = 5, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
        repeat: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// The plant alone: no sensors, only the `truth` estimator.
        #[arg(long)]
        plant: bool,
        /// What the runs write to: nothing, the rows in memory, or also a Rerun file.
        #[arg(long, value_enum, default_value = "null")]
        sink: boomlab::bench::BenchSink,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Record a static MEMS axis and compare its Allan deviation with the configured noise.
    #[command(allow_negative_numbers = true)]
    Allan {
        /// Scene whose sensor error model is used [default: the embedded default scene].
        scene: Option<PathBuf>,
        /// Axis to record.
        #[arg(long, value_enum, default_value = "az")]
        axis: boomlab::allan::AllanAxis,
        /// Recorded time (s) [default: 20000 for az, 400000 for gx]; the floor needs about
        /// 20× the bias correlation time, and the gyro's lies under its white noise until ~2000 s.
        #[arg(long)]
        duration: Option<f64>,
        /// Sampling rate (Hz) [default: 200 for az, 50 for gx].
        #[arg(long)]
        rate: Option<f64>,
        /// Where to write the curve (CSV: tau_s, adev).
        #[arg(long, default_value = "runs/allan.csv")]
        out: PathBuf,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Tune P and state-feedback gains on the simulated machine the way the paper did.
    #[command(allow_negative_numbers = true)]
    Tune {
        /// Base scene (machine, hydraulics, sensors) [default: scenes/hiab_path_p_encoder.toml].
        scene: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Overrides of the base scene, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Write the result as the `tuned` preset (scenes/presets/tuned_gains.toml; rebuild to embed it).
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Rybarczyk's calibration of the set-point compensation on the simulated linear drive:
    /// repeated moves, tables of h_a and h_b, fits of c_a and c_u.
    #[command(allow_negative_numbers = true)]
    CalibrateCompensation {
        /// Base scene [default: the built-in scenes/linear_drive.toml].
        scene: Option<PathBuf>,
        /// Supply pressures (MPa), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "5,7,9,11")]
        pressures_mpa: Vec<f64>,
        /// Set points (mm), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "80,95,110")]
        set_points_mm: Vec<f64>,
        /// Moves per pressure and set point (seeds 1..N).
        #[arg(long, default_value_t = 10)]
        repeats: usize,
        /// Write the twelve scenes linear_comp_u{80,110}_p{5,9,11}_{on,off}.toml, with the
        /// fitted coefficients, into this folder.
        #[arg(long, value_name = "DIR")]
        write_scenes: Option<PathBuf>,
        /// Print JSON (moves, statistics, coefficients).
        #[arg(long)]
        json: bool,
        /// Overrides of the base scene, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Identify an ARX model of the linear drive from its draw-wire sensor (seeds/001_…).
    #[command(allow_negative_numbers = true)]
    Sysid {
        /// Record scene [default: the built-in scenes/linear_wire_sysid.toml].
        scene: Option<PathBuf>,
        /// Print JSON: {"fit_percent", "a", "b", "nk", ...}.
        #[arg(long)]
        json: bool,
        /// Overrides of the scene, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Ziegler–Nichols ultimate gain and period on the ARX model and on the simulated drive,
    /// and the P, PI, PD and PID gains of the paper's Table 1.
    #[command(allow_negative_numbers = true)]
    TuneZn {
        /// Record scene [default: the built-in scenes/linear_wire_sysid.toml].
        scene: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Overrides of the scene, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// The paper's experiment: the default path with P and SFC, encoder and MEMS feedback.
    #[command(allow_negative_numbers = true)]
    Compare {
        /// Gain preset: tuned or paper.
        #[arg(long, default_value = "tuned")]
        gains: String,
        /// Print JSON.
        #[arg(long)]
        json: bool,
        /// Instead: the state-feedback envelope, SFC with Kp at 1–3× the tuned P limits and Ka
        /// 0–0.025 on both joints, whether each run is stable and its max e_c.
        #[arg(long, conflicts_with_all = ["gains", "out"])]
        envelope: bool,
        /// Also write each run's telemetry.csv, sensors.csv and summary.json to
        /// DIR/<controller>_<feedback>/, and the table to DIR/compare.json.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// The seed of all four runs (default: the scene's, 1).
        #[arg(long, value_parser = clap::value_parser!(u64).range(..=i64::MAX as u64), conflicts_with = "envelope")]
        seed: Option<u64>,
        /// Override a field of the four runs' scene (the default path scene), as for `run`; the
        /// controller, gains and feedback of each configuration are set after these. The
        /// damping column keeps the Table I identified on the built-in machine.
        #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "envelope")]
        sets: Vec<String>,
    },
    /// Validate a scene or a URDF without running it.
    #[command(allow_negative_numbers = true)]
    Check {
        /// A scene (.toml) or a URDF (.urdf).
        file: PathBuf,
        /// Overrides, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// The scene file given, or the built-in scene `builtin` (a command's default base scene).
fn source_or(scene: &Option<PathBuf>, builtin: &str) -> Result<SceneSource, Error> {
    match scene {
        Some(p) => SceneSource::from_file(p),
        None => Ok(SceneSource::builtin(builtin).expect("built in")),
    }
}

fn source(scene: &Option<PathBuf>) -> Result<SceneSource, Error> {
    match scene {
        Some(p) => SceneSource::from_file(p),
        None => Ok(SceneSource::embedded_default()),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_error(e),
    };
    match real_main(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_bad_input() { 2 } else { 1 })
        }
    }
}

/// Help and version go out as clap writes them; a usage error becomes one line (clap's message
/// and its tip, without the usage block) and exit code 2.
fn clap_error(e: clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit();
    }
    let text = e.render().to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines
        .next()
        .unwrap_or("error: bad command line")
        .to_string();
    let tips: Vec<&str> = lines.filter(|l| l.starts_with("tip:")).collect();
    let line = if tips.is_empty() {
        first
    } else {
        format!("{first} ({})", tips.join("; "))
    };
    eprintln!("{line} (see boomlab --help)");
    ExitCode::from(2)
}

fn real_main(cli: Cli) -> Result<ExitCode, Error> {
    match cli.command {
        Command::Run {
            scene,
            out,
            seed,
            sets,
            no_record,
            save,
            spawn,
            connect,
        } => {
            let src = source(&scene)?;
            let outcome = run_scene(
                &src,
                &RunOptions {
                    out_dir: out,
                    seed,
                    sets,
                    record: boomlab::viz::RecordOptions {
                        save,
                        spawn,
                        connect,
                    },
                    no_record,
                },
            )?;
            for e in &outcome.sink_errors {
                eprintln!("error: {e}");
            }
            let s = &outcome.summary;
            println!(
                "scene {}  seed {}  simulated {:.3} s in {:.3} s ({:.0}x real time, {} physics steps)",
                s.scene, s.seed, s.sim_time_s, s.wall_time_s, s.realtime_factor, s.physics_steps
            );
            println!(
                "{:<8} {:>10} {:>10} {:>12} {:>11} {:>11} {:>13}",
                "joint", "q0 [rad|m]", "q_end", "|qd|max", "pA max MPa", "pB max MPa", "|F|max kN"
            );
            for (name, j) in &s.joints {
                let mpa = |v: Option<f64>| {
                    v.map(|x| format!("{:.2}", x / 1e6))
                        .unwrap_or_else(|| "-".into())
                };
                println!(
                    "{:<8} {:>10.4} {:>10.4} {:>12.4} {:>11} {:>11} {:>13}",
                    name,
                    j.q_start_rad,
                    j.q_end_rad,
                    j.qd_max_abs_rad_s,
                    mpa(j.pa_max_pa),
                    mpa(j.pb_max_pa),
                    j.cyl_force_max_abs_n
                        .map(|x| format!("{:.2}", x / 1e3))
                        .unwrap_or_else(|| "-".into())
                );
            }
            if let (Some(m), Some(r)) = (s.e_c_max_m, s.e_c_rms_m) {
                println!("tracking error e_c: max {m:.4} m, RMS {r:.4} m");
            }
            if outcome.write_errors.is_empty() {
                println!(
                    "wrote {}/telemetry.csv{} and summary.json",
                    outcome.out_dir.display(),
                    if outcome.recording.sensors.is_some() {
                        ", sensors.csv"
                    } else {
                        ""
                    }
                );
            }
            for e in &outcome.write_errors {
                eprintln!("error: {e}");
            }
            if let Some(p) = &outcome.rrd {
                println!(
                    "wrote {} (open it with: rerun {})",
                    p.display(),
                    p.display()
                );
            }
            if let Some(e) = outcome.error {
                eprintln!("error: {e}");
                return Ok(ExitCode::from(1));
            }
            if !outcome.sink_errors.is_empty() || !outcome.write_errors.is_empty() {
                // A requested viewer or file could not be used: the run's other outputs are
                // complete, but say so in the exit code.
                return Ok(ExitCode::from(2));
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Freqresp {
            scene,
            json,
            freqs,
            amplitude,
            bias,
            sets,
        } => {
            let src = source_or(&scene, "hiab_valve_steps.toml")?;
            let mut opts = boomlab::freqresp::FreqRespOptions {
                amplitude,
                bias,
                sets,
                ..Default::default()
            };
            if !freqs.is_empty() {
                opts.freqs_hz = freqs;
            }
            let sweeps = boomlab::freqresp::freqresp(&src, &opts)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&sweeps).expect("json"));
                return Ok(ExitCode::SUCCESS);
            }
            for (driven, sweep) in &sweeps {
                let names: Vec<&String> = sweep.points[0].joints.keys().collect();
                println!(
                    "valve `{driven}`: {bias:+} + {amplitude} sin(2πft), other valves closed; |α/u| per unit input in rad/s² (m/s² for a sliding joint), phase in degrees",
                    bias = sweep.bias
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
        Command::Identify {
            scene,
            json,
            input,
            sets,
        } => {
            let src = source_or(&scene, "hiab_valve_steps.toml")?;
            let opts = boomlab::identify::IdentifyOptions {
                input,
                sets,
                ..Default::default()
            };
            let ids = boomlab::identify::identify(&src, &opts)?;
            if json {
                let map: std::collections::BTreeMap<_, _> = ids
                    .iter()
                    .map(|(k, v)| (k.clone(), v.figures.clone()))
                    .collect();
                println!("{}", serde_json::to_string_pretty(&map).expect("json"));
                return Ok(ExitCode::SUCCESS);
            }
            println!(
                "Table I on the simulated machine (open-loop input ±{input}), beside the paper's:"
            );
            println!(
                "{:<6} {:>10} {:>8} {:>9} {:>8} {:>11} {:>8}   {:>15} {:>21}",
                "joint",
                "ω_n rad/s",
                "paper",
                "δ_n",
                "paper",
                "K_qa rad/s",
                "paper",
                "K_qa (+u / −u)",
                "ω_n, δ_n (+u / −u)"
            );
            for (name, id) in &ids {
                let paper = boomlab::identify::PAPER_TABLE_I
                    .iter()
                    .find(|p| p.0 == name);
                let p = |i: usize| {
                    paper
                        .map(|p| format!("{:.2}", [p.1, p.2, p.3][i]))
                        .unwrap_or_else(|| "-".into())
                };
                let f = &id.figures;
                println!(
                    "{:<6} {:>10.2} {:>8} {:>9.3} {:>8} {:>11.3} {:>8}   {:>7.3} / {:<6.3} {:>5.1}, {:.3} / {:.1}, {:.3}",
                    name,
                    f.omega_n_rad_s,
                    p(0),
                    f.delta_n,
                    p(1),
                    f.k_qa_rad_s,
                    p(2),
                    id.k_qa_pos,
                    id.k_qa_neg,
                    id.halt_pos.0,
                    id.halt_pos.1,
                    id.halt_neg.0,
                    id.halt_neg.1
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            scene,
            repeat,
            json,
            plant,
            sink,
            mut sets,
        } => {
            let src = source(&scene)?;
            if plant {
                sets.extend(
                    [
                        "sensors.enabled=false",
                        "estimation.estimators=[\"truth\"]",
                        "estimation.feedback=\"truth\"",
                    ]
                    .map(String::from),
                );
            }
            let r = boomlab::bench::bench(&src, &sets, repeat, sink)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&r).expect("json"));
            } else {
                println!(
                    "{} (sink {:?}): {:.1} s simulated, {} physics steps; median of {} runs: {:.4} s wall, {:.0}x real time (best {:.0}x), {:.2} us per physics step",
                    r.scene, r.sink, r.sim_time_s, r.physics_steps, r.repeats, r.wall_time_s, r.realtime_factor, r.best_realtime_factor, r.us_per_physics_step
                );
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Allan {
            scene,
            axis,
            duration,
            rate,
            out,
            sets,
        } => {
            let src = source(&scene)?;
            let (sc, _) = boomlab::scene::load(&src, &sets)?;
            let gyro = axis == boomlab::allan::AllanAxis::Gx;
            let duration = duration.unwrap_or(if gyro { 400_000.0 } else { 20_000.0 });
            let rate = rate.unwrap_or(if gyro { 50.0 } else { 200.0 });
            let r = boomlab::allan::allan(&sc.sensors.errors(), axis, duration, rate, sc.seed)?;
            if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
                std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            }
            let mut text = String::from("tau_s,adev\n");
            for (t, a) in &r.curve {
                text.push_str(&format!("{t},{a}\n"));
            }
            std::fs::write(&out, text).map_err(|e| Error::io(&out, e))?;
            let unit = if axis == boomlab::allan::AllanAxis::Az {
                "m/s²"
            } else {
                "rad/s"
            };
            println!(
                "{:?}: {} s at {} Hz, {} points written to {}",
                axis,
                duration,
                rate,
                r.curve.len(),
                out.display()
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
        Command::Sysid { scene, json, sets } => {
            let src = source_or(&scene, "linear_wire_sysid.toml")?;
            let rec = boomlab::linear::sysid::record(&src, &sets)?;
            let id = boomlab::linear::sysid::identify(&rec, 4, 4, 1)?;
            if json {
                let v = serde_json::json!({
                    "fit_percent": id.fit_percent,
                    "a": id.arx.a,
                    "b": id.arx.b,
                    "nk": id.arx.nk,
                    "ts_s": id.arx.ts,
                    "samples": id.samples,
                    "estimation_samples": id.estimation_samples,
                    "residual_autocorr": id.residual_autocorr,
                    "residual_input_xcorr": id.residual_input_xcorr,
                    "bound_99": id.bound_99,
                });
                println!("{}", serde_json::to_string_pretty(&v).expect("json"));
            } else {
                print_identification(&id);
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::TuneZn { scene, json, sets } => {
            let src = source_or(&scene, "linear_wire_sysid.toml")?;
            use boomlab::linear::sysid;
            let rec = sysid::record(&src, &sets)?;
            let id = sysid::identify(&rec, 4, 4, 1)?;
            let (k_m, t_m) = sysid::ultimate_on_model(&id.arx).ok_or_else(|| {
                Error::Input("tune-zn: the ARX model has no finite ultimate gain".into())
            })?;
            let (k_d, t_d) = sysid::ultimate_on_drive(&src, &sets, k_m)?;
            // The shipped closed loops (the model's PID row, adjusted) on the drive and on the
            // model.
            let mut agreement = serde_json::Map::new();
            for name in ["step", "sine"] {
                let cl = SceneSource::builtin(&format!("linear_wire_pid_{name}.toml"))
                    .expect("built in");
                let (fit, r, y, _) = sysid::closed_loop_agreement(&id.arx, &cl, &[])?;
                let n = r.len();
                let tail = n - n / 10;
                let sse = (tail..n).map(|k| r[k] - y[k]).sum::<f64>() / (n - tail) as f64;
                agreement.insert(
                    name.into(),
                    serde_json::json!({"fit_percent": fit, "mean_error_last_10pc_m": sse}),
                );
            }
            let v = serde_json::json!({
                "model": {"kcr": k_m, "tcr_s": t_m, "gains": sysid::zn_table(k_m, t_m)},
                "drive": {"kcr": k_d, "tcr_s": t_d, "gains": sysid::zn_table(k_d, t_d)},
                "fit_percent": id.fit_percent,
                "closed_loop": agreement,
            });
            if json {
                println!("{}", serde_json::to_string_pretty(&v).expect("json"));
            } else {
                println!("ultimate gain and period (P control on the wire reading, gains in 1/m):");
                println!("  ARX model:       Kcr {k_m:.3}  Tcr {t_m:.4} s");
                println!("  simulated drive: Kcr {k_d:.3}  Tcr {t_d:.4} s");
                println!("  (paper: Kcr 0.46, Tcr 7.1481, in its own units)");
                for (name, a) in &agreement {
                    println!(
                        "closed loop ({name}, scenes/linear_wire_pid_{name}.toml): ARX model against the drive: fit {:.2} % (paper: 98 %); mean error over the last 10 %: {:+.4} mm",
                        a["fit_percent"].as_f64().unwrap_or(f64::NAN),
                        a["mean_error_last_10pc_m"].as_f64().unwrap_or(f64::NAN) * 1e3
                    );
                }
                // The paper's own adjustment: its Table 2 step set (Ki 0.028, Kd 0.09) against
                // the Table 1 PID row for its Kcr 0.46, Tcr 7.1481.
                let pid = |k, t| {
                    sysid::zn_table(k, t)
                        .into_iter()
                        .find(|g| g.controller == "PID")
                        .expect("Table 1 has a PID row")
                };
                let paper = pid(0.46, 7.1481);
                let (ki_scale, kd_scale) = (0.028 / paper.ki, 0.09 / paper.kd);
                let m = pid(k_m, t_m);
                println!(
                    "adjusted PID from the ARX model (Ki x{ki_scale:.4}, Kd x{kd_scale:.4}, the paper's Table 2 step set against its ZN values): Kp {:.3}, Ki {:.2}, Kd {:.4}",
                    m.kp,
                    ki_scale * m.ki,
                    kd_scale * m.kd
                );
                for (label, k, t) in [("ARX model", k_m, t_m), ("simulated drive", k_d, t_d)] {
                    println!("Table 1 gains from the {label}:");
                    println!(
                        "  {:<4} {:>10} {:>10} {:>10} {:>10} {:>10}",
                        "", "Kp", "Ti s", "Td s", "Ki", "Kd"
                    );
                    for g in sysid::zn_table(k, t) {
                        let (ti, td) = (g.ti_s.unwrap_or(f64::NAN), g.td_s.unwrap_or(f64::NAN));
                        println!(
                            "  {:<4} {:>10.4} {ti:>10.4} {td:>10.4} {:>10.4} {:>10.4}",
                            g.controller, g.kp, g.ki, g.kd
                        );
                    }
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::CalibrateCompensation {
            scene,
            pressures_mpa,
            set_points_mm,
            repeats,
            write_scenes,
            json,
            sets,
        } => {
            let src = source_or(&scene, "linear_drive.toml")?;
            for (flag, values) in [
                ("--pressures-mpa", &pressures_mpa),
                ("--set-points-mm", &set_points_mm),
            ] {
                if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
                    return Err(Error::Input(format!(
                        "{flag}: every value must be a positive number, got {v}"
                    )));
                }
            }
            let opts = boomlab::linear::calibrate::CalibrationOptions {
                pressures_pa: pressures_mpa.iter().map(|p| p * 1e6).collect(),
                set_points_m: set_points_mm.iter().map(|u| u * 1e-3).collect(),
                repeats,
                sets,
            };
            let cal = boomlab::linear::calibrate::calibrate(&src, &opts)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&cal).expect("json"));
            } else {
                print_calibration(&cal);
            }
            if let Some(dir) = write_scenes {
                std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
                for u in [0.080, 0.110] {
                    for p in [5e6, 9e6, 11e6] {
                        for on in [false, true] {
                            let (name, body) = boomlab::linear::calibrate::case_scene(
                                &src.text,
                                p,
                                u,
                                on,
                                &cal.coefficients,
                            )
                            .map_err(Error::Input)?;
                            let path = dir.join(format!("{name}.toml"));
                            let text = format!(
                                "# Written by `boomlab calibrate-compensation --write-scenes` from the linear-drive\n# base scene (scenes/linear_drive.toml, documented there): u = {:.0} mm, p0 = {:.0} MPa,\n# set-point compensation {} (Rybarczyk eq. 2), c_a and c_u fitted on the simulated stand.\n{body}",
                                u * 1e3,
                                p / 1e6,
                                if on { "on" } else { "off" }
                            );
                            std::fs::write(&path, text).map_err(|e| Error::io(&path, e))?;
                            if !json {
                                println!("wrote {}", path.display());
                            }
                        }
                    }
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Tune {
            scene,
            json,
            sets,
            write,
        } => {
            let src = source_or(&scene, "hiab_path_p_encoder.toml")?;
            // The folder is checked before the tuning's 10 s, the file written after the table.
            if let Some(path) = &write {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    if !dir.is_dir() {
                        return Err(Error::Input(format!(
                            "--write {}: no folder {}",
                            path.display(),
                            dir.display()
                        )));
                    }
                }
            }
            let t = boomlab::tune::tune(&src, &sets)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&t).expect("json"));
            } else {
                println!(
                "{:<8} {:<6} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>10}   paper (Table II, Sect. III.A)",
                "feedback", "joint", "P Kp lim", "P Kp", "SFC Kp", "SFC Ka", "Ka ceil", "SFC Kp lim", "path scale"
            );
                for (fb, per) in &t {
                    for (j, g) in per {
                        let paper = match (j.as_str(), fb.as_str()) {
                            ("lift", "encoder") => "P 5.75; SFC Kp 15, Ka 0.025",
                            ("lift", _) => "P 5.75; SFC Kp 15, Ka 0.05",
                            ("tilt", "encoder") => "P 5.75; SFC Kp 10, Ka 0.011",
                            _ => "P 5.75; SFC Kp 10, Ka 0.02",
                        };
                        println!(
                        "{:<8} {:<6} {:>9.3} {:>9.3} {:>9.3} {:>9.4} {:>9.4} {:>11.3} {:>10.3}   {paper}",
                        fb,
                        j,
                        g.p_kp_limit,
                        g.p_kp,
                        g.sfc_kp,
                        g.sfc_ka,
                        g.sfc_ka_ceiling,
                        g.sfc_kp_limit,
                        g.sfc_path_scale
                    );
                    }
                }
            }
            // The table is out before the file is written, so a failed write loses nothing.
            if let Some(path) = &write {
                let text = format!(
                    "# The `tuned` gain preset, written by `boomlab tune --write` (the paper's procedure, Sect. III.A,\n# on the simulated machine): per feedback source and joint. p_kp and sfc_kp keep 80 % of the\n# stability limits found (sfc_kp times the whole-path check's scale), sfc_ka half of the Ka\n# ceiling found on the whole path with both joints closed.\n{}",
                    toml::to_string(&t).expect("toml")
                );
                std::fs::write(path, text).map_err(|e| Error::io(path, e))?;
                if json {
                    eprintln!("wrote {}", path.display());
                } else {
                    println!("wrote {}", path.display());
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Compare {
            gains,
            json,
            envelope,
            out,
            seed,
            mut sets,
        } => {
            if let Some(seed) = seed {
                sets.insert(0, format!("seed={seed}"));
            }
            if gains != "tuned" && gains != "paper" {
                return Err(Error::Input(format!(
                    "compare: --gains must be tuned or paper, got `{gains}`"
                )));
            }
            let src = SceneSource::builtin("hiab_path_p_encoder.toml").expect("built in");
            if envelope {
                let cells = boomlab::compare::envelope(&src)?;
                if json {
                    println!("{}", serde_json::json!({ "cells": cells }));
                    return Ok(ExitCode::SUCCESS);
                }
                print_envelope(&cells);
                return Ok(ExitCode::SUCCESS);
            }
            let ids = boomlab::identify::identify(
                &SceneSource::builtin("hiab_valve_steps.toml").expect("built in"),
                &Default::default(),
            )?;
            let table_i: Vec<_> = ["lift", "tilt"]
                .iter()
                .filter_map(|j| ids.get(*j).map(|i| i.figures.clone()))
                .collect();
            let rows = boomlab::compare::compare(&src, &gains, &table_i, out.as_deref(), &sets)?;
            let table = serde_json::json!({ "gains": gains, "rows": rows });
            if let Some(dir) = &out {
                let path = dir.join("compare.json");
                std::fs::write(&path, format!("{table:#}\n")).map_err(|e| Error::io(&path, e))?;
            }
            if json {
                println!("{}", serde_json::json!({ "rows": rows }));
                return Ok(ExitCode::SUCCESS);
            }
            println!("The default path, {gains} gains (damping: eq. 14 with the identified Table I; open loop δ_n {:.3} / {:.3})", table_i[0].delta_n, table_i[1].delta_n);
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
            for r in &rows {
                println!(
                    "{:<4} {:<8} {:>7.3}/{:<7.3} {:>8.4}/{:<8.4} {:>7} {:>10.4} {:>10.4} {:>10.3} {:>9.4} {:>7.3}/{:<7.3}",
                    r.controller, r.feedback, r.kp[0], r.kp[1], r.ka[0], r.ka[1], r.stable, r.e_c_max_m, r.e_c_rms_m, r.u_rate_rms, r.u_chatter, r.predicted_damping[0], r.predicted_damping[1]
                );
            }
            let find = |c: &str, f: &str| {
                rows.iter()
                    .find(|r| r.controller == c && r.feedback == f)
                    .map(|r| r.e_c_max_m)
                    .unwrap_or(f64::NAN)
            };
            for f in ["encoder", "mems"] {
                println!(
                    "SFC against P, {f}: max e_c {:+.0} %",
                    100.0 * (find("sfc", f) / find("p", f) - 1.0)
                );
            }
            for c in ["p", "sfc"] {
                println!(
                    "MEMS against encoder, {c}: max e_c {:+.0} %",
                    100.0 * (find(c, "mems") / find(c, "encoder") - 1.0)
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
            Ok(ExitCode::SUCCESS)
        }
        Command::Check { file, sets } => {
            let is_urdf = file
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
            if is_urdf {
                if let Some(k) = sets.first() {
                    return Err(Error::Input(format!(
                        "{}: --set {k}: overrides apply to scenes, not to a URDF",
                        file.display()
                    )));
                }
                let m = boomlab::model::urdf::load_file(&file)?;
                println!(
                    "{}: ok: robot `{}`, {} bodies, {} movable joints ({}), {} frames",
                    file.display(),
                    m.name,
                    m.bodies.len(),
                    m.joints.len(),
                    m.joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", "),
                    m.frames.len()
                );
            } else {
                let src = SceneSource::from_file(&file)?;
                let (scene, model) = boomlab::scene::load(&src, &sets)?;
                let sim = boomlab::sim::Sim::new(&scene, model)?;
                println!(
                    "{}: ok: scene `{}`, {} s at {} Hz control / {} Hz physics, actuators: {}",
                    file.display(),
                    scene.name,
                    scene.duration_s,
                    scene.rates.control_hz,
                    scene.rates.physics_hz,
                    sim.actuators
                        .iter()
                        .map(|a| a.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn print_calibration(cal: &boomlab::linear::calibrate::Calibration) {
    for (title, table) in [("h_a (m/s)", &cal.h_a), ("h_b (m/s)", &cal.h_b)] {
        println!("{title}: Rybarczyk Tables 1-2 on the simulated stand");
        println!(
            "{:>8} {:>8} {:>4} {:>11} {:>14} {:>11} {:>11}",
            "p0 MPa", "u mm", "n", "mean", "mean dev.", "s_x", "u(x)"
        );
        for st in table {
            println!(
                "{:>8.1} {:>8.1} {:>4} {:>11.5} {:>14.2e} {:>11.2e} {:>11.2e}",
                st.supply_pa / 1e6,
                st.set_point_m * 1e3,
                st.n,
                st.mean,
                st.mean_deviation,
                st.std,
                st.type_a
            );
        }
    }
    println!("final errors without compensation (mean over the repeats, mm):");
    let mut keys: Vec<(u64, u64)> = cal
        .moves
        .iter()
        .map(|m| ((m.supply_pa) as u64, (m.set_point_m * 1e6) as u64))
        .collect();
    keys.dedup();
    for (p, u) in keys {
        let e: Vec<f64> = cal
            .moves
            .iter()
            .filter(|m| m.supply_pa as u64 == p && (m.set_point_m * 1e6) as u64 == u)
            .map(|m| m.final_error_m)
            .collect();
        println!(
            "  p0 {:>4.1} MPa  u {:>5.1} mm: {:+.2}",
            p as f64 / 1e6,
            u as f64 / 1e3,
            e.iter().sum::<f64>() / e.len() as f64 * 1e3
        );
    }
    let c = &cal.coefficients;
    println!(
        "c_a(h_b) = {:.6e} + {:.6e} h_b + {:.6e} h_b^2 + {:.6e} h_b^3   (h_b in m/s)",
        c.c_a[0], c.c_a[1], c.c_a[2], c.c_a[3]
    );
    println!("c_u(u) = {:.6} + {:.6} u   (u in m)", c.c_u[0], c.c_u[1]);
    println!(
        "largest set-point error of the fit over the moves: {:.2} mm",
        cal.max_fit_error_m * 1e3
    );
}

fn print_identification(id: &boomlab::linear::sysid::Identification) {
    println!(
        "ARX(4, 4, 1) at Ts = {} s from {} samples ({} for estimation, the rest for validation)",
        id.arx.ts, id.samples, id.estimation_samples
    );
    let a: Vec<String> = id.arx.a.iter().map(|v| format!("{v:+.5}")).collect();
    let b: Vec<String> = id.arx.b.iter().map(|v| format!("{v:+.6}")).collect();
    println!(
        "A(q) = 1 {}",
        a.iter()
            .enumerate()
            .map(|(i, v)| format!("{v} q^-{}", i + 1))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "B(q) = {}",
        b.iter()
            .enumerate()
            .map(|(i, v)| format!("{v} q^-{}", i + id.arx.nk))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "validation best fit: {:.2} % (paper: 92.8 %)",
        id.fit_percent
    );
    let worst = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let flag = |v: f64| if v < id.bound_99 { "inside" } else { "OUTSIDE" };
    let (ra, rc) = (
        worst(&id.residual_autocorr),
        worst(&id.residual_input_xcorr),
    );
    println!(
        "residuals: |autocorrelation| max {ra:.3} ({}), |cross-correlation with u| max {rc:.3} ({}), 99 % bound {:.3}",
        flag(ra),
        flag(rc),
        id.bound_99
    );
}

/// `compare --envelope`: max e_c per (Kp factor, Ka), `-` where unstable, and the best run of
/// each feedback source against P control at its limit (factor 1, Ka 0).
fn print_envelope(cells: &[boomlab::compare::EnvelopeCell]) {
    use boomlab::compare::ENVELOPE_KA;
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
