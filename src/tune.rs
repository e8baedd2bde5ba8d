//! `boomlab tune`: the paper's tuning procedure (Sect. III.A) on the simulated machine, per joint
//! and per feedback source.
//!
//! The experiment: the boom at the centre or a corner of the default path, the joint under test closed-loop
//! on the chosen feedback, the other joint's valve closed; after the sensors' standstill
//! calibration the reference steps by 0.05 rad and is held. **Oscillation has begun** when, in
//! the window 2.5–3.5 s after the step, the true joint error still swings (peak to peak) by more
//! than 2 mrad and by more than half of its swing 0.5–1.5 s after the step (a sustained or
//! growing oscillation), or the valve command still swings by more than 0.3 (chatter), at any
//! of the five poses.
//!
//! The procedure: raise Kp until oscillation begins (bisection): that limit is P control's
//! largest stable gain. Then, at 80 % of it, raise Ka until oscillation begins again — the
//! ceiling set by the noise and lag of the source's acceleration estimate — and keep half of it;
//! with that Ka raise Kp to its new stability limit. Kv = 0 throughout. The preset `tuned` keeps
//! 80 % of each Kp limit; last, the gains are run on the whole default path with both joints
//! closed-loop (the hydraulic modes couple the joints) and scaled down by 0.85 until that run is
//! stable.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::control::{ControlScene, ControllerKind, GainPreset};
use crate::error::{Error, Result};
use crate::estimation::EstimatorKind;
use crate::scene::{self, SceneSource};
use crate::sim::Sim;
use crate::telemetry::NullSink;

/// Step size of the tuning experiment (rad).
const STEP_RAD: f64 = 0.05;

/// Gains found for one joint and one feedback source.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TunedJoint {
    /// P control: the tuned Kp, and the stability limit found.
    pub p_kp: f64,
    pub p_kp_limit: f64,
    /// State feedback: Kp, Ka (Kv = 0), and the Ka ceiling found.
    pub sfc_kp: f64,
    pub sfc_ka: f64,
    pub sfc_ka_ceiling: f64,
    /// The SFC Kp stability limit found in the step tests with the half-ceiling Ka.
    #[serde(default)]
    pub sfc_kp_limit: f64,
    /// The factor the whole-path check scaled the SFC gains by (1 = unchanged).
    #[serde(default = "one")]
    pub sfc_path_scale: f64,
}

fn one() -> f64 {
    1.0
}

/// The preset `tuned`: by feedback source (`encoder`, `mems`), then joint.
pub type TunedGains = BTreeMap<String, BTreeMap<String, TunedJoint>>;

/// The poses the step experiment is run at: the default path's centre and corners (the loop's
/// stability depends on the pose through the inertia, the moment arms and the oil volumes).
pub const POSES_M: [[f64; 2]; 5] = [[2.2, 0.8], [1.8, 0.4], [2.6, 0.4], [2.6, 1.2], [1.8, 1.2]];

