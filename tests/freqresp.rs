//! Rule: the open-loop frequency response (`boomlab freqresp`) agrees with the halt experiment of
//! Table I and shows the two coupled modes a two-link boom on two oil springs must have.

mod common;

use boomlab::experiments::freqresp::{freqresp, FreqRespOptions, Sweep};
use boomlab::experiments::toolkit::table_i::{identify, IdentifyOptions};
use boomlab::scene::SceneSource;
use std::f64::consts::PI;
use std::process::Command;

fn valve_steps() -> SceneSource {
    SceneSource::from_file(&common::scene_path("hiab_valve_steps.toml")).unwrap()
}

fn sweep(freqs: &[f64]) -> std::collections::BTreeMap<String, Sweep> {
    sweep_with(freqs, &[])
}

fn sweep_with(freqs: &[f64], sets: &[&str]) -> std::collections::BTreeMap<String, Sweep> {
    let opts = FreqRespOptions {
        freqs_hz: freqs.to_vec(),
        ..Default::default()
    };
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    freqresp(&valve_steps(), &sets, &opts).unwrap()
}

/// Phase difference a − b wrapped to (−180, 180] degrees.
fn dphase(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 {
        d - 360.0
    } else {
        d
    }
}

#[test]
fn the_low_frequency_response_and_the_first_resonance_are_the_halt_experiments_mode() {
    // Rule: at 1 Hz |q̇/u| is eq. (12) with the K_qa, ω_n, δ_n that `identify` finds for the same
    // input direction (within 15 %: the sweep's input is 0.1 ± 0.03 against identify's 0.25, and
    // orifice flow and friction make the gains level-dependent by about that much); the driven
    // joint's lowest resonance on a 0.2 Hz grid lies within 0.25 Hz of identify's ω_n/2π.
    let ids = identify(&valve_steps(), &[], &IdentifyOptions::default()).unwrap();
    let fine: Vec<f64> = (0..=10).map(|k| 2.0 + 0.2 * k as f64).collect();
    let mut freqs = vec![1.0];
    freqs.extend(&fine);
    let sweeps = sweep(&freqs);
    for (joint, s) in &sweeps {
        let id = &ids[joint];
        let (k, (wn, dn)) = if s.bias > 0.0 {
            (id.k_qa_pos, id.halt_pos)
        } else {
            (id.k_qa_neg, id.halt_neg)
        };
        let p = &s.points[0];
        assert_eq!(p.freq_hz, 1.0);
        let w = 2.0 * PI;
        let rate_gain = p.joints[joint].gain / w;
        let model = boomlab::control::joint_model::model_response(1.0, wn, dn, k).norm() / w;
        assert!(
            (rate_gain / model - 1.0).abs() < 0.15,
            "{joint}: |q̇/u| at 1 Hz {rate_gain:.3} vs the halt mode's {model:.3}"
        );
        let peaks = Sweep {
            bias: s.bias,
            points: s.points[1..].to_vec(),
        }
        .peaks(joint);
        let f_halt = wn / (2.0 * PI);
        assert!(
            peaks.first().is_some_and(|f| (f - f_halt).abs() <= 0.25),
            "{joint}: peaks {peaks:?} Hz vs the halt's {f_halt:.2} Hz"
        );
    }
}

