//! The HIAB paper's claims on one machine (issue 17, first part): whether the machine is
//! admissible (its identified Table I within the paper's tolerances) and, if it is, the claims
//! measured with that machine's own tuning, with margins and at the edge.
//!
//! - Admissible: for every joint, ω_n within ±10 % of Table I, δ_n in [0.03, 0.08], K_qa within
//!   ±15 % (`identify` on the built-in valve-step scene with the machine's overrides).
//! - C1: SFC cuts max e_c against P by ≥ 50 %, for each feedback source.
//! - C2: MEMS and encoder give max e_c within 25 % of each other, for P and for SFC.
//! - C3: the tuned Ka with MEMS is ≥ 1.5× the encoder's (each joint).
//! - C4: the fed-back MEMS α (after GMA and dead zone) is cleaner than the encoder's on the path
//!   (its residual after the lag is taken out is smaller, the lag reported beside it), and the
//!   MEMS SFC valve command is calmer (smaller command-rate RMS).
//! - P: the largest stable P gain reaches the paper's 5.75 on every joint.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::control::joint::ControllerKind;
use crate::control::joint_model::{JointFigures, PAPER_TABLE_I};
use crate::control::presets::TunedGains;
use crate::error::Result;
use crate::estimation::EstimatorKind;
use crate::experiments::toolkit::outputs::summarize;
use crate::experiments::toolkit::path::{gain_map, path_run, u_rate_rms, PathConfig};
use crate::experiments::toolkit::table_i;
use crate::experiments::tune;
use crate::scene::{self, SceneSource};

/// Table I's tolerances for an admissible machine.
pub const OMEGA_TOL: f64 = 0.10;
pub const DELTA_RANGE: (f64, f64) = (0.03, 0.08);
pub const K_QA_TOL: f64 = 0.15;

/// The paper's P gain (Sect. III.A).
pub const PAPER_P_KP: f64 = 5.75;

/// A machine's Table I and whether it is admissible, with the reasons if not.
#[derive(Clone, Debug, Serialize)]
pub struct Admissibility {
    pub table_i: BTreeMap<String, JointFigures>,
    pub admissible: bool,
    pub reasons: Vec<String>,
}

/// Checks identified figures against Table I's tolerances (a NaN figure fails: the tests are
/// written as "not within", which NaN is).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn admissible(table_i: &BTreeMap<String, JointFigures>) -> (bool, Vec<String>) {
    let mut reasons = Vec::new();
    for (joint, w, _, k) in PAPER_TABLE_I {
        let Some(f) = table_i.get(joint) else {
            reasons.push(format!("{joint}: not identified"));
            continue;
        };
        // A figure more than `tol` (relative) from Table I's `want`, as a reason.
        let off = |name: &str, got: f64, want: f64, tol: f64, decimals: usize| {
            let d = got / want - 1.0;
            (!(d.abs() <= tol)).then(|| {
                format!(
                    "{joint}: {name} {got:.decimals$} rad/s is {:+.0} % from Table I's {want}",
                    100.0 * d
                )
            })
        };
        reasons.extend(off("omega_n", f.omega_n_rad_s, w, OMEGA_TOL, 2));
        if !(DELTA_RANGE.0..=DELTA_RANGE.1).contains(&f.delta_n) {
            reasons.push(format!(
                "{joint}: delta_n {:.3} is outside [{}, {}]",
                f.delta_n, DELTA_RANGE.0, DELTA_RANGE.1
            ));
        }
        reasons.extend(off("K_qa", f.k_qa_rad_s, k, K_QA_TOL, 3));
    }
    (reasons.is_empty(), reasons)
}

/// Identifies the machine that `sets` make of the built-in valve-step scene and checks it.
pub fn admissibility(sets: &[String]) -> Result<Admissibility> {
    let src = SceneSource::builtin("hiab_valve_steps.toml").expect("built in");
    let ids = table_i::identify(&src, sets, &Default::default())?;
    let table_i: BTreeMap<String, JointFigures> =
        ids.into_iter().map(|(j, id)| (j, id.figures)).collect();
    let (ok, reasons) = admissible(&table_i);
    Ok(Admissibility {
        table_i,
        admissible: ok,
        reasons,
    })
}

