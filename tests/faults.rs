//! Rule: every fault kind on the default path scene (SFC, MEMS fed back) lets the run finish,
//! is flagged by the health monitor within the bound its detector gives (stated per case),
//! and with the default fallback (the encoder fed back once the MEMS estimate is flagged) keeps
//! e_c within the bound stated per case; the health columns say what was flagged; a scene
//! without faults is unchanged (no health columns) and bad fault entries are refused naming
//! the field.

mod common;

use boomlab::scene::faults::{FaultKind, FaultScene};
use boomlab::sensors::Axis;
use boomlab::sim::Sim;
use boomlab::telemetry::{Channel, Recording, RunStats, StatsPlan, Summary};

const SCENE: &str = "hiab_path_sfc_mems.toml";
/// Faults start here: mid-path, the boom moving.
const START_S: f64 = 5.0;

fn fault(kind: FaultKind, target: Option<&str>) -> FaultScene {
    FaultScene {
        kind,
        target: target.map(String::from),
        start_s: START_S,
        duration_s: Some(3.0),
        probability: None,
        axis: None,
        value: None,
        recovery_s: None,
    }
}

/// Runs the default path with `faults` (and `sets`); the recording and its summary.
fn run(faults: Vec<FaultScene>, sets: &[&str]) -> (Recording, Summary) {
    let (scene, model) = common::load(SCENE, sets);
    let scene = scene
        .patched(&model, |s| s.faults = faults.clone())
        .unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Sim::new(&scene, model).expect("sim builds");
    let mut rec = Recording::default();
    let result = sim.run(&mut rec);
    assert!(result.is_ok(), "{:?}", result.err().map(|e| e.to_string()));
    let summary = boomlab::experiments::toolkit::outputs::summarize(&sim, &rec, &result, 0.0);
    (rec, summary)
}

/// The largest e_c of the fault-free run, seed 1 (m).
fn nominal_e_c_max() -> f64 {
    let (rec, _) = run(Vec::new(), &[]);
    RunStats::of(StatsPlan::default(), &rec).e_c().0.unwrap()
}

/// Checks one fault's report: flagged by `by` within `delay_s` of its start, e_c while it
/// acted within `e_c_max` (m). Prints what it measured.
fn check(name: &str, f: FaultScene, by: &str, delay_s: f64, e_c_max: f64) -> Recording {
    let (rec, s) = run(vec![f], &[]);
    let r = &s.faults[0];
    let e = r.e_c_max_m.unwrap();
    println!(
        "{name}: flagged at {:?} by {:?} (delay {:?} s), e_c max while acting {e:.4} m, run {:.4} m",
        r.flagged_at_s,
        r.flagged_by,
        r.detection_delay_s,
        s.e_c_max_m.unwrap()
    );
    let d = r
        .detection_delay_s
        .unwrap_or_else(|| panic!("{name}: never flagged"));
    assert!(d <= delay_s, "{name}: flagged after {d} s > {delay_s} s");
    let flag = r.flagged_by.as_deref().unwrap();
    assert!(
        flag.contains(by),
        "{name}: flagged by `{flag}`, want `{by}`"
    );
    assert!(e <= e_c_max, "{name}: e_c {e} m > {e_c_max} m");
    rec
}

