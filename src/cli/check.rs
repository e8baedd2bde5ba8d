//! `boomlab check`.

use std::path::PathBuf;
use std::process::ExitCode;

use boomlab::model::urdf;
use boomlab::scene::{self, SceneSource};
use boomlab::sim::Sim;
use boomlab::Error;

#[derive(clap::Args)]
pub struct Args {
    /// A scene (.toml) or a URDF (.urdf).
    pub file: PathBuf,
    #[command(flatten)]
    pub overrides: super::SetArgs,
}

pub fn run(a: Args) -> Result<ExitCode, Error> {
    let file = &a.file;
    let is_urdf = file
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
    if is_urdf {
        if let Some(k) = a.overrides.sets.first() {
            return Err(Error::Urdf {
                file: file.clone(),
                msg: format!("--set {k}: overrides apply to scenes, not to a URDF"),
            });
        }
        let m = urdf::load_file(file)?;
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
        let src = SceneSource::from_file(file)?;
        let (scene, model) = scene::load(&src, &a.overrides.sets)?;
        let sim = Sim::new(&scene, model)?;
        println!(
            "{}: ok: scene `{}`, {} s at {} Hz control / {} Hz physics, actuators: {}",
            file.display(),
            scene.name,
            scene.duration_s,
            scene.rates.control_hz,
            scene.rates.physics_hz,
            sim.actuators()
                .iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(ExitCode::SUCCESS)
}
