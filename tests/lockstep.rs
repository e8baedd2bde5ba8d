//! Rule (the lockstep socket, `boomlab run --controller ADDR`): an outside controller that
//! computes the built-in law from the observation frames reproduces the built-in run's
//! `telemetry.csv` byte for byte (binary and JSON frames, TCP and Unix sockets); the C client
//! completes the default scene; a stalled controller gets the scene's timeout action, and its
//! late commands are recognised by their tick count; a malformed frame, a hang-up or a command
//! from the future ends the run with a one-line error naming the tick, and valid outputs.

mod common;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use common::{boomlab, boomlab_bin, repo};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("boomlab-lockstep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Starts `boomlab run` listening for a controller and returns it with the address it
/// printed.
fn listen(args: &[&str]) -> (Child, String, BufReader<std::process::ChildStderr>) {
    let mut child = Command::new(boomlab_bin())
        .arg("run")
        .args(args)
        .current_dir(repo())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("boomlab runs");
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    let address = line
        .trim()
        .strip_prefix("waiting for the controller on ")
        .unwrap_or_else(|| panic!("no address announced: {line:?}"))
        .to_string();
    (child, address, err)
}

/// Waits for the run; returns its exit code and the rest of its stderr.
fn finish(mut child: Child, mut err: BufReader<std::process::ChildStderr>) -> (i32, String) {
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut err, &mut rest).unwrap();
    let status = child.wait().unwrap();
    (status.code().unwrap_or(-1), rest)
}

fn python_client(args: &[&str]) -> std::process::Output {
    Command::new("python3")
        .args(args)
        .current_dir(repo())
        .output()
        .expect("python3 runs")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&dir.join("summary.json"))).unwrap()
}