/// One path run of a claims evaluation.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimRun {
    pub e_c_max_m: f64,
    pub e_c_rms_m: f64,
    pub stable: bool,
    /// RMS of the valve-command rate over the actuated joints (1/s).
    pub u_rate_rms: f64,
    /// Per joint: the fed-back α's RMS error, its lag and its residual once the lag is out.
    pub alpha: BTreeMap<String, AlphaQuality>,
}

#[derive(Clone, Debug, Serialize)]
pub struct AlphaQuality {
    pub err_rms_rad_s2: f64,
    pub lag_s: f64,
    pub residual_rms_rad_s2: f64,
}

/// The claims' figures for one set of gains (the tuning's margins, or its edge).
#[derive(Clone, Debug, Serialize)]
pub struct ClaimFigures {
    /// `p_encoder`, `p_mems`, `sfc_encoder`, `sfc_mems`.
    pub runs: BTreeMap<String, ClaimRun>,
    /// 1 − max e_c(SFC) / max e_c(P), per feedback source (C1 holds at ≥ 0.5).
    pub c1_sfc_cut_encoder: f64,
    pub c1_sfc_cut_mems: f64,
    /// max e_c(MEMS) / max e_c(encoder) − 1, for P and SFC (C2 holds within ±0.25).
    pub c2_mems_vs_encoder_p: f64,
    pub c2_mems_vs_encoder_sfc: f64,
    /// The smallest over joints of Ka(MEMS) / Ka(encoder) (C3 holds at ≥ 1.5).
    pub c3_ka_ratio: f64,
    /// The largest over joints of the MEMS α residual over the encoder's (C4 wants < 1), and
    /// the MEMS SFC command-rate RMS over the encoder's (C4 wants < 1).
    pub c4_alpha_residual_ratio: f64,
    pub c4_u_rate_ratio: f64,
    pub holds: BTreeMap<String, bool>,
}

/// A machine's claims: its admissibility and, when admissible, its tuning and the claims with
/// margins and at the edge.
#[derive(Clone, Debug, Serialize)]
pub struct ClaimsResult {
    #[serde(flatten)]
    pub machine: Admissibility,
    /// The smallest over joints and feedback sources of the P stability limit (P holds at
    /// ≥ 5.75).
    pub p_kp_limit_min: Option<f64>,
    pub p_reaches_paper: Option<bool>,
    pub tuned: Option<TunedGains>,
    pub margins: Option<ClaimFigures>,
    pub edge: Option<ClaimFigures>,
}