/// Whether the step experiment oscillates at any of [`POSES_M`].
pub fn oscillates(
    source: &SceneSource,
    sets: &[String],
    joint: &str,
    feedback: EstimatorKind,
    kp: f64,
    ka: f64,
) -> Result<bool> {
    for pose in POSES_M {
        if oscillates_at(source, sets, joint, feedback, kp, ka, pose)? {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Whether the step experiment oscillates with gains (kp, ka) on `joint` with `feedback`, the tip
/// at `pose` (m).
#[allow(clippy::too_many_arguments)]
pub fn oscillates_at(
    source: &SceneSource,
    sets: &[String],
    joint: &str,
    feedback: EstimatorKind,
    kp: f64,
    ka: f64,
    pose: [f64; 2],
) -> Result<bool> {
    let (mut sc, model) = scene::load(source, sets)?;
    let j = model
        .joint_index(joint)
        .ok_or_else(|| Error::Input(format!("tune: no joint `{joint}`")))?;
    // At the pose, no path: the reference is held and stepped by hand.
    sc.path = None;
    sc.inputs.clear();
    sc.duration_s = 4.0;
    let centre = crate::control::kinematics::Boom2::from_model(&model, &sc.output.tip_frame)
        .map_err(Error::Input)?
        .inverse(pose)
        .ok_or_else(|| Error::Input(format!("tune: pose {pose:?} is out of reach")))?;
    for (k, jt) in model.joints.iter().enumerate() {
        sc.initial.positions.insert(jt.name.clone(), centre[k]);
    }
    let mut c = ControlScene {
        kind: ControllerKind::Sfc,
        gains: GainPreset::Custom,
        ..Default::default()
    };
    c.kp.insert(joint.to_string(), kp);
    c.ka.insert(joint.to_string(), ka);
    sc.control = Some(c);
    sc.estimation.estimators = Some(vec![feedback]);
    sc.estimation.feedback = feedback;
    let mut sim = Sim::new(&sc, model)?;
    let dt = 1.0 / sc.rates.control_hz;
    let t_step = sc.estimation.bias_calibration_s + 0.1;
    let zeros = vec![0.0; sim.actuators.len()];
    let mut sink = NullSink;
    let (mut w1, mut w2) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (f64::INFINITY, f64::NEG_INFINITY),
    );
    let mut u2 = (f64::INFINITY, f64::NEG_INFINITY);
    let ticks = (sc.duration_s / dt).round() as usize;
    let q0 = sim.q_ref[j];
    let act = sim.actuators.iter().position(|a| a.joint == j);
    for k in 0..ticks {
        let t = k as f64 * dt;
        sim.q_ref[j] = if t >= t_step { q0 + STEP_RAD } else { q0 };
        if sim.tick(&zeros, &mut sink).is_err() {
            return Ok(true); // blew up: certainly not stable
        }
        let e = sim.q_ref[j] - sim.q[j];
        let ts = t - t_step;
        let widen = |w: &mut (f64, f64), v: f64| {
            w.0 = w.0.min(v);
            w.1 = w.1.max(v);
        };
        if (0.5..1.5).contains(&ts) {
            widen(&mut w1, e);
        }
        if (2.5..3.5).contains(&ts) {
            widen(&mut w2, e);
            if let Some(a) = act {
                widen(&mut u2, sim.actuators[a].u);
            }
        }
    }
    let (p1, p2, pu) = (w1.1 - w1.0, w2.1 - w2.0, u2.1 - u2.0);
    Ok((p2 > 2e-3 && p2 > 0.5 * p1) || pu > 0.3 || !p2.is_finite())
}

/// The largest value in [lo, hi] at which `stable` holds, by bisection (`stable(lo)` assumed).
fn limit(
    mut lo: f64,
    mut hi: f64,
    iters: usize,
    mut stable: impl FnMut(f64) -> Result<bool>,
) -> Result<f64> {
    if stable(hi)? {
        return Ok(hi);
    }
    for _ in 0..iters {
        let mid = 0.5 * (lo + hi);
        if stable(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// Runs the procedure for every actuated joint and both feedback sources.
pub fn tune(source: &SceneSource, sets: &[String]) -> Result<TunedGains> {
    let (sc, model) = scene::load(source, sets)?;
    let joints: Vec<String> = sc
        .actuators_resolved(&model)
        .into_iter()
        .map(|a| a.0)
        .collect();
    let mut out = TunedGains::new();
    for (name, fb) in [
        ("encoder", EstimatorKind::Encoder),
        ("mems", EstimatorKind::Mems),
    ] {
        let mut per = BTreeMap::new();
        for j in &joints {
            let p_lim = limit(0.05, 20.0, 9, |kp| {
                Ok(!oscillates(source, sets, j, fb, kp, 0.0)?)
            })?;
            let kp0 = 0.8 * p_lim;
            let ka_ceiling = limit(0.0, 0.5, 9, |ka| {
                Ok(!oscillates(source, sets, j, fb, kp0, ka)?)
            })?;
            let ka = 0.5 * ka_ceiling;
            let sfc_lim = limit(kp0, 40.0, 9, |kp| {
                Ok(!oscillates(source, sets, j, fb, kp, ka)?)
            })?;
            per.insert(
                j.clone(),
                TunedJoint {
                    p_kp: 0.8 * p_lim,
                    p_kp_limit: p_lim,
                    sfc_kp: 0.8 * sfc_lim,
                    sfc_ka: ka,
                    sfc_ka_ceiling: ka_ceiling,
                    sfc_kp_limit: sfc_lim,
                    sfc_path_scale: 1.0,
                },
            );
        }
        path_check(source, sets, name, &mut per)?;
        out.insert(name.to_string(), per);
    }
    Ok(out)
}

/// The whole default path with both joints closed-loop (the two hydraulic modes couple them):
/// scales a controller's gains down by 0.85 until the path runs stably (at most 12 times).
fn path_check(
    source: &SceneSource,
    sets: &[String],
    feedback: &str,
    per: &mut BTreeMap<String, TunedJoint>,
) -> Result<()> {
    for kind in ["p", "sfc"] {
        for _ in 0..12 {
            let table = |f: &dyn Fn(&TunedJoint) -> f64| {
                let parts: Vec<String> =
                    per.iter().map(|(j, g)| format!("{j} = {}", f(g))).collect();
                format!("{{{}}}", parts.join(", "))
            };
            let (kp, ka) = if kind == "p" {
                (table(&|g| g.p_kp), table(&|_| 0.0))
            } else {
                (table(&|g| g.sfc_kp), table(&|g| g.sfc_ka))
            };
            let mut path_sets = sets.to_vec();
            path_sets.extend([
                format!("control.kind=\"{kind}\""),
                "control.gains=\"custom\"".to_string(),
                format!("control.kp={kp}"),
                format!("control.ka={ka}"),
                format!("estimation.feedback=\"{feedback}\""),
                format!("estimation.estimators=[\"{feedback}\"]"),
            ]);
            if crate::compare::path_run(source, &path_sets)?.2 {
                break;
            }
            for g in per.values_mut() {
                if kind == "p" {
                    g.p_kp *= 0.85;
                } else {
                    g.sfc_kp *= 0.85;
                    g.sfc_ka *= 0.85;
                    g.sfc_path_scale *= 0.85;
                }
            }
        }
    }
    Ok(())
}
