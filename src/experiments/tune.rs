//! `boomlab tune`: the paper's tuning procedure (Sect. III.A) on the simulated machine, per joint
//! and per feedback source.
//!
//! The experiment: the boom at the centre or a corner of the default path, the joint under test
//! closed-loop on the chosen feedback, the other joint's valve closed. After the sensors'
//! standstill calibration the reference moves the joint by 0.25 rad (toward the middle of its
//! range) in a rest-to-rest quintic of 2 s, peak 0.23 rad/s like the path's joint speeds; 0.5 s
//! later it steps by 0.05 rad and is held. **Oscillation has begun** when, at any of the five
//! poses,
//! - the true joint error still swings (peak to peak) 2.5–3.5 s after the step by more than
//!   2 mrad and by more than half of its swing 0.5–1.5 s after it (a sustained or growing
//!   oscillation: the step excites the hydraulic mode, which P control destabilises), or
//! - the valve command chatters ([`crate::numerics::chatter::chatter`] above
//!   [`CHATTER_LIMIT`]) during the move or from 0.5 s after the step on (the
//!   9–12 Hz oscillation that too much acceleration feedback starts). The move is needed: a held
//!   joint sits in its cylinder's static friction, whose steep slope damps the loop, so a hold
//!   alone passes gains that oscillate as soon as the boom moves.
//!
//! The procedure: raise Kp until oscillation begins (bisection): that limit is P control's
//! largest stable gain. Then, at 80 % of it, raise Ka until oscillation begins again — the
//! ceiling set by the noise and lag of the source's acceleration estimate — first for each
//! joint alone, then on the whole default path with both joints closed-loop (their acceleration
//! loops couple through the boom's inertia, which lowers the ceiling), and keep half of it; with
//! that Ka raise Kp to its new stability limit. Kv = 0 throughout. The preset `tuned` keeps 80 %
//! of each Kp limit; last, each controller is run on the whole path and its Kp scaled down by
//! 0.85 until that run is stable in the sense of [`path_run`].

use std::collections::BTreeMap;

use crate::control::joint::{ControlScene, ControllerKind};
use crate::control::kinematics::Boom2;
use crate::control::path::quintic;
use crate::control::presets::{GainPreset, Gains, TunedGains, TunedJoint, FEEDBACK_SOURCES};
use crate::error::{Error, Result};
use crate::estimation::EstimatorKind;
use crate::experiments::toolkit::path::{gain_map, path_run, PathConfig, CHATTER_LIMIT};
use crate::model::MachineModel;
use crate::numerics::chatter::chatter;
use crate::scene::{self, Scene, SceneSource};
use crate::sim::Sim;
use crate::telemetry::{Channel, CylinderSignal, NullSink};

/// The tuning experiment's move (rad) and its duration (s), and the step after it (rad).
const MOVE_RAD: f64 = 0.25;
const MOVE_S: f64 = 2.0;
const STEP_RAD: f64 = 0.05;

/// The poses the step experiment is run at: the default path's centre and corners (the loop's
/// stability depends on the pose through the inertia, the moment arms and the oil volumes).
pub const POSES_M: [[f64; 2]; 5] = [[2.2, 0.8], [1.8, 0.4], [2.6, 0.4], [2.6, 1.2], [1.8, 1.2]];

/// The step experiment on one joint with one feedback source, the tip at one pose, built once:
/// each gain pair is a [`Sim::reset`] and [`Sim::set_gains`], nothing is re-read.
pub struct StepRig {
    sim: Sim,
    joint: usize,
    /// +1 or −1: the move and the step go towards the middle of the joint's range.
    dir: f64,
}

