//! Closed-loop runs on the default path with typed gain and feedback choices (shared by
//! `compare` and `tune`).

use std::collections::BTreeMap;

use crate::control::joint::{ControlScene, ControllerKind};
use crate::control::presets::GainPreset;
use crate::error::Result;
use crate::estimation::EstimatorKind;
use crate::model::MachineModel;
use crate::numerics::chatter::chatter;
use crate::scene::Scene;
use crate::sim::Sim;
use crate::telemetry::{Channel, CylinderSignal, Quantity, Recording};

/// Valve-command chatter above which a loop counts as oscillating (a fraction of full command).
///
/// A P loop tracking the default path has 3e-4; the sensor noise that passes into a state-feedback
/// command (Ka times the acceleration noise after the GMA filter and dead zone, Kp times the
/// angle noise) stays below 1e-3; the 9–12 Hz oscillations that state feedback with too much Ka
/// starts while the boom moves give 0.03 to 0.7.
pub const CHATTER_LIMIT: f64 = 0.01;

/// One path run: the recording, the finished simulation and how it ended, and whether the loop
/// stayed stable.
pub struct PathRun {
    pub rec: Recording,
    pub sim: Sim,
    /// How `Sim::run` ended.
    pub result: Result<()>,
    pub wall_s: f64,
    /// Ran to the end without a blow-up, every valve command's [`chatter`] below
    /// [`CHATTER_LIMIT`], at rest within 0.02 rad/s in its last second, saturated less than 1 %
    /// of the time.
    pub stable: bool,
    /// Fraction of ticks with a saturated command.
    pub saturated_fraction: f64,
    /// The largest valve-command [`chatter`] of the actuated joints.
    pub chatter_max: f64,
    /// At rest within 0.02 rad/s in the last second (a slow but stable loop may not be).
    pub settled: bool,
}

/// A closed-loop configuration of a path scene: the controller, its gain preset, the one
/// estimator run and fed back, and the per-joint Kp and Ka tables (with a preset, the gains
/// they list replace the preset's).
#[derive(Clone, Debug)]
pub struct PathConfig {
    pub controller: ControllerKind,
    pub gains: GainPreset,
    pub feedback: EstimatorKind,
    pub kp: BTreeMap<String, f64>,
    pub ka: BTreeMap<String, f64>,
    /// The run's name (its summary's `scene`), if it is to change.
    pub name: Option<String>,
}

impl PathConfig {
    /// `custom` gains Kp and Ka per joint.
    pub fn custom(
        controller: ControllerKind,
        feedback: EstimatorKind,
        kp: BTreeMap<String, f64>,
        ka: BTreeMap<String, f64>,
    ) -> Self {
        PathConfig {
            controller,
            gains: GainPreset::Custom,
            feedback,
            kp,
            ka,
            name: None,
        }
    }

    /// The typed patch of a loaded scene: its control table (created if missing) gets the
    /// controller, the preset and the gains, the estimation runs and feeds back `feedback`
    /// alone; the result is checked against the machine.
    pub fn apply(&self, base: &Scene, model: &MachineModel) -> Result<Scene> {
        base.patched(model, |s| {
            if let Some(name) = &self.name {
                s.name = name.clone();
            }
            let c = s.control.get_or_insert_with(ControlScene::default);
            c.kind = self.controller;
            c.gains = self.gains;
            c.kp = self.kp.clone();
            c.ka = self.ka.clone();
            s.estimation.feedback = self.feedback;
            s.estimation.estimators = Some(vec![self.feedback]);
        })
    }
}

/// A gain per joint, by name.
pub fn gain_map<'a>(gains: impl IntoIterator<Item = (&'a String, f64)>) -> BTreeMap<String, f64> {
    gains.into_iter().map(|(j, g)| (j.clone(), g)).collect()
}

/// The stability test of a closed-loop run (see [`PathRun::stable`]).
#[derive(Clone, Copy, Debug)]
pub struct Stability {
    pub stable: bool,
    /// The largest valve-command [`chatter`] of the actuated joints.
    pub chatter_max: f64,
    /// Fraction of ticks with a saturated command (over all valves).
    pub saturated_fraction: f64,
    pub settled: bool,
}

/// [`Stability`] of a finished (or stopped) run.
pub fn stability(sim: &Sim, rec: &Recording, result: &Result<()>) -> Stability {
    let rate = sim.scene().rates.control_hz;
    let (mut sat, mut settled, mut quiet, mut chatter_max) = (0usize, true, true, 0.0f64);
    let tail = rate as usize;
    for a in sim.actuators() {
        let u = rec.series(Channel::Cylinder(a.joint, CylinderSignal::Command));
        sat += u.iter().filter(|v| v.abs() >= 0.999).count();
        let c = chatter(&u, rate);
        quiet &= c < CHATTER_LIMIT;
        chatter_max = chatter_max.max(c);
        let qd = rec.series(Channel::Joint(a.joint, Quantity::Qd));
        settled &= qd.len() > tail && qd[qd.len() - tail..].iter().all(|v| v.abs() < 0.02);
    }
    let frac = sat as f64 / (rec.rows.len().max(1) * sim.actuators().len().max(1)) as f64;
    Stability {
        stable: result.is_ok() && quiet && settled && frac < 0.01,
        chatter_max,
        saturated_fraction: frac,
        settled,
    }
}

/// RMS of the valve-command rate over the actuated joints of a run (1/s).
pub fn u_rate_rms(sim: &Sim, rec: &Recording) -> f64 {
    let dt = 1.0 / sim.scene().rates.control_hz;
    let (mut sum, mut n) = (0.0, 0usize);
    for a in sim.actuators() {
        let u = rec.series(Channel::Cylinder(a.joint, CylinderSignal::Command));
        for w in u.windows(2) {
            sum += ((w[1] - w[0]) / dt).powi(2);
            n += 1;
        }
    }
    (sum / n.max(1) as f64).sqrt()
}

/// Runs a path scene (see [`PathRun`]).
pub fn path_run(sc: &Scene, model: &MachineModel) -> Result<PathRun> {
    let mut sim = Sim::new(sc, model.clone())?;
    let mut rec = Recording::default();
    let start = std::time::Instant::now();
    let result = sim.run(&mut rec);
    let wall_s = start.elapsed().as_secs_f64();
    let st = stability(&sim, &rec, &result);
    Ok(PathRun {
        rec,
        sim,
        result,
        wall_s,
        stable: st.stable,
        saturated_fraction: st.saturated_fraction,
        chatter_max: st.chatter_max,
        settled: st.settled,
    })
}
