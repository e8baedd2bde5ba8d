//! Rule: SIGINT and SIGTERM stop a run at the next control tick and it still writes every
//! output: telemetry.csv and sensors.csv parse with one row per tick reached, summary.json
//! says `interrupted` at the simulated time of the last row, the recording exists; exit 130 for
//! SIGINT and 143 for SIGTERM. A sweep stops its running cases the same way, records none of
//! them (a resume runs them again) and writes its tables. A file that cannot be written mid-run
//! (a full disk) stops the run with one line naming it, exit 1, the other files finished.
//! (`.ci/run` also checks the interrupted `.rrd` files with `rerun rrd verify`.)

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs boomlab with `args`, sends it SIG`signal` after `after` (inside the loop: the build and
/// the equilibrium take well under 1.5 s) and waits for it to end (at most 120 s).
fn signalled(args: &[String], signal: &str, after: Duration) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_boomlab"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(after);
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

/// Whether this machine has /dev/full (the full-disk tests need it; they say so when skipped).
fn has_dev_full() -> bool {
    let there = Path::new("/dev/full").exists();
    if !there {
        eprintln!("no /dev/full here: skipped");
    }
    there
}

fn rows(p: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .records()
        .map(|r| r.unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// A run folder's files agree with its summary: one telemetry and one sensor row per tick
/// reached, the last row one control period before the time reached, a recording.
fn outputs_are_whole(out: &Path, duration_s: f64) {
    let summary = summary(out);
    assert_eq!(summary["status"], "interrupted", "{}", out.display());
    let t_end = summary["sim_time_s"].as_f64().unwrap();
    assert!(t_end > 0.0 && t_end < duration_s, "{t_end}");
    let ticks = summary["control_ticks"].as_u64().unwrap() as usize;
    let tele = rows(&out.join("telemetry.csv"));
    assert_eq!(tele.len(), ticks);
    assert_eq!(rows(&out.join("sensors.csv")).len(), ticks);
    let last_t: f64 = tele.last().unwrap()[0].parse().unwrap();
    assert!((t_end - last_t - 0.002).abs() < 1e-9, "{last_t} vs {t_end}");
    assert!(std::fs::metadata(out.join("recording.rrd")).unwrap().len() > 1000);
}

fn interrupt(signal: &str, want_code: i32) {
    let out = std::env::temp_dir().join(format!("boomlab_sig_{signal}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let mut args: Vec<String> = ["run", "--set", "duration_s=2000", "--out"]
        .map(String::from)
        .to_vec();
    args.push(out.display().to_string());
    let o = signalled(&args, signal, Duration::from_millis(1500));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(want_code), "{err}");
    assert!(
        err.contains(&format!("interrupted by SIG{signal}")),
        "{err}"
    );
    outputs_are_whole(&out, 2000.0);
    let _ = std::fs::remove_dir_all(&out);
}

/// The sweep `tests/signals_sweep.toml` (two long runs) on two workers, signalled while both
/// run.
fn interrupt_sweep(signal: &str, want_code: i32) {
    let dir =
        std::env::temp_dir().join(format!("boomlab_sig_sweep_{signal}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/signals_sweep.toml");
    let out = dir.join("out");
    let args: Vec<String> = [
        "sweep",
        &file.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--jobs",
        "2",
        "--keep",
        "all",
    ]
    .map(String::from)
    .to_vec();
    let o = signalled(&args, signal, Duration::from_millis(4000));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(want_code), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    // Both cases were cut short: their folders hold whole outputs, and neither is recorded.
    for id in 0..2 {
        let case = out.join("cases").join(format!("{id:06}"));
        outputs_are_whole(&case, 500.0);
        assert!(!out.join("cases").join(format!("{id:06}.json")).exists());
    }
    for table in ["results.csv", "points.csv", "timing.csv"] {
        assert_eq!(rows(&out.join(table)).len(), 0, "{table}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_stops_a_sweeps_running_cases_unrecorded() {
    interrupt_sweep("TERM", 143);
}

#[test]
fn sigint_stops_a_sweeps_running_cases_unrecorded() {
    interrupt_sweep("INT", 130);
}

/// Rule: a full disk mid-run (telemetry.csv on /dev/full: the first buffer written fails with
/// ENOSPC) stops the run with one line naming the file and exit 1; sensors.csv and the
/// recording are finished up to the stop, summary.json says `error` naming the file.
#[test]
fn a_full_disk_stops_the_run_naming_the_file() {
    if !has_dev_full() {
        return;
    }
    let out = std::env::temp_dir().join(format!("boomlab_full_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("telemetry.csv")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_boomlab"))
        .args(["run", "--set", "duration_s=20", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("telemetry.csv"), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "error");
    assert!(
        s["error"].as_str().unwrap().contains("telemetry.csv"),
        "{s}"
    );
    let ticks = s["control_ticks"].as_u64().unwrap() as usize;
    assert!(
        ticks > 0 && ticks < 10_000,
        "stopped mid-run: {ticks} ticks"
    );
    // The sensor table holds the ticks up to the stop (its row of the failing tick included
    // or not: the row goes to the sensors after the telemetry).
    let sensors = rows(&out.join("sensors.csv")).len();
    assert!(
        sensors + 1 >= ticks && sensors <= ticks,
        "{sensors} of {ticks}"
    );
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
    let o = signalled(&args, "TERM", Duration::from_millis(1500));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(143), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("interrupted by SIGTERM"), "{err}");
    assert!(!preset.exists(), "a stopped tune wrote its preset");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rule: in a sweep that keeps its cases' files, a case whose file fills the disk (its
/// telemetry.csv on /dev/full) is recorded as failed with the one-line error naming that file,
/// its other files finished and its summary saying `error`; the other cases and the tables
/// are whole.
#[test]
fn a_full_disk_fails_the_sweep_case_naming_the_file() {
    if !has_dev_full() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("boomlab_full_sweep_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/slurm/small.toml");
    let bin = env!("CARGO_BIN_EXE_boomlab");
    // A first folder gives the sweep's manifest, so that the second, holding the planted
    // file, is the same sweep's folder.
    let first = dir.join("first");
    let ok = Command::new(bin)
        .args(["sweep", file.to_str().unwrap(), "--jobs", "2", "--out"])
        .arg(&first)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let out = dir.join("full");
    let case = out.join("cases/000003");
    std::fs::create_dir_all(&case).unwrap();
    std::fs::copy(first.join("sweep.json"), out.join("sweep.json")).unwrap();
    std::os::unix::fs::symlink("/dev/full", case.join("telemetry.csv")).unwrap();
    let o = Command::new(bin)
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--jobs",
            "2",
            "--keep",
            "telemetry",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let record: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("cases/000003.json")).unwrap())
            .unwrap();
    assert_eq!(record["status"], "failed");
    let e = record["error"].as_str().unwrap();
    assert!(
        e.contains("cases/000003/telemetry.csv") && e.contains("No space left"),
        "{e}"
    );
    assert_eq!(summary(&case)["status"], "error");
    assert!(!rows(&case.join("sensors.csv")).is_empty());
    let results = rows(&out.join("results.csv"));
    assert_eq!(results.len(), 8);
    let ok_cases = results
        .iter()
        .filter(|r| r.iter().any(|v| v == "ok"))
        .count();
    assert_eq!(ok_cases, 7);
    let _ = std::fs::remove_dir_all(&dir);
}