#[test]
fn lost_frames_are_flagged_by_their_age_and_the_encoder_takes_over() {
    // A burst (every frame of link1_p lost for 3 s): flagged once the data is older than
    // max_age_s (10 ms) at the next tick, 12 ms; the encoder fed back from then on keeps e_c
    // within 1.5 × the fault-free run's largest.
    let nominal = nominal_e_c_max();
    let rec = check(
        "burst",
        FaultScene {
            probability: Some(1.0),
            ..fault(FaultKind::FrameLoss, Some("link1_p"))
        },
        "mems: data",
        0.012 + 1e-9,
        1.5 * nominal,
    );
    // The health and fallback columns say so: healthy before, flagged after, fallback latched.
    let col = |ch| rec.series(ch);
    let t = col(Channel::Time);
    let health = col(Channel::Health(boomlab::estimation::EstimatorKind::Mems));
    let fallback = col(Channel::Fallback);
    let age = col(Channel::DataAge(boomlab::estimation::EstimatorKind::Mems));
    let at = |time: f64| t.iter().position(|&x| x >= time).unwrap();
    assert_eq!(health[at(4.9)], 1.0);
    assert_eq!(health[at(5.5)], 0.0);
    assert!((age[at(5.5)] - 0.5).abs() < 0.003, "age {}", age[at(5.5)]);
    assert_eq!(fallback[at(4.9)], 0.0);
    assert_eq!(fallback[at(13.0)], 1.0);
    // Random losses (each frame of link2_p with p = 0.5): flagged at the first run of 6
    // losses in a row (p⁶ ≈ 1.6 % per frame: within 1 s but for a chance of 1e-7).
    check(
        "random loss",
        FaultScene {
            probability: Some(0.5),
            ..fault(FaultKind::FrameLoss, Some("link2_p"))
        },
        "mems: data",
        1.0,
        1.5 * nominal,
    );
}

#[test]
fn a_frozen_chip_is_flagged_after_its_repeats() {
    // Bit-identical frames on every axis for 25 samples (50 ms at 500 Hz).
    let nominal = nominal_e_c_max();
    check(
        "frozen",
        fault(FaultKind::Frozen, Some("link2_p")),
        "frozen",
        0.052,
        1.5 * nominal,
    );
}

#[test]
fn wrong_axes_are_flagged_by_the_encoder_check() {
    // One axis stuck, biased or scaled: the MEMS angle leaves the encoder's by 0.02 rad for
    // 50 ms; how soon depends on how fast the complementary filter (τ = 2 s) follows the
    // wrong inclination: within 1 s for each case here.
    let nominal = nominal_e_c_max();
    for (name, kind, axis, value) in [
        ("stuck az", FaultKind::StuckAxis, Axis::Az, 0.0),
        ("bias az", FaultKind::BiasStep, Axis::Az, 2.0),
        ("scale gx", FaultKind::ScaleFactor, Axis::Gx, 3.0),
    ] {
        check(
            name,
            FaultScene {
                axis: Some(axis),
                value: Some(value),
                ..fault(kind, Some("link1_p"))
            },
            "disagrees",
            1.0,
            1.5 * nominal,
        );
    }
}

#[test]
fn lost_encoder_counts_are_flagged_and_the_mems_loop_goes_on() {
    // The encoder is not fed back here: its estimator is flagged by age (12 ms) and the MEMS
    // loop tracks as without the fault (e_c within 2 % of the fault-free run's largest).
    let nominal = nominal_e_c_max();
    check(
        "encoder loss",
        FaultScene {
            probability: Some(1.0),
            ..fault(FaultKind::EncoderLoss, Some("lift"))
        },
        "encoder: data",
        0.012 + 1e-9,
        1.02 * nominal,
    );
}

#[test]
fn hydraulic_faults_raise_the_tracking_alarm() {
    // The sensors are fine, so no estimator is flagged; a fed-back angle off its reference by
    // 0.1 rad for 0.2 s raises the tracking alarm. The run still finishes; e_c is bounded by
    // the machine's reach (the end stops hold a runaway joint).
    for (name, kind, target, value) in [
        ("supply drop", FaultKind::SupplyDrop, None, Some(0.1)),
        ("seal leak", FaultKind::SealLeak, Some("lift"), Some(2e-10)),
    ] {
        check(
            name,
            FaultScene {
                value,
                ..fault(kind, target)
            },
            "tracking",
            2.0,
            4.0,
        );
    }
}

#[test]
fn a_stuck_spool_raises_the_valve_alarm() {
    // The lift spool stuck mid-path (at 0.033 of full opening): its command moves away, and
    // the valve alarm rises once it is 0.05 off for 50 ms (within 1 s here); the path
    // finishes with e_c within 2 × the fault-free run's largest.
    let nominal = nominal_e_c_max();
    check(
        "stuck spool",
        fault(FaultKind::SpoolStuck, Some("lift")),
        "valve lift",
        1.0,
        2.0 * nominal,
    );
}

