//! `boomlab fmu`: the scene as an FMI 2.0 co-simulation FMU. The FMU's library is the `fmu/`
//! crate's cdylib, `libboomlab_fmu.so`: taken from `--library`, else `$BOOMLAB_FMU_LIBRARY`,
//! else beside this executable (cargo puts both in `target/<profile>/`); when it is not there
//! and this executable was built from a clone that is still at hand, it is built with cargo
//! first (the same profile, the same target folder), once.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use boomlab::experiments::fmu;
use boomlab::Error;

#[derive(clap::Args)]
pub struct Args {
    /// The scene [default: the embedded default scene].
    pub scene: Option<PathBuf>,
    /// The FMU file to write.
    #[arg(long, value_name = "FILE.fmu")]
    pub out: PathBuf,
    #[command(flatten)]
    pub overrides: super::SetArgs,
    /// The FMU's library (libboomlab_fmu.so) to pack [default: $BOOMLAB_FMU_LIBRARY, else the
    /// one beside this executable, built with cargo if missing].
    #[arg(long, value_name = "FILE")]
    pub library: Option<PathBuf>,
}

const LIB: &str = "libboomlab_fmu.so";

/// Builds the library with cargo, as this executable was built (profile, target folder).
fn build_library(exe_dir: &Path) -> Result<PathBuf, Error> {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let profile_dir = exe_dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("release");
    let target = exe_dir.parent().unwrap_or(exe_dir);
    let not_built = |why: String| {
        Error::Flag {
        flag: "--library".into(),
        msg: format!(
            "the FMU's library {LIB} is not beside {} ({why}); build it with `cargo build --release -p boomlab-fmu` in the clone, or name it with --library",
            exe_dir.display()
        ),
    }
    };
    if !manifest.exists() {
        return Err(not_built(format!("no clone at {}", manifest.display())));
    }
    let profile = if profile_dir == "debug" {
        "dev"
    } else {
        profile_dir
    };
    eprintln!("building the FMU's library: cargo build -p boomlab-fmu --profile {profile} (once)");
    let status = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
        .args([
            "build",
            "--locked",
            "-p",
            "boomlab-fmu",
            "--profile",
            profile,
            "--manifest-path",
        ])
        .arg(&manifest)
        .env("CARGO_TARGET_DIR", target)
        .status()
        .map_err(|e| not_built(format!("cargo did not start: {e}")))?;
    let lib = exe_dir.join(LIB);
    if status.success() && lib.exists() {
        Ok(lib)
    } else {
        Err(not_built(format!("cargo build failed: {status}")))
    }
}

fn library(a: &Args) -> Result<PathBuf, Error> {
    if let Some(p) = a
        .library
        .clone()
        .or_else(|| std::env::var_os("BOOMLAB_FMU_LIBRARY").map(PathBuf::from))
    {
        return if p.is_file() {
            Ok(p)
        } else {
            Err(Error::io(
                &p,
                std::io::Error::from(std::io::ErrorKind::NotFound),
            ))
        };
    }
    let exe = std::env::current_exe().map_err(|e| Error::io("the boomlab executable", e))?;
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    // cargo puts test and bench binaries in target/<profile>/deps: the library is one up.
    for d in [
        dir.clone(),
        dir.parent().map(Path::to_path_buf).unwrap_or_default(),
    ] {
        if d.join(LIB).is_file() {
            return Ok(d.join(LIB));
        }
    }
    build_library(&dir)
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let source = super::source(&a.scene)?;
    // The scene is checked before anything is built.
    boomlab::scene::load(&source, &a.overrides.sets)?;
    let lib = library(&a)?;
    let e = fmu::export(&source, &a.overrides.sets, &lib, &a.out)?;
    let (outputs, inputs, params) = e.counts;
    println!(
        "wrote {}: FMI 2.0 co-simulation, GUID {}, {outputs} outputs, {inputs} inputs, {params} parameters",
        e.path.display(),
        e.guid
    );
    Ok(ExitCode::SUCCESS)
}
