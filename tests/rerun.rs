//! Rule: a run's Rerun recording holds every entity the viewer needs, with one temporal row per
//! control tick for every per-tick signal, the static geometry once, and nothing re-sent; a run
//! that stops on an error still leaves a complete, decodable `.rrd`; sinks that cannot be used
//! are reported by name while the CSV and JSON outputs are still written.

mod common;

use std::collections::BTreeMap;
use std::process::Command;

use boomlab::sim::Sim;
use boomlab::viz::{RerunSink, Scenery};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

/// Rows per entity in the recording store: (static rows, temporal rows).
type Counts = BTreeMap<String, (usize, usize)>;

/// The blueprint's chunks: entity path and the chunk as text.
type BlueprintChunks = Vec<(String, String)>;

fn count(msgs: impl IntoIterator<Item = LogMsg>) -> (Counts, usize) {
    let (c, bp) = count_with_blueprint(msgs);
    (c, bp.len())
}

fn count_with_blueprint(msgs: impl IntoIterator<Item = LogMsg>) -> (Counts, BlueprintChunks) {
    let mut out = Counts::new();
    let mut blueprint = BlueprintChunks::new();
    for m in msgs {
        if let LogMsg::ArrowMsg(store, arrow) = m {
            let chunk = Chunk::from_arrow_msg(&arrow).expect("chunk decodes");
            if store.kind() != rerun::StoreKind::Recording {
                blueprint.push((chunk.entity_path().to_string(), format!("{chunk}")));
                continue;
            }
            let e = out
                .entry(
                    chunk
                        .entity_path()
                        .to_string()
                        .trim_start_matches('/')
                        .to_string(),
                )
                .or_default();
            if chunk.is_static() {
                e.0 += chunk.num_rows();
            } else {
                e.1 += chunk.num_rows();
            }
        }
    }
    (out, blueprint)
}

fn record_in_memory(scene: &str, sets: &[&str]) -> (Counts, usize, usize) {
    let (c, bp, ticks) = record_in_memory_as(scene, sets, true);
    (c, bp.len(), ticks)
}

/// A run recorded as to a live viewer (`live`) or to a file.
fn record_in_memory_as(scene: &str, sets: &[&str], live: bool) -> (Counts, BlueprintChunks, usize) {
    let (scene, model) = common::load(scene, sets);
    let mut sim = Sim::new(&scene, model).expect("sim builds");
    let (rec, storage) = rerun::RecordingStreamBuilder::new("boomlab-test")
        .memory()
        .expect("memory stream");
    let mut sink = RerunSink::new(rec, Scenery::of(&sim), scene.rates.control_hz, live);
    sim.run(&mut sink).expect("run");
    sink.finish().expect("finish");
    let ticks = sink.rows_received();
    drop(sink);
    let (counts, bp) = count_with_blueprint(storage.take());
    (counts, bp, ticks)
}