#[test]
fn a_slow_spool_and_a_supply_that_recovers_finish_the_path() {
    // A spool at a tenth of its bandwidth (10 Hz) and a supply at half pressure recovering
    // over 1 s: the loop still tracks, so nothing need be flagged; e_c within 3 × the
    // fault-free run's largest.
    let nominal = nominal_e_c_max();
    let (_, s) = run(
        vec![
            FaultScene {
                value: Some(0.1),
                ..fault(FaultKind::SpoolSlow, Some("tilt"))
            },
            FaultScene {
                value: Some(0.5),
                recovery_s: Some(1.0),
                ..fault(FaultKind::SupplyDrop, None)
            },
        ],
        &[],
    );
    for r in &s.faults {
        println!("{}: {:?}, e_c {:?}", r.kind, r.flagged_by, r.e_c_max_m);
        assert!(r.e_c_max_m.unwrap() <= 3.0 * nominal, "{r:?}");
    }
}

#[test]
fn a_scene_without_faults_has_no_health_columns_and_bad_entries_are_named() {
    let (rec, s) = run(Vec::new(), &[]);
    assert!(rec.columns.iter().all(|c| !c.starts_with("health_")));
    assert!(s.faults.is_empty());
    let (scene, model) = common::load(SCENE, &[]);
    let bad = |f: FaultScene, field: &str| {
        let e = scene
            .patched(&model, |s| s.faults = vec![f.clone()])
            .err()
            .unwrap_or_else(|| panic!("{f:?} accepted"))
            .to_string();
        assert!(e.contains(field), "{e}");
    };
    bad(
        fault(FaultKind::Frozen, Some("no_such_chip")),
        "faults.0.target",
    );
    bad(
        fault(FaultKind::StuckAxis, Some("link1_p")),
        "faults.0.axis",
    );
    bad(
        FaultScene {
            axis: Some(Axis::Ax),
            value: Some(0.0),
            ..fault(FaultKind::StuckAxis, Some("link1_p1"))
        },
        "faults.0.axis",
    );
    bad(
        FaultScene {
            probability: Some(1.5),
            ..fault(FaultKind::FrameLoss, Some("link1_p"))
        },
        "faults.0.probability",
    );
    bad(fault(FaultKind::SupplyDrop, None), "faults.0.value");
    bad(
        fault(FaultKind::SpoolStuck, Some("payload")),
        "faults.0.target",
    );
    bad(
        FaultScene {
            start_s: -1.0,
            ..fault(FaultKind::Frozen, Some("link1_p"))
        },
        "faults.0.start_s",
    );
}

#[test]
fn the_hold_fallback_closes_every_valve_once_the_fed_back_estimate_is_flagged() {
    // Rule: with `estimation.fallback = "hold"`, from the tick the MEMS estimate is flagged (a
    // burst of lost frames on link1_p at 5 s, flagged at 5.010 s) every valve command is 0 to
    // the end of the run, which still finishes; before it the loop commands as usual.
    let burst = FaultScene {
        probability: Some(1.0),
        ..fault(FaultKind::FrameLoss, Some("link1_p"))
    };
    let (rec, s) = run(vec![burst], &["estimation.fallback=\"hold\""]);
    let flagged = s.faults[0].flagged_at_s.expect("flagged");
    assert!((flagged - 5.01).abs() < 1e-9, "{flagged}");
    let t = rec.series(Channel::Time);
    let fallback = rec.series(Channel::Fallback);
    for joint in ["lift_u", "tilt_u"] {
        let u = rec.column(joint);
        let moving = t
            .iter()
            .zip(&u)
            .filter(|(&ti, _)| ti > 1.0 && ti < 5.0)
            .any(|(_, &v)| v.abs() > 1e-3);
        assert!(moving, "{joint} never commanded before the fault");
        for ((&ti, &v), &f) in t.iter().zip(&u).zip(&fallback) {
            if ti > flagged + 1e-9 {
                assert_eq!(v, 0.0, "{joint} at {ti}: {v}");
                assert_eq!(f, 1.0, "fallback column at {ti}");
            }
        }
    }
}
