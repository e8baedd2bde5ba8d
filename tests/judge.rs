//! Rule: `boomlab test` judges runs as its criteria say: a test whose required criteria hold
//! exits 0, one whose required criterion fails exits 1 naming the criterion, the failing seed
//! and the command that reruns it, an optional failing criterion warns and passes, a bad test
//! file is refused in one line naming the file and the field (exit 2); the verdicts are the
//! same on one thread as on two; the JUnit XML has one testsuite per file and one testcase per
//! criterion with a failure message for each failed one.

mod common;

use std::path::{Path, PathBuf};

use common::cli::tmp;
use common::{assert_bad_input, boomlab, repo};

/// A test file in `d` on the shipped valve-step scene (open loop, 5.5 s), with `expects`.
fn test_file(d: &Path, name: &str, expects: &str) -> PathBuf {
    let scene = repo().join("scenes/hiab_valve_steps.toml");
    let f = d.join(format!("{name}.toml"));
    std::fs::write(
        &f,
        format!(
            "[test]\nname = \"{name}\"\nscene = {:?}\nseeds = 3\n\n{expects}",
            scene.display().to_string()
        ),
    )
    .unwrap();
    f
}

fn run(args: &[&str]) -> (i32, String, String) {
    let o = boomlab(args);
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// `boomlab test FILE --out OUT --json`: its exit code and the verdicts' JSON.
fn judged(f: &Path, out: &Path) -> (i32, serde_json::Value) {
    let (code, stdout, stderr) = run(&[
        "test",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let j = serde_json::from_str(&stdout).unwrap_or_else(|_| panic!("{stdout}\n{stderr}"));
    (code, j)
}

#[test]
fn a_passing_test_exits_0_and_a_failing_one_1_with_its_seed_and_command() {
    let d = tmp("pass_fail");
    // The valve steps move the lift joint by more than 0.05 rad and keep the pressures under
    // the 21 MPa relief setting: true of the machine; the second file asks for the impossible.
    let good = test_file(
        &d,
        "good",
        "[[expect]]\nname = \"lift moves\"\nsummary = \"joints.lift.q_max_rad\"\nge = 1.0\n\n\
         [[expect]]\nname = \"pressure under relief\"\nsummary = \"joints.lift.pa_max_pa\"\nle = 21e6\n\n\
         [[expect]]\nname = \"optional, impossible\"\nrequired = false\nsummary = \"joints.lift.pa_max_pa\"\nle = 1.0\n",
    );
    let out = d.join("out");
    let junit = d.join("junit.xml");
    let (code, stdout, stderr) = run(&[
        "test",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(
        stdout.contains("WARN") && stdout.contains("1 of 1 tests passed"),
        "{stdout}"
    );
    let bad = test_file(
        &d,
        "bad",
        "[[expect]]\nname = \"never moves\"\nsummary = \"joints.lift.qd_max_abs_rad_s\"\nle = 1e-6\n\n\
         [[expect]]\nname = \"pressure under relief\"\nsummary = \"joints.lift.pa_max_pa\"\nle = 21e6\n",
    );
    let (code, stdout, _) = run(&[
        "test",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--junit",
        junit.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("FAIL `bad` never moves: reproduce seed "),
        "{stdout}"
    );
    assert!(
        stdout.contains("boomlab run ") && stdout.contains("--seed "),
        "{stdout}"
    );
    // The JUnit report: one suite, two cases, one failure with a message naming the figure.
    let x = std::fs::read_to_string(&junit).unwrap();
    assert_eq!(x.matches("<testsuite ").count(), 1, "{x}");
    assert_eq!(x.matches("<testcase ").count(), 2, "{x}");
    assert_eq!(x.matches("<failure ").count(), 1, "{x}");
    assert!(
        x.contains("failures=\"1\"") && x.contains("joints.lift.qd_max_abs_rad_s"),
        "{x}"
    );
    assert!(
        !x.chars().any(|c| c.is_control() && c != '\n'),
        "control characters in {x}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn temporal_criteria_report_the_first_violation() {
    let d = tmp("temporal");
    // The lift valve opens at 0.5 s (hiab_valve_steps: ±0.3 steps of 1 s): before it the joint
    // rests, after it the rate exceeds 0.01 rad/s.
    let f = test_file(
        &d,
        "temporal",
        "[[expect]]\nname = \"rests until the step\"\nalways = \"lift_qd\"\nuntil_s = 0.4\nwithin = [-0.01, 0.01]\n\n\
         [[expect]]\nname = \"never moves\"\nalways = \"lift_qd\"\nwithin = [-0.01, 0.01]\n\n\
         [[expect]]\nname = \"moves eventually\"\neventually = \"lift_qd\"\nge = 0.05\n",
    );
    let (code, j) = judged(&f, &d.join("out"));
    assert_eq!(code, 1, "{j}");
    let v = &j["tests"][0]["verdicts"];
    assert_eq!(v[0]["pass"], true, "{v}");
    assert_eq!(v[1]["pass"], false, "{v}");
    assert_eq!(v[2]["pass"], true, "{v}");
    let t = v[1]["violation"]["t_s"].as_f64().unwrap();
    assert!(
        t > 0.4 && t < 1.0,
        "the first violation at {t} s, after the valve opens"
    );
    assert!(v[1]["violation"]["value"].as_f64().unwrap().abs() > 0.01);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_verdicts_are_the_same_on_one_thread_as_on_two() {
    let d = tmp("jobs");
    let f = test_file(
        &d,
        "jobs",
        "[[expect]]\nname = \"lift reach\"\nsummary = \"joints.lift.q_max_rad\"\nge = 1.0\n",
    );
    let json = |jobs: &str, out: &str| {
        let (_, stdout, stderr) = run(&[
            "test",
            f.to_str().unwrap(),
            "--jobs",
            jobs,
            "--out",
            d.join(out).to_str().unwrap(),
            "--json",
        ]);
        let mut j: serde_json::Value =
            serde_json::from_str(&stdout).unwrap_or_else(|_| panic!("{stderr}"));
        // The runs' folders and wall times differ by construction.
        for r in j["tests"][0]["runs"].as_array_mut().unwrap() {
            r["dir"] = serde_json::Value::Null;
            r["wall_s"] = serde_json::Value::Null;
        }
        j
    };
    assert_eq!(json("1", "one"), json("2", "two"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_test_files_are_refused_naming_the_field() {
    let d = tmp("bad");
    let cases = [
        (
            "[[expect]]\nname = \"x\"\nsummary = \"e_c_max_m\"\n",
            "give le, ge or within",
        ),
        (
            "[[expect]]\nname = \"x\"\nsummary = \"a\"\nalways = \"b\"\nle = 1\n",
            "only one of",
        ),
        (
            "[[expect]]\nname = \"x\"\nsummary = \"a\"\nle = 1\nfoo = 2\n",
            "foo",
        ),
        (
            "[[expect]]\nname = \"x\"\nstays = \"e_c\"\nle = 1\n",
            "hold_s",
        ),
        (
            "[[expect]]\nname = \"x\"\nsummary = \"a\"\nle = 1\nover_seeds = { pass_rate = 2.0 }\n",
            "over_seeds.pass_rate",
        ),
        (
            "[test.controller]\npython = \"m:f\"\ncommand = [\"a\"]\n[[expect]]\nname = \"x\"\nsummary = \"a\"\nle = 1\n",
            "test.controller.python`: give command or python, not both",
        ),
        (
            "[test.controller]\npython = \"no_function\"\n[[expect]]\nname = \"x\"\nsummary = \"a\"\nle = 1\n",
            "is not `module:function`",
        ),
    ];
    for (i, (body, want)) in cases.iter().enumerate() {
        let f = test_file(&d, &format!("bad{i}"), body);
        let o = boomlab(&[
            "test",
            f.to_str().unwrap(),
            "--out",
            d.join("out").to_str().unwrap(),
        ]);
        assert_bad_input(&o, &[f.file_name().unwrap().to_str().unwrap(), want]);
    }
    // A field the runs do not have is named after they ran.
    let f = test_file(
        &d,
        "nofield",
        "[[expect]]\nname = \"x\"\nsummary = \"no_such_field\"\nle = 1\n",
    );
    let o = boomlab(&[
        "test",
        f.to_str().unwrap(),
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["no_such_field", "expect[0]"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_tube_without_a_baseline_fails_writes_one_and_then_holds_the_runs_to_it() {
    // Rule: baselines change only on purpose: a missing one fails the criterion and is written
    // beside the test as new; the same runs then pass against it; a baseline moved by more than
    // the tolerance fails, naming the channel and the time; --update-baselines rewrites it.
    let d = tmp("tube");
    let f = test_file(
        &d,
        "tube",
        "[[expect]]\nname = \"follows the baseline\"\n\
         tube = { channels = [\"lift_q\", \"tilt_q\"], baseline = \"baselines/tube.csv\", atol = 2e-3, time_tol_s = 0.004, decimate = 25 }\n",
    );
    let out = d.join("out");
    let args = ["test", f.to_str().unwrap(), "--out", out.to_str().unwrap()];
    let (code, stdout, _) = run(&args);
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("no baseline: wrote"), "{stdout}");
    let base = d.join("baselines/tube.csv");
    let text = std::fs::read_to_string(&base).unwrap();
    assert_eq!(text.lines().next().unwrap(), "t,lift_q,tilt_q");
    // Every 25th tick of the first run and its last.
    let ticks = std::fs::read_to_string(out.join("tube/runs/cases/000000/telemetry.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let rows = (ticks - 1) / 25 + 1 + usize::from((ticks - 1) % 25 != 0);
    assert_eq!(text.lines().count(), 1 + rows, "decimated rows");
    let (code, stdout, _) = run(&args);
    assert_eq!(code, 0, "the runs against their own baseline: {stdout}");
    // Move the lift angle of the baseline by 5 mrad from 2 s on.
    let moved: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
            if i > 0 && c[0].parse::<f64>().unwrap() >= 2.0 {
                c[1] = (c[1].parse::<f64>().unwrap() + 5e-3).to_string();
            }
            c.join(",") + "\n"
        })
        .collect();
    std::fs::write(&base, moved).unwrap();
    let (code, j) = judged(&f, &out);
    assert_eq!(code, 1, "{j}");
    let v = &j["tests"][0]["verdicts"][0];
    assert!(v["actual"].as_str().unwrap().contains("lift_q"), "{v}");
    let t = v["violation"]["t_s"].as_f64().unwrap();
    // The largest excursion lies where the baseline was moved (from 2 s on).
    assert!(
        t >= 2.0 - 0.06,
        "the tube breaks where the baseline moved: {t}"
    );
    assert!(
        v["actual"].as_str().unwrap().contains("beyond the tube by"),
        "{v}"
    );
    let mut update = args.to_vec();
    update.push("--update-baselines");
    let (code, stdout, _) = run(&update);
    assert_eq!(code, 0, "{stdout}");
    assert!(stdout.contains("rewritten"), "{stdout}");
    assert_eq!(
        std::fs::read_to_string(&base).unwrap(),
        text,
        "the baseline as first written"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_users_own_controller_is_what_the_test_judges() {
    // Rule: a test's `controller` command closes the loop instead of the scene's: the Python
    // SFC of examples/python on the socket gives the built-in controller's telemetry byte for
    // byte on the same seed; a controller that never connects fails the run (exit 1, the
    // reason named), within the scene's connect timeout, without hanging the test.
    let d = tmp("external");
    let client = repo().join("examples/python/socket_client.py");
    let f = d.join("ext.toml");
    std::fs::write(
        &f,
        format!(
            "[test]\nname = \"ext\"\nseeds = 1\ncontroller = {{ command = [\"python3\", {:?}, \"{{address}}\", \"sfc\"] }}\n\n\
             [[expect]]\nname = \"max e_c\"\nsummary = \"e_c_max_m\"\nle = 0.16\n",
            client.display().to_string()
        ),
    )
    .unwrap();
    let out = d.join("out");
    let (code, stdout, stderr) =
        run(&["test", f.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let rec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("ext/runs/cases/000000.json")).unwrap(),
    )
    .unwrap();
    let seed = rec["seed"].as_u64().unwrap().to_string();
    let builtin = d.join("builtin");
    let o = boomlab(&[
        "run",
        "--seed",
        &seed,
        "--no-record",
        "--out",
        builtin.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(
        std::fs::read(builtin.join("telemetry.csv")).unwrap()
            == std::fs::read(out.join("ext/runs/cases/000000/telemetry.csv")).unwrap(),
        "the user's controller and the built-in one give the same telemetry"
    );
    // A controller that exits at once: the run gives up after its 1 s connect timeout.
    let g = d.join("gone.toml");
    std::fs::write(
        &g,
        "[test]\nname = \"gone\"\nset = [\"external.connect_timeout_s=1.0\"]\n\
         controller = { command = [\"python3\", \"-c\", \"pass\"] }\n\n\
         [[expect]]\nname = \"max e_c\"\nsummary = \"e_c_max_m\"\nle = 0.16\n",
    )
    .unwrap();
    let (code, stdout, _) = run(&["test", g.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("the run failed"), "{stdout}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_failing_seed_is_recorded_with_its_violation_marked() {
    // Rule: for a failed criterion the failing seed is run again with a Rerun recording whose
    // `events` carry a warning at the violation's simulated time naming the criterion; where
    // the pinned viewer is at hand (BOOMLAB_VIEWER, set by .ci/run), `rerun rrd print` shows it.
    let d = tmp("recorded");
    let f = test_file(
        &d,
        "recorded",
        "[[expect]]\nname = \"never moves\"\nalways = \"lift_qd\"\nwithin = [-0.01, 0.01]\n",
    );
    let (code, j) = judged(&f, &d.join("out"));
    assert_eq!(code, 1, "{j}");
    let t = &j["tests"][0];
    let seed = t["verdicts"][0]["failing_seeds"][0][0].as_u64().unwrap();
    let rec = &t["recordings"][0];
    assert_eq!(rec["seed"].as_u64(), Some(seed), "{t}");
    let rrd = PathBuf::from(rec["rrd"].as_str().unwrap());
    assert!(
        std::fs::metadata(&rrd)
            .map(|m| m.len() > 10_000)
            .unwrap_or(false),
        "{rrd:?}"
    );
    if let Ok(viewer) = std::env::var("BOOMLAB_VIEWER") {
        let o = std::process::Command::new(viewer)
            .args(["rrd", "print", "-vvv"])
            .arg(&rrd)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains("[WARN]") && text.contains("never moves"),
            "no marker in the recording"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}