#[test]
fn the_blueprint_opens_on_the_machine_and_a_tab_per_figure() {
    // Rule: the blueprint sets the 3D view's eye and every plot's legend corner, and holds a
    // tab per figure of the HIAB paper; the tip velocities of Fig. 7 have a row per tick.
    let short = [
        "duration_s=1.3",
        "path.start_s=0.5",
        "path.points_m=[[1.8, 0.4], [1.9, 0.45]]",
        "path.segment_s=0.6",
    ];
    for live in [false, true] {
        let (c, bp, ticks) = record_in_memory_as("hiab_path_sfc_mems.toml", &short, live);
        let ends = |s: &str| bp.iter().filter(|(e, _)| e.ends_with(s)).count();
        assert_eq!(ends("/EyeControls3D"), 1, "live {live}");
        // A legend corner for every time-series view, and there are many of them.
        let views = bp
            .iter()
            .filter(|(e, text)| {
                e.starts_with("/view/")
                    && e.matches('/').count() == 2
                    && text.contains("TimeSeries")
            })
            .count();
        assert!(views >= 20, "{views} time-series views");
        assert_eq!(ends("/PlotLegend"), views, "live {live}");
        let text: String = bp.iter().map(|(_, t)| t.as_str()).collect();
        for tab in [
            "overview",
            "Fig. 5: α",
            "Fig. 7: tip velocity",
            "Fig. 8: e_c",
            "Figs. 9–10: controller outputs",
            "hydraulics",
        ] {
            assert!(text.contains(tab), "no tab {tab:?} (live {live})");
        }
        for e in ["plots/tip_velocity/x", "plots/tip_velocity/y"] {
            assert_eq!(c.get(e).map(|v| v.1), Some(ticks), "{e}");
        }
    }
    // The linear stand has its own layout.
    for (scene, tabs) in [
        (
            "linear_comp_u80_p9_on.toml",
            &["position", "h_a, h_b windows", "velocity and acceleration"][..],
        ),
        (
            "linear_wire_pid_step.toml",
            &["draw-wire loop", "hydraulics"][..],
        ),
    ] {
        let (_, bp, _) = record_in_memory_as(scene, &["duration_s=0.5"], false);
        let text: String = bp.iter().map(|(_, t)| t.as_str()).collect();
        for tab in tabs {
            assert!(text.contains(tab), "{scene}: no tab {tab:?}");
        }
        assert!(!text.contains("Fig. 5"), "{scene}: the HIAB figures");
    }
}

#[test]
fn default_scene_recording_has_every_entity_once_per_tick() {
    // Rule: one row per tick for each moving part and signal; static geometry sent once.
    // The default scene with a short path (the whole one takes 14 s).
    let (c, blueprint_chunks, ticks) = record_in_memory(
        "hiab_path_sfc_mems.toml",
        &[
            "duration_s=1.3",
            "path.start_s=0.5",
            "path.points_m=[[1.8, 0.4], [1.9, 0.45]]",
            "path.segment_s=0.6",
        ],
    );
    assert_eq!(ticks, 650, "1.3 s at 500 Hz");
    let temporal = |e: &str| c.get(e).map(|v| v.1).unwrap_or(0);
    let stat = |e: &str| c.get(e).map(|v| v.0).unwrap_or(0);
    // One row per control tick for each moving part and each signal.
    for e in [
        "world/machine/link1",
        "world/machine/link2",
        "world/cylinders/lift",
        "world/cylinders/lift/rod",
        "world/cylinders/tilt",
        "world/cylinders/tilt/rod",
        "world/path/tip",
        "plots/angle/lift",
        "plots/angle/tilt",
        "plots/rate/lift",
        "plots/accel/tilt",
        "plots/valve/lift",
        "plots/pressure/tilt",
        "plots/force/lift",
        "plots/cylinder/tilt",
        "plots/tip/x",
        "plots/e_c",
        "plots/energy",
        "sensors/link1_p/ax",
        "sensors/link2_p1/az",
        "sensors/lift/enc",
    ] {
        assert_eq!(temporal(e), ticks, "{e}: {c:?}");
    }
    // The static geometry: URDF visuals, barrels, sensors with their axes, the desired path.
    assert!(stat("world/machine/link1/visual_0") >= 1);
    assert!(stat("world/cylinders/lift/barrel") >= 1);
    assert!(stat("world/machine/link1/sensors/link1_p") >= 1);
    assert!(stat("world/path/desired") >= 1);
    // Static content is sent once, not per tick.
    assert!(
        c.values().all(|v| v.0 <= 4),
        "static rows re-sent: {:?}",
        c.iter().filter(|(_, v)| v.0 > 4).collect::<Vec<_>>()
    );
    // The traced tip path goes out in pieces, one per 0.25 s chunk, each sent once.
    let pieces: Vec<_> = c
        .iter()
        .filter(|(k, _)| k.starts_with("world/path/traced/"))
        .collect();
    assert_eq!(pieces.len(), 6, "{pieces:?}");
    assert!(pieces.iter().all(|(_, v)| v.1 == 1));
    // A blueprint was sent.
    assert!(blueprint_chunks > 0);
}