impl StepRig {
    /// The rig at `pose` (m): no path, no inputs, the boom at the pose's inverse kinematics,
    /// state feedback on `joint` alone (the other valve closed), `feedback` the only estimator.
    pub fn new(
        base: &Scene,
        model: &MachineModel,
        joint: &str,
        feedback: EstimatorKind,
        pose: [f64; 2],
    ) -> Result<StepRig> {
        let j = model
            .joint_index(joint)
            .ok_or_else(|| Error::experiment("tune", format!("no joint `{joint}`")))?;
        let centre = Boom2::from_model(model, &base.output.tip_frame)
            .map_err(|e| Error::experiment("tune", e.to_string()))?
            .inverse(pose)
            .ok_or_else(|| Error::experiment("tune", format!("pose {pose:?} is out of reach")))?;
        let sc = base.patched(model, |sc| {
            // At the pose, no path: the reference is held and stepped by hand.
            sc.path = None;
            sc.inputs.clear();
            sc.duration_s = sc.estimation.bias_calibration_s + 0.1 + MOVE_S + 0.5 + 3.5;
            for (k, jt) in model.joints.iter().enumerate() {
                sc.initial.positions.insert(jt.name.clone(), centre[k]);
            }
            sc.control = Some(ControlScene {
                kind: ControllerKind::Sfc,
                gains: GainPreset::Custom,
                ..Default::default()
            });
            sc.estimation.estimators = Some(vec![feedback]);
            sc.estimation.feedback = feedback;
        })?;
        // Toward the middle of the joint's range, so the move stays clear of the end stops.
        let dir = match model.joints[j].limits {
            Some((lo, hi)) if centre[j] > 0.5 * (lo + hi) => -1.0,
            _ => 1.0,
        };
        Ok(StepRig {
            sim: Sim::new(&sc, model.clone())?,
            joint: j,
            dir,
        })
    }

    /// Whether the step experiment oscillates with gains (kp, ka) on the joint.
    pub fn oscillates(&mut self, kp: f64, ka: f64) -> Result<bool> {
        Ok(self.run(kp, ka)?.0)
    }

    /// The step experiment with gains (kp, ka): whether it oscillates, and the RMS of the valve
    /// command's rate (1/s) during the move and from 0.5 s after the step on.
    fn run(&mut self, kp: f64, ka: f64) -> Result<(bool, [f64; 2])> {
        let j = self.joint;
        self.sim.reset()?;
        self.sim.set_gains(
            j,
            Gains {
                kp,
                ka,
                ..Default::default()
            },
        )?;
        let sim = &mut self.sim;
        let rate = sim.scene().rates.control_hz;
        let dt = 1.0 / rate;
        let t_move = sim.scene().estimation.bias_calibration_s + 0.1;
        let t_step = t_move + MOVE_S + 0.5;
        let zeros = vec![0.0; sim.actuators().len()];
        let mut sink = NullSink;
        let (mut w1, mut w2) = (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        );
        let (mut u_move, mut u_hold) = (Vec::new(), Vec::new());
        let ticks = ((t_step + 3.5) / dt).round() as usize;
        let q0 = sim.q_ref()[j];
        let act = sim.actuators().iter().position(|a| a.joint == j);
        for k in 0..ticks {
            let t = k as f64 * dt;
            let tau = ((t - t_move) / MOVE_S).clamp(0.0, 1.0);
            let step = if t >= t_step { STEP_RAD } else { 0.0 };
            sim.set_reference(j, q0 + self.dir * (MOVE_RAD * quintic(tau).0 + step))?;
            if sim.tick(&zeros, &mut sink).is_err() {
                return Ok((true, [f64::INFINITY; 2])); // blew up: certainly not stable
            }
            let e = sim.q_ref()[j] - sim.q()[j];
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
            }
            if let Some(a) = act {
                if (t_move..t_step).contains(&t) {
                    u_move.extend(sim.valve_command(a));
                } else if ts >= 0.5 {
                    u_hold.extend(sim.valve_command(a));
                }
            }
        }
        let (p1, p2) = (w1.1 - w1.0, w2.1 - w2.0);
        let chatter = chatter(&u_move, rate).max(chatter(&u_hold, rate));
        let rate_rms = |u: &[f64]| rate_rms(u, rate);
        Ok((
            (p2 > 2e-3 && p2 > 0.5 * p1)
                || chatter > CHATTER_LIMIT
                || !p2.is_finite()
                || !chatter.is_finite(),
            [rate_rms(&u_move), rate_rms(&u_hold)],
        ))
    }
}

/// The RMS of a command's rate (1/s), sampled at `rate_hz`.
fn rate_rms(u: &[f64], rate_hz: f64) -> f64 {
    let n = u.len().saturating_sub(1).max(1) as f64;
    (u.windows(2)
        .map(|w| ((w[1] - w[0]) * rate_hz).powi(2))
        .sum::<f64>()
        / n)
        .sqrt()
}

/// The valve commands' rate RMS is allowed this much above the reference's (1/s) before the
/// noise criterion counts it, so that two quiet loops never fail it on rounding.
const VALVE_NOISE_FLOOR: f64 = 0.01;

