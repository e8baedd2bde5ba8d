//! Rule (the paper's experiment, Sect. III.B): with the `tuned` gains, P and state feedback with
//! encoder or MEMS feedback all run the default path stably; MEMS and encoder feedback give max
//! e_c within 25 % of each other for each controller; MEMS state feedback commands the valve far
//! more smoothly than encoder state feedback (the controller-output noise of Figs. 9–10); and the
//! result is converged in time: halving the physics step changes max e_c by less than 2 %.

mod common;

use boomlab::control::joint::ControllerKind;
use boomlab::control::joint_model::JointFigures;
use boomlab::control::presets::GainPreset;
use boomlab::estimation::EstimatorKind;
use boomlab::experiments::compare::{compare, CompareFiles, COMPARE_APP, COMPARE_RRD};
use boomlab::experiments::toolkit::path::{gain_map, path_run, PathConfig};
use boomlab::scene::{self, SceneSource};
use boomlab::telemetry::Channel;

fn table_i() -> Vec<JointFigures> {
    // Any Table I will do for the damping column, which is not asserted here.
    vec![
        JointFigures {
            omega_n_rad_s: 18.0,
            delta_n: 0.05,
            k_qa_rad_s: 1.3,
        },
        JointFigures {
            omega_n_rad_s: 18.0,
            delta_n: 0.05,
            k_qa_rad_s: 1.9,
        },
    ]
}

/// Rule (`compare --out`): the recording holds the four runs as four recordings of one
/// application, each with every control tick of e_c, and the four overlaid.
fn four_runs_are_four_recordings_of_one_application(path: &std::path::Path) {
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::log::{Chunk, LogMsg};
    use std::collections::BTreeMap;
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut names: BTreeMap<String, usize> = BTreeMap::new();
    let mut e_c_rows: BTreeMap<String, usize> = BTreeMap::new();
    let mut overlay: BTreeMap<(String, String), usize> = BTreeMap::new();
    for m in DecoderApp::decode_eager(std::io::BufReader::new(f)).expect("an rrd file") {
        match m.expect("every message decodes") {
            LogMsg::SetStoreInfo(info)
                if info.info.store_id.kind() == rerun::StoreKind::Recording =>
            {
                let id = info.info.store_id.clone();
                assert_eq!(id.application_id().as_str(), COMPARE_APP);
                *names.entry(id.recording_id().to_string()).or_insert(0) += 1;
            }
            LogMsg::ArrowMsg(store, arrow) if store.kind() == rerun::StoreKind::Recording => {
                let chunk = Chunk::from_arrow_msg(&arrow).expect("chunk decodes");
                let e = chunk.entity_path().to_string();
                if e == "/plots/e_c" && !chunk.is_static() {
                    *e_c_rows
                        .entry(store.recording_id().to_string())
                        .or_default() += chunk.num_rows();
                }
                if e.starts_with("/compare/e_c/") && !chunk.is_static() {
                    *overlay
                        .entry((store.recording_id().to_string(), e))
                        .or_default() += chunk.num_rows();
                }
            }
            _ => {}
        }
    }
    assert_eq!(names.len(), 4, "recordings: {names:?}");
    assert_eq!(e_c_rows.len(), 4, "e_c rows per recording: {e_c_rows:?}");
    // The default path: 16 s at 500 Hz in each.
    assert!(e_c_rows.values().all(|&n| n == 8000), "{e_c_rows:?}");
    // Each recording holds the four runs' e_c overlaid (Fig. 8), every tick of each.
    assert_eq!(overlay.len(), 16, "{overlay:?}");
    assert!(overlay.values().all(|&n| n == 8000), "{overlay:?}");
}

