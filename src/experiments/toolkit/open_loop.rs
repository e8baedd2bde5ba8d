//! Open-loop runs of a scene's machine: its controller, path, stand loops and inputs removed,
//! one valve driven (`identify`, `freqresp`, `compare`'s Table I).

use crate::error::{Error, Result};
use crate::model::MachineModel;
use crate::numerics::signal::Signal;
use crate::scene::{self, Scene, SceneSource};
use crate::sim::Sim;
use crate::telemetry::Recording;

/// The scene with its controller, path, stand loops and inputs removed: the machine, its
/// hydraulics, sensors and initial pose stay.
pub fn open_loop_scene(source: &SceneSource, sets: &[String]) -> Result<(Scene, MachineModel)> {
    let (scene, model) = scene::load(source, sets)?;
    let scene = scene.patched(&model, |s| {
        s.control = None;
        s.path = None;
        s.drive = None;
        s.wire = None;
        s.inputs.clear();
    })?;
    Ok((scene, model))
}

/// One open-loop run of an [`open_loop_scene`]'s machine for `duration_s`: `joint`'s valve gets
/// `signals`, every other valve stays closed. Errors are prefixed with `context`.
pub fn open_loop_recording(
    scene: &Scene,
    model: &MachineModel,
    joint: &str,
    signals: Vec<Signal>,
    duration_s: f64,
    context: &str,
) -> Result<Recording> {
    let mut scene = scene.clone();
    scene.duration_s = duration_s;
    scene.inputs.insert(joint.to_string(), signals);
    let mut sim = Sim::new(&scene, model.clone())?;
    let mut rec = Recording::default();
    sim.run(&mut rec).map_err(|e| match e {
        Error::Numerical { t_s, msg } => Error::Numerical {
            t_s,
            msg: format!("{context}: {msg}"),
        },
        other => Error::Experiment {
            name: context.to_string(),
            msg: other.to_string(),
        },
    })?;
    Ok(rec)
}

/// [`open_loop_scene`] for an experiment through the valves (`command` names it in errors):
/// refused with the hydraulics off or without an actuated joint; returns the actuated joints.
pub fn open_loop_machine(
    source: &SceneSource,
    sets: &[String],
    command: &str,
) -> Result<(Scene, MachineModel, Vec<String>)> {
    let (scene, model) = open_loop_scene(source, sets)?;
    scene.require_hydraulics(source, command)?;
    let joints: Vec<String> = scene
        .actuators_resolved(&model)
        .into_iter()
        .map(|a| a.0)
        .collect();
    if joints.is_empty() {
        return Err(Error::experiment(
            command,
            "the machine has no actuated joint",
        ));
    }
    Ok((scene, model, joints))
}