/// The four path runs with the gains `pick` takes from the tuning, and the claims on them.
fn figures(sets: &[String], seed: u64, tuned: &TunedGains, edge: bool) -> Result<ClaimFigures> {
    let src = SceneSource::builtin("hiab_path_p_encoder.toml").expect("built in");
    let (base, model) = scene::load(&src, sets)?;
    let base = base.patched(&model, |s| s.seed = seed)?;
    let mut runs = BTreeMap::new();
    for controller in [ControllerKind::P, ControllerKind::Sfc] {
        for fb in [EstimatorKind::Encoder, EstimatorKind::Mems] {
            let g = &tuned[fb.name()];
            let (kp, ka) = match (controller, edge) {
                (ControllerKind::Sfc, false) => (
                    gain_map(g.iter().map(|(j, t)| (j, t.sfc_kp))),
                    gain_map(g.iter().map(|(j, t)| (j, t.sfc_ka))),
                ),
                (ControllerKind::Sfc, true) => (
                    gain_map(g.iter().map(|(j, t)| (j, t.sfc_kp_edge))),
                    gain_map(g.iter().map(|(j, t)| (j, t.sfc_ka_ceiling))),
                ),
                (_, false) => (
                    gain_map(g.iter().map(|(j, t)| (j, t.p_kp))),
                    BTreeMap::new(),
                ),
                (_, true) => (
                    gain_map(g.iter().map(|(j, t)| (j, t.p_kp_limit))),
                    BTreeMap::new(),
                ),
            };
            let cfg = PathConfig::custom(controller, fb, kp, ka);
            let run = path_run(&cfg.apply(&base, &model)?, &model)?;
            let summary = summarize(&run.sim, &run.rec, &run.result, run.wall_s);
            let alpha = summary
                .joints
                .iter()
                .filter_map(|(j, js)| {
                    js.estimates.get("feedback").map(|e| {
                        (
                            j.clone(),
                            AlphaQuality {
                                err_rms_rad_s2: e.qdd_err_rms_rad_s2,
                                lag_s: e.qdd_lag_s,
                                residual_rms_rad_s2: e.qdd_residual_rms_rad_s2,
                            },
                        )
                    })
                })
                .collect();
            let cname = if controller == ControllerKind::P {
                "p"
            } else {
                "sfc"
            };
            runs.insert(
                format!("{cname}_{}", fb.name()),
                ClaimRun {
                    e_c_max_m: summary.e_c_max_m.unwrap_or(f64::NAN),
                    e_c_rms_m: summary.e_c_rms_m.unwrap_or(f64::NAN),
                    stable: run.stable,
                    u_rate_rms: u_rate_rms(&run.sim, &run.rec),
                    alpha,
                },
            );
        }
    }
    let e = |k: &str| runs[k].e_c_max_m;
    let c1e = 1.0 - e("sfc_encoder") / e("p_encoder");
    let c1m = 1.0 - e("sfc_mems") / e("p_mems");
    let c2p = e("p_mems") / e("p_encoder") - 1.0;
    let c2s = e("sfc_mems") / e("sfc_encoder") - 1.0;
    let ka = |fb: &str, j: &str| {
        let t = &tuned[fb][j];
        if edge {
            t.sfc_ka_ceiling
        } else {
            t.sfc_ka
        }
    };
    let joints: Vec<&String> = tuned["encoder"].keys().collect();
    let c3 = joints
        .iter()
        .map(|j| ka("mems", j) / ka("encoder", j))
        .fold(f64::INFINITY, f64::min);
    let residual = |k: &str, j: &str| {
        runs[k]
            .alpha
            .get(j)
            .map_or(f64::NAN, |a| a.residual_rms_rad_s2)
    };
    let c4a = joints
        .iter()
        .map(|j| residual("sfc_mems", j) / residual("sfc_encoder", j))
        .fold(f64::NEG_INFINITY, f64::max);
    let c4u = runs["sfc_mems"].u_rate_rms / runs["sfc_encoder"].u_rate_rms;
    let stable = runs.values().all(|r| r.stable);
    let holds = BTreeMap::from([
        ("all_stable".to_string(), stable),
        ("c1".to_string(), stable && c1e >= 0.5 && c1m >= 0.5),
        (
            "c2".to_string(),
            stable && c2p.abs() <= 0.25 && c2s.abs() <= 0.25,
        ),
        ("c3".to_string(), c3 >= 1.5),
        ("c4".to_string(), stable && c4a < 1.0 && c4u < 1.0),
    ]);
    Ok(ClaimFigures {
        runs,
        c1_sfc_cut_encoder: c1e,
        c1_sfc_cut_mems: c1m,
        c2_mems_vs_encoder_p: c2p,
        c2_mems_vs_encoder_sfc: c2s,
        c3_ka_ratio: c3,
        c4_alpha_residual_ratio: c4a,
        c4_u_rate_ratio: c4u,
        holds,
    })
}

/// The claims on the machine that `sets` make of the built-in scenes, with `seed` for the
/// path runs' noise. An inadmissible machine is identified only (its claims are not measured).
pub fn evaluate(sets: &[String], seed: u64) -> Result<ClaimsResult> {
    let machine = admissibility(sets)?;
    if !machine.admissible {
        return Ok(ClaimsResult {
            machine,
            p_kp_limit_min: None,
            p_reaches_paper: None,
            tuned: None,
            margins: None,
            edge: None,
        });
    }
    let src = SceneSource::builtin("hiab_path_p_encoder.toml").expect("built in");
    let mut tsets = sets.to_vec();
    tsets.push(format!("seed={seed}"));
    let tuned = tune::tune(&src, &tsets)?;
    let p_min = tuned
        .values()
        .flat_map(|m| m.values().map(|t| t.p_kp_limit))
        .fold(f64::INFINITY, f64::min);
    let margins = figures(sets, seed, &tuned, false)?;
    let edge = figures(sets, seed, &tuned, true)?;
    Ok(ClaimsResult {
        machine,
        p_kp_limit_min: Some(p_min),
        p_reaches_paper: Some(p_min >= PAPER_P_KP),
        tuned: Some(tuned),
        margins: Some(margins),
        edge: Some(edge),
    })
}
