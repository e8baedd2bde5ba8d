//! `boomlab check`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::experiments::check::{check, Checked};
use boomlab::Error;

#[derive(clap::Args)]
pub struct Args {
    /// A scene (.toml) or a URDF (.urdf).
    pub file: PathBuf,
    #[command(flatten)]
    pub overrides: super::SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let file = a.file.display();
    match check(&a.file, &a.overrides.sets)? {
        Checked::Urdf {
            robot,
            bodies,
            joints,
            compliant,
            frames,
        } => println!(
            "{file}: ok: robot `{robot}`, {bodies} bodies, {} movable joints ({}){}, {frames} frames",
            joints.len(),
            joints.join(", "),
            optional(", compliant joints ({})", &compliant),
        ),
        Checked::Scene {
            name,
            duration_s,
            control_hz,
            physics_hz,
            actuators,
            modes_hz,
        } => println!(
            "{file}: ok: scene `{name}`, {duration_s} s at {control_hz} Hz control / {physics_hz} Hz physics, actuators: {}{}",
            actuators.join(", "),
            optional(
                "; linearised modes at the start {} Hz",
                &modes_hz.iter().map(|f| format!("{f:.2}")).collect::<Vec<_>>()
            ),
        ),
    }
    Ok(ExitCode::SUCCESS)
}

/// `template` with `{}` replaced by the items, comma-separated; empty for no items.
fn optional(template: &str, items: &[String]) -> String {
    if items.is_empty() {
        String::new()
    } else {
        template.replace("{}", &items.join(", "))
    }
}