#[test]
fn tuned_gains_track_the_path_stably_and_alike_from_both_sources() {
    let src = SceneSource::from_file(&common::scene_path("hiab_path_p_encoder.toml")).unwrap();
    let out = std::env::temp_dir().join(format!("boomlab_compare_out_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let files = CompareFiles {
        runs: Some(&out),
        ..Default::default()
    };
    let rows = compare(&src, GainPreset::Tuned, &table_i(), files, &[], None).unwrap();
    assert_eq!(rows.len(), 4);
    four_runs_are_four_recordings_of_one_application(&out.join(COMPARE_RRD));
    let _ = std::fs::remove_dir_all(&out);
    for r in &rows {
        assert!(
            r.stable,
            "{} with {} is not stable: {r:?}",
            r.controller, r.feedback
        );
    }
    let get = |c: &str, f: &str| {
        rows.iter()
            .find(|r| r.controller == c && r.feedback == f)
            .unwrap()
    };
    for c in ["p", "sfc"] {
        let (e, m) = (get(c, "encoder").e_c_max_m, get(c, "mems").e_c_max_m);
        assert!((m - e).abs() / e < 0.25, "{c}: encoder {e} m vs MEMS {m} m");
    }
    let (ue, um) = (
        get("sfc", "encoder").u_rate_rms,
        get("sfc", "mems").u_rate_rms,
    );
    assert!(um < ue, "valve-command rate RMS: MEMS {um} vs encoder {ue}");
}

#[test]
fn halving_the_time_step_changes_max_e_c_by_less_than_two_percent() {
    let src = SceneSource::from_file(&common::scene_path("hiab_path_p_encoder.toml")).unwrap();
    for kind in [ControllerKind::P, ControllerKind::Sfc] {
        let e = |hz: &str| {
            let (base, model) = scene::load(&src, &[format!("rates.physics_hz={hz}")]).unwrap();
            let cfg = PathConfig {
                gains: GainPreset::Tuned,
                ..PathConfig::custom(
                    kind,
                    EstimatorKind::Encoder,
                    Default::default(),
                    Default::default(),
                )
            };
            let run = path_run(&cfg.apply(&base, &model).unwrap(), &model).unwrap();
            assert!(run.stable);
            run.rec
                .series(Channel::TrackingError)
                .into_iter()
                .fold(0.0, f64::max)
        };
        let (coarse, fine) = (e("500"), e("1000"));
        assert!(
            (coarse - fine).abs() / fine < 0.02,
            "{kind:?}: {coarse} vs {fine} m"
        );
    }
}

#[test]
fn acceleration_feedback_lets_kp_rise_above_the_p_limit_on_the_path() {
    // Rule: Ka adds damping (eq. 14), so on the whole path, with either feedback source, P
    // control at 1.3× its tuned limit is not stable while state feedback with Ka = 0.006 on both
    // joints is, and tracks better than P at its limit (e_c ∝ 1/Kp: about 1/1.3).
    let src = SceneSource::from_file(&common::scene_path("hiab_path_p_encoder.toml")).unwrap();
    let tuned = boomlab::control::presets::tuned_gains().unwrap();
    let (base, model) = scene::load(&src, &[]).unwrap();
    for (fb, joints) in &tuned {
        let kind = if fb == "mems" {
            EstimatorKind::Mems
        } else {
            EstimatorKind::Encoder
        };
        let at = |factor: f64, ka: f64| {
            let kp = gain_map(joints.iter().map(|(j, g)| (j, factor * g.p_kp_limit)));
            let ka = gain_map(joints.keys().map(|j| (j, ka)));
            let cfg = PathConfig::custom(ControllerKind::Sfc, kind, kp, ka);
            let run = path_run(&cfg.apply(&base, &model).unwrap(), &model).unwrap();
            (
                run.stable,
                run.rec
                    .series(Channel::TrackingError)
                    .into_iter()
                    .fold(0.0, f64::max),
            )
        };
        let (p_ok, p_e) = at(1.0, 0.0);
        let (p_hi_ok, _) = at(1.3, 0.0);
        let (s_ok, s_e) = at(1.3, 0.006);
        assert!(
            p_ok && !p_hi_ok,
            "{fb}: P at its limit {p_ok}, at 1.3× {p_hi_ok}"
        );
        assert!(s_ok, "{fb}: SFC at 1.3× with Ka 0.006 is not stable");
        assert!(
            (s_e / p_e - 1.0 / 1.3).abs() < 0.05,
            "{fb}: SFC e_c {s_e} m against P's {p_e} m"
        );
    }
}
