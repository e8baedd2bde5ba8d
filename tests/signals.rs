//! Rule: SIGINT and SIGTERM stop a run at the next control tick and it still writes every
//! output: telemetry.csv and sensors.csv parse with one row per tick reached, summary.json
//! says `interrupted` at the simulated time of the last row, the recording exists; exit 130 for
//! SIGINT and 143 for SIGTERM. (`.ci/run` also checks the interrupted `.rrd` with `rerun rrd
//! verify`.)

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs boomlab with `args`, sends it SIG`signal` 1.5 s in (inside the loop: the build and the
/// equilibrium take well under that) and waits for it to end (at most 120 s).
fn signalled(args: &[String], signal: &str) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_boomlab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the process did not stop"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

fn interrupt(signal: &str, want_code: i32) {
    let out = std::env::temp_dir().join(format!("boomlab_sig_{signal}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut args: Vec<String> = ["run", "--set", "duration_s=2000", "--out"]
        .map(String::from)
        .to_vec();
    args.push(out.display().to_string());
    let o = signalled(&args, signal);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(want_code), "{err}");
    assert!(
        err.contains(&format!("interrupted by SIG{signal}")),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    let t_end = summary["sim_time_s"].as_f64().unwrap();
    assert!(t_end > 0.0 && t_end < 2000.0, "{t_end}");
    let ticks = summary["control_ticks"].as_u64().unwrap() as usize;
    let rows = |p: &Path| -> Vec<csv::StringRecord> {
        csv::Reader::from_path(p)
            .unwrap()
            .records()
            .map(|r| r.unwrap())
            .collect()
    };
    let tele = rows(&out.join("telemetry.csv"));
    assert_eq!(tele.len(), ticks);
    assert_eq!(rows(&out.join("sensors.csv")).len(), ticks);
    // The last row is the last tick completed, one control period before the time reached.
    let last_t: f64 = tele.last().unwrap()[0].parse().unwrap();
    assert!((t_end - last_t - 0.002).abs() < 1e-9, "{last_t} vs {t_end}");
    assert!(std::fs::metadata(out.join("recording.rrd")).unwrap().len() > 1000);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn sigterm_stops_a_run_and_its_outputs_are_whole() {
    interrupt("TERM", 143);
}

#[test]
fn sigint_stops_a_run_and_its_outputs_are_whole() {
    interrupt("INT", 130);
}

/// Rule: a long experiment (`tune`) stops at the next tick of the run in progress on SIGTERM,
/// says so in one line and exits 143 without writing a half-tuned preset.
#[test]
fn sigterm_stops_tune_with_one_line() {
    let dir = std::env::temp_dir().join(format!("boomlab_sig_tune_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let preset = dir.join("tuned.toml");
    let args = [
        "tune".to_string(),
        "--write".into(),
        preset.display().to_string(),
    ];
    let o = signalled(&args, "TERM");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("interrupted by SIGTERM"), "{err}");
    assert!(!preset.exists(), "a stopped tune wrote its preset");
    let _ = std::fs::remove_dir_all(&dir);
}