/// The step rig at one pose, with the noise-driven valve-motion criterion of the paper's
/// encoder Ka limit (Sect. III.A) when it has a reference: besides oscillating, a gain pair then
/// fails when the valve command's rate RMS during the move or at the hold exceeds `ratio` times
/// that of the same loop fed the true motion (the reference rig), plus [`VALVE_NOISE_FLOOR`].
pub struct PoseRig {
    rig: StepRig,
    noise: Option<(StepRig, f64)>,
}

impl PoseRig {
    pub fn oscillates(&mut self, kp: f64, ka: f64) -> Result<bool> {
        let (osc, noise) = self.rig.run(kp, ka)?;
        let Some((reference, ratio)) = &mut self.noise else {
            return Ok(osc);
        };
        if osc {
            return Ok(true);
        }
        let (_, clean) = reference.run(kp, ka)?;
        Ok(noise
            .iter()
            .zip(clean)
            .any(|(n, c)| !(*n <= *ratio * c + VALVE_NOISE_FLOOR)))
    }
}

/// The step rigs of one joint and feedback source at every pose of [`POSES_M`], with the
/// noise criterion when `valve_noise_ratio` is set.
pub struct StepRigs(Vec<PoseRig>);

impl StepRigs {
    pub fn new(
        base: &Scene,
        model: &MachineModel,
        joint: &str,
        feedback: EstimatorKind,
    ) -> Result<StepRigs> {
        Self::with_options(base, model, joint, feedback, &TuneOptions::default())
    }

    pub fn with_options(
        base: &Scene,
        model: &MachineModel,
        joint: &str,
        feedback: EstimatorKind,
        opts: &TuneOptions,
    ) -> Result<StepRigs> {
        let rig = |fb, pose| StepRig::new(base, model, joint, fb, pose);
        POSES_M
            .iter()
            .map(|&pose| {
                Ok(PoseRig {
                    rig: rig(feedback, pose)?,
                    noise: match opts.valve_noise_ratio {
                        Some(ratio) => Some((rig(EstimatorKind::Truth, pose)?, ratio)),
                        None => None,
                    },
                })
            })
            .collect::<Result<Vec<_>>>()
            .map(StepRigs)
    }