#[test]
fn the_boom_has_an_in_phase_mode_and_a_knuckle_mode_above_it() {
    // Rule: two links on two oil springs have two modes: the lower with both joints accelerating
    // in phase (within 60°), the upper with them in antiphase (more than 120° apart). Here the
    // upper lies between 5 and 10 Hz in every direction of motion, with at least 2× the gain the
    // single-mode model (12) gives there (measured 2.4× for the lift moving up, 7–14× in the
    // other three): the gain an acceleration-feedback loop meets above Table I's mode.
    let grid = [
        2.2, 2.4, 2.6, 2.8, 3.0, 3.2, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 9.0, 10.0,
    ];
    // The path centre moves the lift down and the tilt up (towards mid-range); 1–30 mrad away
    // the other way round.
    let other_way = [
        "initial.positions.lift=1.1290",
        "initial.positions.tilt=-1.45",
    ];
    for sets in [&[][..], &other_way[..]] {
        for (joint, s) in &sweep_with(&grid, sets) {
            let dir = if s.bias > 0.0 { "up" } else { "down" };
            let peaks = s.peaks(joint);
            assert!(peaks.len() >= 2, "{joint} {dir}: peaks {peaks:?}");
            let at = |f: f64| s.points.iter().find(|p| p.freq_hz == f).unwrap();
            let rel = |f: f64| {
                dphase(
                    at(f).joints["lift"].phase_deg,
                    at(f).joints["tilt"].phase_deg,
                )
            };
            let (f1, f2) = (peaks[0], *peaks.last().unwrap());
            assert!(
                rel(f1).abs() < 60.0,
                "{joint} {dir}: {f1} Hz phase lift − tilt {}",
                rel(f1)
            );
            assert!(
                (5.0..=10.0).contains(&f2),
                "{joint} {dir}: upper mode at {f2} Hz"
            );
            assert!(
                rel(f2).abs() > 120.0,
                "{joint} {dir}: {f2} Hz phase lift − tilt {}",
                rel(f2)
            );
            let p = at(f2);
            let model = p.model.unwrap().gain;
            assert!(
                p.joints[joint].gain > 2.0 * model,
                "{joint} {dir}: {f2} Hz gain {} vs the model's {model}",
                p.joints[joint].gain
            );
        }
    }
}

#[test]
fn freqresp_refuses_bad_sweeps_with_one_line() {
    // Rule: bad input gets a one-line error naming the flag (or the scene field) and exit code 2.
    let run = |args: &[&str]| {
        Command::new(common::boomlab_bin())
            .arg("freqresp")
            .args(args)
            .output()
            .unwrap()
    };
    common::assert_bad_input(&run(&["--freqs", "300"]), &["--freqs", "250 Hz"]);
    common::assert_bad_input(&run(&["--freqs", "0.1"]), &["--freqs"]);
    common::assert_bad_input(&run(&["--amplitude", "0.95"]), &["--amplitude", "--bias"]);
    common::assert_bad_input(&run(&["--amplitude=-1"]), &["--amplitude"]);
    // A negative number after a flag is its value, refused by name (not an unknown `-0` flag).
    common::assert_bad_input(&run(&["--amplitude", "-0.03"]), &["--amplitude -0.03"]);
    common::assert_bad_input(&run(&["--freqs", "-1"]), &["frequency -1 Hz", "--freqs"]);
    common::assert_bad_input(&run(&["--amplitude", "1e-5"]), &["--amplitude"]);
    common::assert_bad_input(
        &run(&["--set", "rates.control_hz=5", "--freqs", "1"]),
        &["rates.control_hz"],
    );
    // A bias that runs the lift joint into its end of range during the fit.
    common::assert_bad_input(
        &run(&["--bias", "0.3", "--freqs", "1"]),
        &["`lift`", "--bias", "initial.positions.lift"],
    );
    common::assert_bad_input(
        &run(&["--set", "hydraulics.enabled=false"]),
        &["hydraulics.enabled"],
    );
}

#[test]
fn freqresp_json_has_the_documented_fields_and_the_tables_numbers() {
    // Rule: `freqresp --json` prints per driven joint {bias, points: [{freq_hz, joints: {name:
    // {gain, phase_deg}}, model}]} with the same numbers the library computes, on the grid
    // sorted and without repeats (to 1e-14
    // relative: serde_json's default float parser may land one ulp off the printed digits).
    let o = Command::new(common::boomlab_bin())
        .args(["freqresp", "--json", "--freqs", "7,1,7"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let lib = sweep(&[1.0, 7.0]);
    let same = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() <= 1e-14 * b.abs());
    for (joint, s) in &lib {
        let j = &v[joint.as_str()];
        assert!(same(j["bias"].as_f64(), s.bias));
        let points = j["points"].as_array().unwrap();
        assert_eq!(points.len(), 2);
        for (p, q) in points.iter().zip(&s.points) {
            assert!(same(p["freq_hz"].as_f64(), q.freq_hz));
            for (name, r) in &q.joints {
                let pj = &p["joints"][name.as_str()];
                assert!(same(pj["gain"].as_f64(), r.gain), "{joint} → {name} gain");
                assert!(
                    same(pj["phase_deg"].as_f64(), r.phase_deg),
                    "{joint} → {name} phase"
                );
            }
            let model = q.model.expect("the paper lists both joints");
            assert!(
                same(p["model"]["gain"].as_f64(), model.gain),
                "{joint} model"
            );
        }
    }
}
