//! The commands: each module parses one command's arguments, calls the library and prints.

pub mod allan;
pub mod bench;
pub mod calibrate;
pub mod check;
pub mod compare;
pub mod fmu;
pub mod freqresp;
pub mod identify;
pub mod run;
pub mod schema;
pub mod study;
pub mod sweep;
pub mod sysid;
pub mod test;
pub mod tune;
pub mod tune_zn;

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::scene::SceneSource;
use boomlab::Error;

/// The scene file given, or the built-in scene `builtin` (a command's default base scene).
pub fn source_or(scene: &Option<PathBuf>, builtin: &str) -> Result<SceneSource, Error> {
    match scene {
        Some(p) => SceneSource::from_file(p),
        None => Ok(SceneSource::builtin(builtin).expect("built in")),
    }
}

/// The scene file given, or the embedded default scene.
pub fn source(scene: &Option<PathBuf>) -> Result<SceneSource, Error> {
    match scene {
        Some(p) => SceneSource::from_file(p),
        None => Ok(SceneSource::embedded_default()),
    }
}

/// `--set KEY=VALUE`, as every command but `compare --envelope` takes it.
#[derive(clap::Args)]
pub struct SetArgs {
    /// Override a field of the scene by its dotted path (read as TOML), e.g.
    /// hydraulics.supply_pressure_pa=15e6; repeat for several.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// `--json` and `--set`, as the experiments take them.
#[derive(clap::Args)]
pub struct JsonSets {
    /// Print the result as JSON (its fields are in the guide's commands chapter).
    #[arg(long)]
    pub json: bool,
    /// Override a field of the scene by its dotted path (read as TOML), e.g.
    /// hydraulics.supply_pressure_pa=15e6; repeat for several.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// The arguments of the draw-wire commands (`sysid`, `tune-zn`).
#[derive(clap::Args)]
pub struct RecordArgs {
    /// Record scene [default: the built-in scenes/linear_wire_sysid.toml].
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub common: JsonSets,
}

/// SIGINT and SIGTERM handlers for a command that stops cleanly: the first signal sets the
/// returned flags (`stop` true, `signal` its number), a second one ends the process at once
/// with exit 128 + its number.
pub struct Stop {
    pub stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    pub signal: std::sync::Arc<std::sync::atomic::AtomicUsize>,
}

pub fn stop_on_signals() -> Result<Stop, Error> {
    use std::sync::Arc;
    let s = Stop {
        stop: Arc::new(std::sync::atomic::AtomicBool::new(false)),
        signal: Arc::new(std::sync::atomic::AtomicUsize::new(0)),
    };
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&s.stop))
            .and_then(|_| signal_hook::flag::register(sig, Arc::clone(&s.stop)))
            .and_then(|_| {
                signal_hook::flag::register_usize(sig, Arc::clone(&s.signal), sig as usize)
            })
            .map_err(|e| Error::io("signal handler", e))?;
    }
    Ok(s)
}

/// SIGINT and SIGTERM handlers for a command whose runs stop cleanly: the first signal asks
/// every run to stop at its next tick ([`boomlab::sim::request_stop`]; the command then writes
/// what it has and exits 128 + the signal) and sets the returned flags, a second one ends the
/// process at once.
pub fn stop_runs_on_signals() -> Result<Stop, Error> {
    let s = stop_on_signals()?;
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // SAFETY: the action is one atomic store, which is async-signal-safe.
        unsafe { signal_hook::low_level::register(sig, move || boomlab::sim::request_stop(sig)) }
            .map_err(|e| Error::io("signal handler", e))?;
    }
    Ok(s)
}

/// Pretty JSON on stdout.
pub fn print_json(v: &impl serde::Serialize) {
    println!("{}", serde_json::to_string_pretty(v).expect("json"));
}

/// Help and version go out as clap writes them; a usage error becomes one line (clap's message
/// and its tip, without the usage block) and exit code 2.
pub fn clap_error(e: clap::Error) -> ExitCode {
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