fn decode_file(path: &std::path::Path) -> Counts {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let msgs: Vec<LogMsg> = DecoderApp::decode_eager(std::io::BufReader::new(f))
        .expect("an rrd file")
        .map(|m| m.expect("every message decodes"))
        .collect();
    count(msgs).0
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("boomlab-rerun-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `boomlab run SCENE --out OUT ARGS…` from the repository root.
fn run_cli(scene: &str, out: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(common::boomlab_bin())
        .args(["run", scene, "--out", out.to_str().unwrap()])
        .args(args)
        .current_dir(common::repo())
        .output()
        .unwrap()
}

#[test]
fn run_saves_a_recording_beside_the_csv_and_it_decodes() {
    // Rule: `boomlab run` writes DIR/recording.rrd by default, a complete file.
    let out = tmp("default");
    let o = run_cli(
        "scenes/hiab_valve_steps.toml",
        &out,
        &["--set", "duration_s=0.6"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let c = decode_file(&out.join("recording.rrd"));
    assert_eq!(c["plots/angle/lift"].1, 300);
    assert_eq!(c["sensors/link1_p/gx"].1, 300);
    assert!(out.join("telemetry.csv").exists());
}

#[test]
fn a_run_that_blows_up_still_leaves_a_valid_recording_up_to_the_error() {
    // Rule: an error finalises the recording, with every tick computed and the error event.
    // A passive boom under 300 g swings beyond the physical bound on joint rates.
    let out = tmp("blowup");
    let o = run_cli(
        "scenes/hiab_passive_swing.toml",
        &out,
        &["--set", "physics.gravity_m_s2=3000"],
    );
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "error");
    let ticks = summary["control_ticks"].as_u64().unwrap() as usize;
    assert!(ticks > 0);
    let c = decode_file(&out.join("recording.rrd"));
    assert_eq!(c["plots/angle/lift"].1, ticks);
    assert_eq!(c["events"].1, 1, "the error is in the recording");
}

#[test]
fn unusable_sinks_are_named_and_the_csv_is_still_written() {
    // Rule: a sink that cannot be used is one line naming it; the run's CSV and JSON remain.
    for (name, args, needle) in [
        ("spawn", vec!["--spawn"], "--spawn"),
        (
            "connect",
            vec!["--connect", "rerun+http://127.0.0.1:9/proxy"],
            "--connect rerun+http://127.0.0.1:9/proxy",
        ),
        (
            "save",
            vec!["--save", "/proc/boomlab/recording.rrd"],
            "/proc/boomlab/recording.rrd",
        ),
    ] {
        let out = tmp(name);
        let o = Command::new(common::boomlab_bin())
            .args([
                "run",
                "scenes/hiab_valve_steps.toml",
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--set", "duration_s=0.2"])
            .args(args)
            .current_dir(common::repo())
            // No viewer on PATH.
            .env("PATH", "/nonexistent")
            .output()
            .unwrap();
        common::assert_bad_input(&o, &[needle]);
        assert!(out.join("telemetry.csv").exists(), "{name}");
        assert!(out.join("summary.json").exists(), "{name}");
    }
}

#[test]
fn the_linear_stand_records_its_controller_signals() {
    // Rule: the drive's and the wire loop's signals are plotted, one row per tick.
    let (c, _, ticks) = record_in_memory("linear_comp_u80_p9_on.toml", &["duration_s=0.5"]);
    for e in [
        "plots/drive/position",
        "plots/drive/integrals",
        "world/machine/rod_end",
    ] {
        assert_eq!(c.get(e).map(|v| v.1), Some(ticks), "{e}");
    }
    let (c, _, ticks) = record_in_memory("linear_wire_pid_step.toml", &["duration_s=0.5"]);
    assert_eq!(c.get("plots/wire/position").map(|v| v.1), Some(ticks));
}