/// The built-in run of `scene` (with `sets`) into `dir`.
fn builtin(scene: &str, sets: &[&str], dir: &Path) {
    let mut args = vec!["run", scene, "--no-record", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = boomlab(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The same scene with the example Python client on the socket.
fn socket_run(scene: &str, sets: &[&str], dir: &Path, address: &str, law: &str, json: bool) {
    let mut args = vec![scene, "--no-record", "--out", dir.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    args.extend(["--controller", address]);
    if json {
        args.extend(["--controller-format", "json"]);
    }
    let (child, address, err) = listen(&args);
    let mut client = vec!["examples/python/socket_client.py", address.as_str(), law];
    if json {
        client.push("--json");
    }
    let c = python_client(&client);
    let (code, rest) = finish(child, err);
    assert!(
        c.status.success(),
        "client: {}{}",
        String::from_utf8_lossy(&c.stdout),
        String::from_utf8_lossy(&c.stderr)
    );
    assert_eq!(code, 0, "{rest}");
}

#[test]
fn python_socket_client_reproduces_the_builtin_sfc_run_byte_for_byte() {
    let a = temp("sfc-builtin");
    let b = temp("sfc-socket");
    builtin("scenes/hiab_path_sfc_mems.toml", &[], &a);
    socket_run(
        "scenes/hiab_path_sfc_mems.toml",
        &[],
        &b,
        "tcp://127.0.0.1:0",
        "sfc",
        false,
    );
    assert!(
        read(&a.join("telemetry.csv")) == read(&b.join("telemetry.csv")),
        "telemetry differs"
    );
    assert!(
        read(&a.join("sensors.csv")) == read(&b.join("sensors.csv")),
        "sensors differ"
    );
    let s = summary(&b);
    let c = &s["controller"];
    assert_eq!(c["commands"], 8000, "{c}");
    assert_eq!(c["timeouts"], 0, "{c}");
    assert_eq!(summary(&a)["e_c_max_m"], s["e_c_max_m"]);
}

#[test]
fn json_frames_on_a_unix_socket_reproduce_the_builtin_p_run() {
    let a = temp("p-builtin");
    let b = temp("p-socket");
    let sets = ["duration_s=6", "path.segment_s=1.25"];
    builtin("scenes/hiab_path_p_encoder.toml", &sets, &a);
    let sock = b.join("ctl.sock");
    let addr = format!("unix:{}", sock.display());
    socket_run(
        "scenes/hiab_path_p_encoder.toml",
        &sets,
        &b,
        &addr,
        "p",
        true,
    );
    assert!(
        read(&a.join("telemetry.csv")) == read(&b.join("telemetry.csv")),
        "telemetry differs"
    );
    assert_eq!(summary(&b)["controller"]["format"], "json");
    assert!(!sock.exists(), "the socket file is removed at the end");
}

#[test]
fn the_c_client_completes_the_default_scene() {
    let dir = temp("c");
    let exe = dir.join("boomlab_client");
    let cc = Command::new("cc")
        .args(["-O2", "-o", exe.to_str().unwrap()])
        .arg(repo().join("examples/c/boomlab_client.c"))
        .output()
        .expect("a C compiler (cc)");
    assert!(
        cc.status.success(),
        "{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let out = dir.join("out");
    let (child, address, err) = listen(&[
        "--no-record",
        "--out",
        out.to_str().unwrap(),
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    let port = address.rsplit(':').next().unwrap();
    // Kp 2 on both joints: a stable P controller on the default machine.
    let c = Command::new(&exe)
        .args(["127.0.0.1", port, "2.0"])
        .output()
        .unwrap();
    let (code, rest) = finish(child, err);
    assert!(
        c.status.success(),
        "{}{}",
        String::from_utf8_lossy(&c.stdout),
        String::from_utf8_lossy(&c.stderr)
    );
    assert_eq!(code, 0, "{rest}");
    let s = summary(&out);
    assert_eq!(s["status"], "ok");
    assert_eq!(s["control_ticks"], 8000);
    // It tracks: the P controller's e_c stays within the path's scale (the rectangle is 0.8 m).
    let e = s["e_c_max_m"].as_f64().unwrap();
    assert!(e < 0.4, "e_c max {e} m");
}

/// The rows of `telemetry.csv` whose column `col` equals `v`.
fn rows_with(dir: &Path, col: &str, v: f64) -> usize {
    let text = read(&dir.join("telemetry.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == col).unwrap();
    lines
        .filter(|l| l.split(',').nth(i).unwrap().parse::<f64>().unwrap() == v)
        .count()
}

fn stalled(on_timeout: &str, name: &str) -> (PathBuf, serde_json::Value, i32, String) {
    let dir = temp(name);
    let t = format!("external.on_timeout=\"{on_timeout}\"");
    let (child, address, err) = listen(&[
        "--no-record",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "duration_s=3",
        "--set",
        "path.segment_s=0.5",
        "--set",
        "external.timeout_s=0.5",
        "--set",
        &t,
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    let _ = python_client(&[
        "tests/lockstep/misbehave.py",
        &address,
        "--stall-at",
        "500",
        "--command",
        "0.05",
    ]);
    let (code, rest) = finish(child, err);
    let s = summary(&dir);
    (dir, s, code, rest)
}

#[test]
fn a_stalled_controller_gets_the_timeout_action_and_its_late_commands_are_dropped() {
    // The client stalls until ticks 500 … 503 have timed out, then sends their commands late.
    // close: the four timed-out ticks hold the valves closed; the four late commands are
    // recognised by their tick counts and dropped.
    let (dir, s, code, rest) = stalled("close", "close");
    assert_eq!(code, 0, "{rest}");
    let c = &s["controller"];
    assert_eq!(c["timeouts"], 4, "{c}");
    assert_eq!(c["late_frames"], 4, "{c}");
    assert_eq!(c["commands"], 1496, "{c}");
    assert_eq!(rows_with(&dir, "lift_u", 0.0), 4);
    assert_eq!(rows_with(&dir, "lift_u", 0.05), 1496);
    // hold: the timed-out ticks keep the last command.
    let (dir, s, code, rest) = stalled("hold", "hold");
    assert_eq!(code, 0, "{rest}");
    assert_eq!(s["controller"]["timeouts"], 4);
    assert_eq!(rows_with(&dir, "lift_u", 0.05), 1500);
    // stop: the run ends at the stalled tick with an error naming it; the outputs end there.
    let (dir, s, code, rest) = stalled("stop", "stop");
    assert_eq!(code, 1, "{rest}");
    let line = rest
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or_default();
    assert!(
        line.contains("tick 500 (t = 1.0000 s): no command within 0.5 s"),
        "{rest}"
    );
    assert_eq!(s["status"], "error");
    assert_eq!(s["control_ticks"], 500);
    assert_eq!(read(&dir.join("telemetry.csv")).lines().count(), 501);
}

fn broken(flag: &str, name: &str) -> (PathBuf, i32, String) {
    let dir = temp(name);
    let (child, address, err) = listen(&[
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "duration_s=2",
        "--set",
        "path.segment_s=0.25",
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    let _ = python_client(&["tests/lockstep/misbehave.py", &address, flag, "200"]);
    let (code, rest) = finish(child, err);
    (dir, code, rest)
}

#[test]
fn a_malformed_frame_ends_the_run_with_a_clear_error_and_valid_outputs() {
    for (flag, want) in [
        (
            "--garbage-at",
            "tick 200 (t = 0.4000 s): malformed frame: it starts \"GET \", not the magic \"BLAB\"",
        ),
        (
            "--close-at",
            "tick 200 (t = 0.4000 s): the controller closed the connection",
        ),
        (
            "--ahead-at",
            "tick 200 (t = 0.4000 s): a command for tick 201, ahead of the observation sent",
        ),
    ] {
        let (dir, code, rest) = broken(flag, &flag[2..]);
        assert_eq!(code, 1, "{flag}: {rest}");
        let errors: Vec<&str> = rest.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "{flag}: {rest}");
        assert!(
            errors[0].contains("controller tcp://127.0.0.1:"),
            "{}",
            errors[0]
        );
        assert!(errors[0].contains(want), "{flag}: {}", errors[0]);
        assert!(!rest.contains("panicked"), "{rest}");
        let s = summary(&dir);
        assert_eq!(s["status"], "error");
        assert_eq!(s["control_ticks"], 200);
        // The CSV holds the 200 ticks before, whole; the recording is finished (its footer
        // is checked by `rerun rrd verify` in .ci/run for the normal case).
        let text = read(&dir.join("telemetry.csv"));
        assert_eq!(text.lines().count(), 201);
        assert!(text.ends_with('\n'));
        assert!(std::fs::metadata(dir.join("recording.rrd")).unwrap().len() > 0);
    }
}

#[test]
fn bad_addresses_and_an_absent_controller_are_clear_errors() {
    let o = boomlab(&["run", "--no-record", "--controller", "http://x"]);
    common::assert_bad_input(
        &o,
        &["--controller http://x", "tcp://HOST:PORT or unix:PATH"],
    );
    let o = boomlab(&[
        "run",
        "--no-record",
        "--controller",
        "tcp://127.0.0.1:99999",
    ]);
    common::assert_bad_input(&o, &["tcp://HOST:PORT"]);
    let o = boomlab(&[
        "run",
        "--no-record",
        "--set",
        "external.timeout_s=0",
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    common::assert_bad_input(&o, &["external.timeout_s"]);
    let o = boomlab(&[
        "run",
        "--no-record",
        "--set",
        "external.connect_timeout_s=1e300",
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    common::assert_bad_input(&o, &["external.connect_timeout_s", "at most 86400 s"]);
    let dir = temp("absent");
    let (child, _address, err) = listen(&[
        "--no-record",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "external.connect_timeout_s=0.3",
        "--controller",
        "tcp://127.0.0.1:0",
    ]);
    let (code, rest) = finish(child, err);
    assert_eq!(code, 1, "{rest}");
    assert!(
        rest.contains("no controller connected within 0.3 s (external.connect_timeout_s)"),
        "{rest}"
    );
    assert_eq!(summary(&dir)["status"], "error");
}