    /// Whether the step experiment oscillates at any of the poses (the first that does ends
    /// the search).
    pub fn oscillates(&mut self, kp: f64, ka: f64) -> Result<bool> {
        for rig in &mut self.0 {
            if rig.oscillates(kp, ka)? {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// Options of [`tune_with`].
#[derive(Clone, Debug, Default)]
pub struct TuneOptions {
    /// The noise-driven valve-motion criterion ([`PoseRig`]) with this ratio; `None`: off.
    pub valve_noise_ratio: Option<f64>,
    /// Only the P stage: each joint's P stability limit and the P gains (checked on the path);
    /// the SFC fields are left at 0.
    pub p_only: bool,
}

/// The Ka step of the noise criterion's scan.
pub const NOISE_SCAN_STEP: f64 = 5e-4;

/// The last value of lo, lo + step, … (up to hi) before the first at which `stable` fails
/// (`stable(lo)` assumed).
fn scan_limit(
    lo: f64,
    hi: f64,
    step: f64,
    mut stable: impl FnMut(f64) -> Result<bool>,
) -> Result<f64> {
    let mut last = lo;
    let mut k = 1.0;
    while lo + k * step <= hi {
        let x = lo + k * step;
        if !stable(x)? {
            break;
        }
        last = x;
        k += 1.0;
    }
    Ok(last)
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
    tune_with(source, sets, &TuneOptions::default())
}

/// The base scene and machine of the tuning experiments (hydraulics on, a two-link boom for the
/// poses) and its actuated joints.
fn tuning_machine(
    source: &SceneSource,
    sets: &[String],
) -> Result<(Scene, MachineModel, Vec<String>)> {
    let (sc, model) = scene::load(source, sets)?;
    sc.require_hydraulics(source, "tune")?;
    Boom2::from_model(&model, &sc.output.tip_frame)
        .map_err(|e| Error::scene_file(&source.path, format!("tune: {e}")))?;
    let joints = sc
        .actuators_resolved(&model)
        .into_iter()
        .map(|a| a.0)
        .collect();
    Ok((sc, model, joints))
}

/// [`tune`] with options: the noise criterion applies to the step tests (the P limit, each
/// joint's Ka ceiling and the SFC Kp limits) and to the whole-path Ka scaling
/// ([`path_quiet`]).
pub fn tune_with(source: &SceneSource, sets: &[String], opts: &TuneOptions) -> Result<TunedGains> {
    if let Some(r) = opts.valve_noise_ratio {
        if !(r.is_finite() && r >= 1.0) {
            return Err(Error::Flag {
                flag: "--valve-noise-ratio".into(),
                msg: format!("must be a finite ratio of at least 1, got {r}"),
            });
        }
    }
    let (sc, model, joints) = tuning_machine(source, sets)?;
    let mut out = TunedGains::new();
    for fb in FEEDBACK_SOURCES {
        // P control, and each joint's Ka ceiling on its own (the other valve closed).
        let mut per = BTreeMap::new();
        let mut rigs = BTreeMap::new();
        for j in &joints {
            let r = rigs
                .entry(j.clone())
                .or_insert(StepRigs::with_options(&sc, &model, j, fb, opts)?);
            let p_lim = limit(0.05, 20.0, 9, |kp| Ok(!r.oscillates(kp, 0.0)?))?;
            // With the noise criterion the passing Ka need not form an interval, so the ceiling
            // is scanned up from 0 (the last Ka before the first failure), not bisected.
            let ka_single = if opts.p_only {
                0.0
            } else if opts.valve_noise_ratio.is_some() {
                scan_limit(0.0, 0.5, NOISE_SCAN_STEP, |ka| {
                    Ok(!r.oscillates(0.8 * p_lim, ka)?)
                })?
            } else {
                limit(0.0, 0.5, 9, |ka| Ok(!r.oscillates(0.8 * p_lim, ka)?))?
            };
            per.insert(
                j.clone(),
                TunedJoint {
                    p_kp: 0.8 * p_lim,
                    p_kp_limit: p_lim,
                    sfc_ka_ceiling: ka_single,
                    sfc_path_scale: 1.0,
                    ..Default::default()
                },
            );
        }
        path_check(&sc, &model, fb, ControllerKind::P, &mut per)?;
        if opts.p_only {
            out.insert(fb.name().to_string(), per);
            continue;
        }
        // The acceleration loops of the two joints couple through the boom's inertia, so with
        // both joints closed the Ka ceiling is lower than either joint's alone: it is found on
        // the whole path (Kp at the tuned P gains, which the path check has just made stable,
        // so Ka = 0 is; the joints' single-joint ceilings scaled by one factor), and half of it
        // is kept.
        // With the noise criterion the path run must also keep its valves as quiet as the same
        // gains fed the true motion (`path_quiet`), and the factor is scanned, not bisected.
        let path_ok = |c: f64| {
            let kp = gains(&per, |g| g.p_kp);
            let ka = gains(&per, |g| c * g.sfc_ka_ceiling);
            match opts.valve_noise_ratio {
                None => path_stable(&sc, &model, fb, ControllerKind::Sfc, kp, ka),
                Some(ratio) => path_quiet(&sc, &model, fb, kp, ka, ratio),
            }
        };
        let c = if opts.valve_noise_ratio.is_some() {
            scan_limit(0.0, 1.0, PATH_SCAN_STEP, path_ok)?
        } else {
            limit(0.0, 1.0, 9, path_ok)?
        };
        for (j, g) in per.iter_mut() {
            g.sfc_ka_ceiling *= c;
            g.sfc_ka = 0.5 * g.sfc_ka_ceiling;
            let ka = g.sfc_ka;
            let r = rigs.get_mut(j).expect("a rig per joint");
            g.sfc_kp_limit = limit(0.8 * g.p_kp_limit, 40.0, 9, |kp| Ok(!r.oscillates(kp, ka)?))?;
            g.sfc_kp = 0.8 * g.sfc_kp_limit;
            // The edge: the Kp the whole ceiling allows (stable at 0.8 of the P limit, where
            // the single-joint ceiling, at least this one, was found).
            let ceiling = g.sfc_ka_ceiling;
            g.sfc_kp_edge = limit(0.8 * g.p_kp_limit, 40.0, 9, |kp| {
                Ok(!r.oscillates(kp, ceiling)?)
            })?;
        }
        path_check(&sc, &model, fb, ControllerKind::Sfc, &mut per)?;
        out.insert(fb.name().to_string(), per);
    }
    Ok(out)
}

/// One round of the paper's literal procedure: the Kp raised to, and the smallest Ka that
/// stops the oscillation there.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct ProcedureRound {
    pub kp: f64,
    pub ka: f64,
}

/// The factor the literal procedure raises Kp by in each round.
pub const PROCEDURE_KP_STEP: f64 = 1.1;

/// The paper's procedure taken literally (Sect. III.A), on each joint's step tests alone (the
/// other valve closed): Kp at the P limit (round 0, Ka 0); then, round by round, Kp raised by
/// 10 % (where the loop oscillates again) and the smallest Ka that stops the oscillation there
/// (bracketed by doubling from the last Ka, or 0.002, up to 0.5, then bisected 7 times), until
/// no Ka up to 0.5 stops it (at most 40 rounds). The last round's gains are the procedure's
/// result. `only` restricts it to one feedback source and joint.
pub fn paper_procedure(
    source: &SceneSource,
    sets: &[String],
    only: Option<(EstimatorKind, &str)>,
) -> Result<BTreeMap<String, BTreeMap<String, Vec<ProcedureRound>>>> {
    let (sc, model, joints) = tuning_machine(source, sets)?;
    let mut out = BTreeMap::new();
    for fb in FEEDBACK_SOURCES {
        let mut per = BTreeMap::new();
        for j in &joints {
            if only.is_some_and(|(f, oj)| f != fb || oj != j) {
                continue;
            }
            let mut r = StepRigs::new(&sc, &model, j, fb)?;
            let mut kp = limit(0.05, 20.0, 9, |kp| Ok(!r.oscillates(kp, 0.0)?))?;
            let mut ka = 0.0;
            let mut rounds = vec![ProcedureRound { kp, ka }];
            for _ in 0..40 {
                let next = PROCEDURE_KP_STEP * kp;
                // A Ka that stops the oscillation at the raised Kp, by doubling.
                let start = if ka > 0.0 { ka } else { 0.002 };
                let mut hi = start;
                while hi <= 0.5 && r.oscillates(next, hi)? {
                    hi *= 2.0;
                }
                if hi > 0.5 {
                    break;
                }
                // The smallest such Ka, above the last one that did not (or the last round's).
                let mut lo = if hi > start { 0.5 * hi } else { ka };
                for _ in 0..7 {
                    let mid = 0.5 * (lo + hi);
                    if r.oscillates(next, mid)? {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                (kp, ka) = (next, hi);
                rounds.push(ProcedureRound { kp, ka });
            }
            per.insert(j.clone(), rounds);
        }
        if !per.is_empty() {
            out.insert(fb.name().to_string(), per);
        }
    }
    Ok(out)
}

/// One gain per joint of `per`.
fn gains(
    per: &BTreeMap<String, TunedJoint>,
    f: impl Fn(&TunedJoint) -> f64,
) -> BTreeMap<String, f64> {
    gain_map(per.iter().map(|(j, g)| (j, f(g))))
}

/// Whether the default path runs stably (see [`path_run`]) with controller `kind`, feedback
/// `feedback` and the gains `kp`, `ka`.
fn path_stable(
    base: &Scene,
    model: &MachineModel,
    feedback: EstimatorKind,
    kind: ControllerKind,
    kp: BTreeMap<String, f64>,
    ka: BTreeMap<String, f64>,
) -> Result<bool> {
    let sc = PathConfig::custom(kind, feedback, kp, ka).apply(base, model)?;
    Ok(path_run(&sc, model)?.stable)
}

/// The step of the whole-path Ka factor's scan under the noise criterion.
pub const PATH_SCAN_STEP: f64 = 1.0 / 64.0;

/// Whether the default path runs stably under SFC with `feedback` and gains (kp, ka) and, the
/// noise criterion on the whole path, each valve command's rate RMS while the path moves and
/// at the rest after it stays within `ratio` times that of the same gains fed the true motion,
/// plus [`VALVE_NOISE_FLOOR`].
pub fn path_quiet(
    base: &Scene,
    model: &MachineModel,
    feedback: EstimatorKind,
    kp: BTreeMap<String, f64>,
    ka: BTreeMap<String, f64>,
    ratio: f64,
) -> Result<bool> {
    let noise = |fb: EstimatorKind| -> Result<Option<Vec<f64>>> {
        let sc = PathConfig::custom(ControllerKind::Sfc, fb, kp.clone(), ka.clone())
            .apply(base, model)?;
        let run = path_run(&sc, model)?;
        if !run.stable {
            return Ok(None);
        }
        let rate = sc.rates.control_hz;
        let t = run.rec.series(Channel::Time);
        let end = run.sim.path().map_or(f64::INFINITY, |p| p.end_s());
        let start = run.sim.path().map_or(0.0, |p| p.start_s);
        let mut out = Vec::new();
        for a in run.sim.actuators() {
            let u = run
                .rec
                .series(Channel::Cylinder(a.joint, CylinderSignal::Command));
            let part = |keep: &dyn Fn(f64) -> bool| -> Vec<f64> {
                u.iter()
                    .zip(&t)
                    .filter(|(_, &ti)| keep(ti))
                    .map(|(&ui, _)| ui)
                    .collect()
            };
            out.push(rate_rms(&part(&|ti| ti >= start && ti < end), rate));
            out.push(rate_rms(&part(&|ti| ti >= end + 0.5), rate));
        }
        Ok(Some(out))
    };
    let Some(measured) = noise(feedback)? else {
        return Ok(false);
    };
    let Some(clean) = noise(EstimatorKind::Truth)? else {
        return Ok(true); // the reference itself is unstable: the oscillation test decides
    };
    Ok(measured
        .iter()
        .zip(&clean)
        .all(|(n, c)| *n <= ratio * c + VALVE_NOISE_FLOOR))
}

/// The whole default path with both joints closed-loop (the two hydraulic modes couple them):
/// scales the controller's Kp down by 0.85 until the path runs stably (at most 12 times); Ka,
/// already set on the path, is kept.
fn path_check(
    base: &Scene,
    model: &MachineModel,
    feedback: EstimatorKind,
    kind: ControllerKind,
    per: &mut BTreeMap<String, TunedJoint>,
) -> Result<()> {
    let p = kind == ControllerKind::P;
    for _ in 0..12 {
        let (kp, ka) = if p {
            (gains(per, |g| g.p_kp), gains(per, |_| 0.0))
        } else {
            (gains(per, |g| g.sfc_kp), gains(per, |g| g.sfc_ka))
        };
        if path_stable(base, model, feedback, kind, kp, ka)? {
            break;
        }
        for g in per.values_mut() {
            if p {
                g.p_kp *= 0.85;
            } else {
                g.sfc_kp *= 0.85;
                g.sfc_path_scale *= 0.85;
            }
        }
    }
    Ok(())
}

/// The paper's gains beside a tuned row (Table II, Sect. III.A).
pub fn paper_gains_text(joint: &str, feedback: &str) -> &'static str {
    match (joint, feedback) {
        ("lift", "encoder") => "P 5.75; SFC Kp 15, Ka 0.025",
        ("lift", _) => "P 5.75; SFC Kp 15, Ka 0.05",
        ("tilt", "encoder") => "P 5.75; SFC Kp 10, Ka 0.011",
        _ => "P 5.75; SFC Kp 10, Ka 0.02",
    }
}

/// Refuses a preset path whose folder does not exist (before the tuning runs).
pub fn check_preset_path(path: &std::path::Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(Error::Flag {
                flag: format!("--write {}", path.display()),
                msg: format!("no folder {}", dir.display()),
            });
        }
    }
    Ok(())
}

/// Writes the `tuned` preset file (`scenes/presets/tuned_gains.toml`; rebuild to embed it).
pub fn write_preset(path: &std::path::Path, t: &TunedGains) -> Result<()> {
    let text = format!(
        "# The `tuned` gain preset, written by `boomlab tune --write` (the paper's procedure, Sect. III.A,\n# on the simulated machine): per feedback source and joint. p_kp and sfc_kp keep 80 % of the\n# stability limits found (sfc_kp times the whole-path check's scale), sfc_ka half of the Ka\n# ceiling found on the whole path with both joints closed; sfc_kp_edge is the Kp limit with the\n# whole ceiling (the `edge` preset: p_kp_limit, and sfc_kp_edge with sfc_ka_ceiling).\n{}",
        toml::to_string(t).expect("toml")
    );
    std::fs::write(path, text).map_err(|e| Error::io(path, e))
}
