//! Rule: `boomlab sweep` gives the same tables, byte for byte, for any --jobs, after a resume
//! (SIGKILL or SIGINT mid-sweep), and from merged shards; it refuses bad sweep files, shards and
//! folders with one line and exit 2 before anything runs; a full disk stops it with its
//! finished cases valid and resumable; the shipped sweeps run (reduced).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{assert_bad_input, boomlab};

/// `boomlab sweep merge DIRS… --out OUT`.
fn merge(dirs: &[&Path], out: &Path) -> Output {
    let mut a = vec!["sweep", "merge"];
    a.extend(dirs.iter().map(|d| s(d)));
    a.extend(["--out", s(out)]);
    boomlab(&a)
}

fn ok(args: &[&str]) -> String {
    let o = boomlab(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("boomlab-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A sweep of short path runs (3 s of the default scene's path at 0.6 s a segment): supply
/// pressure × Kp scale, `seeds` seeds each; `extra` goes into the [sweep] table.
fn small_sweep(dir: &Path, seeds: usize, extra: &str) -> PathBuf {
    let scene = common::scene_path("hiab_path_sfc_mems.toml");
    let text = format!(
        r#"[sweep]
name = "small"
scene = "{}"
seed = 5
seeds_per_point = {seeds}
set = ["duration_s=3.0", "path.segment_s=0.6", "path.start_s=0.2"]
metrics = ["e_c_max_m", "joints.*.q_err_rms_rad", "stable"]
{extra}

[parameters]
"hydraulics.supply_pressure_pa" = {{ linspace = [15e6, 20e6, 3] }}
"control.kp_scale" = [0.8, 1.0]
"#,
        scene.display()
    );
    let p = dir.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn assert_same_tables(a: &Path, b: &Path) {
    for f in ["results.csv", "points.csv", "sweep.json"] {
        assert_eq!(read(&a.join(f)), read(&b.join(f)), "{f} differs");
    }
}

// Rule: --jobs 1 and --jobs 2 give byte-identical tables; every case has its own seed from
// the documented rule, the grid is row-major (first parameter slowest), and points.csv's
// interval is Student's t at n − 1 degrees of freedom.
#[test]
fn jobs_one_and_two_give_identical_tables() {
    let d = tmp("jobs");
    let f = small_sweep(&d, 3, "");
    let (a, b) = (d.join("a"), d.join("b"));
    ok(&["sweep", s(&f), "--out", s(&a), "--jobs", "1"]);
    ok(&["sweep", s(&f), "--out", s(&b), "--jobs", "2"]);
    assert_same_tables(&a, &b);
    let results = read(&a.join("results.csv"));
    let rows: Vec<Vec<&str>> = results.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(
        rows[0],
        [
            "id",
            "point",
            "seed",
            "hydraulics.supply_pressure_pa",
            "control.kp_scale",
            "e_c_max_m",
            "joints.lift.q_err_rms_rad",
            "joints.tilt.q_err_rms_rad",
            "stable",
            "status",
            "error"
        ]
    );
    assert_eq!(rows.len(), 1 + 18);
    let seeds: std::collections::BTreeSet<&str> = rows[1..].iter().map(|r| r[2]).collect();
    assert_eq!(seeds.len(), 18, "every case its own seed");
    // Case 17 = point 5 (pressure 20 MPa, Kp scale 1.0), repetition 2.
    assert_eq!(
        &rows[18][..5],
        ["17", "5", rows[18][2], "20000000.0", "1.0"]
    );
    assert_eq!(rows[4][3], "15000000.0");
    assert_eq!(rows[4][4], "1.0");
    assert!(rows[1..].iter().all(|r| r[9] == "ok"), "{results}");
    // A reader that stops early ends the listing quietly (no panic on the broken pipe): 18,000
    // cases list well past a pipe's buffer.
    let big = d.join("big");
    std::fs::create_dir_all(&big).unwrap();
    let f_big = small_sweep(&big, 3000, "");
    let piped = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "'{}' sweep '{}' --dry-run | head -n 1",
            common::boomlab_bin().display(),
            f_big.display()
        ))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&piped.stderr);
    assert!(!e.contains("panicked") && !e.contains("Broken pipe"), "{e}");
    assert_eq!(String::from_utf8_lossy(&piped.stdout).lines().count(), 1);
    // The dry run lists the same case numbers and seeds.
    let listing = ok(&["sweep", s(&f), "--dry-run"]);
    let line17 = listing.lines().find(|l| l.starts_with("17\t")).unwrap();
    assert!(
        line17.starts_with(&format!("17\t5\t{}\t", rows[18][2])),
        "{line17}"
    );
    // points.csv: mean ± t(0.975, 2) sd/√3 with t = 4.302653 for the three seeds of point 0.
    let points = read(&a.join("points.csv"));
    let head: Vec<&str> = points.lines().next().unwrap().split(',').collect();
    let p0: Vec<&str> = points.lines().nth(1).unwrap().split(',').collect();
    let col = |name: &str| {
        p0[head.iter().position(|h| *h == name).unwrap()]
            .parse::<f64>()
            .unwrap()
    };
    let x: Vec<f64> = rows[1..4].iter().map(|r| r[5].parse().unwrap()).collect();
    let mean = x.iter().sum::<f64>() / 3.0;
    let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / 2.0).sqrt();
    assert!((col("e_c_max_m.mean") - mean).abs() <= 1e-15 * mean);
    assert!((col("e_c_max_m.sd") - sd).abs() <= 1e-9 * sd);
    let half = col("e_c_max_m.ci95_hi") - col("e_c_max_m.mean");
    assert!(
        (half / (sd / 3f64.sqrt()) - 4.302653).abs() < 1e-5,
        "{half}"
    );
    assert_eq!(col("cases"), 3.0);
}

/// Starts a sweep and waits until `n` case records exist (or it ends).
fn start_and_wait(f: &Path, out: &Path, n: usize) -> std::process::Child {
    let mut child = Command::new(common::boomlab_bin())
        .args(["sweep", s(f), "--out", s(out), "--jobs", "2"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        let done = std::fs::read_dir(out.join("cases"))
            .map(|d| {
                d.filter(|e| {
                    e.as_ref()
                        .is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".json"))
                })
                .count()
            })
            .unwrap_or(0);
        if done >= n || child.try_wait().unwrap().is_some() {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

fn signal(child: &std::process::Child, sig: &str) {
    let st = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

// Rule: a sweep killed with SIGKILL after some cases, then run again on its folder, runs only
// the missing cases and ends with the same tables as an uninterrupted run.
#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_result() {
    let d = tmp("kill");
    let f = small_sweep(&d, 6, "");
    let (full, cut) = (d.join("full"), d.join("cut"));
    ok(&["sweep", s(&f), "--out", s(&full), "--jobs", "2"]);
    let mut child = start_and_wait(&f, &cut, 4);
    signal(&child, "-KILL");
    let _ = child.wait();
    let before = std::fs::read_dir(cut.join("cases")).unwrap().count();
    assert!(
        before < 36,
        "the sweep had finished before the kill ({before} records)"
    );
    let msg = ok(&["sweep", s(&f), "--out", s(&cut), "--jobs", "2"]);
    assert!(msg.contains("resumed"), "{msg}");
    assert_same_tables(&full, &cut);
    assert_eq!(read(&full.join("timing.csv")).lines().count(), 37);
}

// Rule: SIGINT stops taking cases: exit 130, valid tables holding only finished cases (each
// row complete), and the same command finishes the sweep to the uninterrupted result.
#[test]
fn sigint_stops_taking_cases_and_leaves_valid_tables() {
    let d = tmp("int");
    let f = small_sweep(&d, 6, "");
    let (full, cut) = (d.join("full"), d.join("cut"));
    ok(&["sweep", s(&f), "--out", s(&full), "--jobs", "1"]);
    let child = start_and_wait(&f, &cut, 3);
    signal(&child, "-INT");
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{e}");
    assert!(e.contains("interrupted"), "{e}");
    let partial = read(&cut.join("results.csv"));
    let n = partial.lines().count() - 1;
    assert!((3..36).contains(&n), "{n} rows");
    let width = partial.lines().next().unwrap().split(',').count();
    assert!(partial.lines().all(|l| l.split(',').count() == width));
    ok(&["sweep", s(&f), "--out", s(&cut)]);
    assert_same_tables(&full, &cut);
}

// Rule: three shards merged give the one-machine tables; merge refuses a missing shard, a
// case twice, shards of another sweep or another version, naming which.
#[test]
fn merged_shards_equal_a_one_machine_run() {
    let d = tmp("shards");
    let f = small_sweep(&d, 2, "");
    let one = d.join("one");
    ok(&["sweep", s(&f), "--out", s(&one)]);
    let shard = |i: usize| d.join(format!("shard_{i}"));
    for i in 0..3 {
        ok(&[
            "sweep",
            s(&f),
            "--shard",
            &format!("{i}/3"),
            "--out",
            s(&shard(i)),
            "--jobs",
            "1",
        ]);
    }
    let merged = d.join("merged");
    ok(&[
        "sweep",
        "merge",
        s(&shard(0)),
        s(&shard(1)),
        s(&shard(2)),
        "--out",
        s(&merged),
    ]);
    assert_same_tables(&one, &merged);
    // A shard short.
    assert_bad_input(
        &merge(&[&shard(0), &shard(1)], &d.join("m2")),
        &["4 of 12 cases are missing", "2, 5, 8, 11"],
    );
    // A case twice (a copy of shard 0), and shards cut with different counts.
    let copy = d.join("copy_0");
    assert!(Command::new("cp")
        .args(["-r", s(&shard(0)), s(&copy)])
        .status()
        .unwrap()
        .success());
    assert_bad_input(
        &merge(&[&shard(0), &shard(1), &shard(2), &copy], &d.join("m3")),
        &["case 0 is also in", "shard_0"],
    );
    assert_bad_input(
        &merge(&[&shard(0), &one], &d.join("m3")),
        &["different counts (1, 3)"],
    );
    // Another sweep (another seed) and another version.
    let g = d.join("other.toml");
    std::fs::write(&g, read(&f).replace("seed = 5", "seed = 6")).unwrap();
    let other = d.join("other");
    ok(&["sweep", s(&g), "--shard", "2/3", "--out", s(&other)]);
    assert_bad_input(
        &merge(&[&shard(0), &shard(1), &other], &d.join("m4")),
        &["other", "another sweep", "fingerprint"],
    );
    let old = d.join("old");
    std::fs::create_dir_all(old.join("cases")).unwrap();
    let manifest = read(&shard(2).join("sweep.json")).replace(
        &format!("\"boomlab_version\": \"{}\"", env!("CARGO_PKG_VERSION")),
        "\"boomlab_version\": \"0.0.1\"",
    );
    std::fs::write(old.join("sweep.json"), manifest).unwrap();
    assert_bad_input(
        &merge(&[&shard(0), &shard(1), &old], &d.join("m5")),
        &["another boomlab version", "0.0.1"],
    );
}

// Rule: bad sweep files, flags and folders are refused before anything runs: exit 2, one
// line naming the file and the parameter, value, field or folder.
#[test]
fn bad_sweeps_are_refused_with_one_line() {
    let d = tmp("bad");
    let scene = common::scene_path("hiab_path_sfc_mems.toml");
    let write = |name: &str, body: &str| {
        let p = d.join(name);
        std::fs::write(
            &p,
            format!(
                "[sweep]\nscene = \"{}\"\nseed = 1\nmetrics = [\"e_c_max_m\"]\n{body}",
                scene.display()
            ),
        )
        .unwrap();
        p
    };
    let cases: &[(&str, &str, &[&str])] = &[
        ("unknown_field.toml", "colour = 1\n", &["unknown_field.toml", "colour"]),
        ("not_toml.toml", "[parameters\n", &["not_toml.toml", "not valid TOML"]),
        (
            "unknown_key.toml",
            "[parameters]\n\"hydraulics.supply_pressur_pa\" = [1e7]\n",
            &["parameter `hydraulics.supply_pressur_pa` = 10000000.0", "supply_pressur_pa"],
        ),
        (
            "refused.toml",
            "[parameters]\n\"hydraulics.supply_pressure_pa\" = [15e6, -1.0]\n",
            &["parameter `hydraulics.supply_pressure_pa` = -1.0", "supply_pressure_pa"],
        ),
        (
            "empty_range.toml",
            "[parameters]\n\"control.kp_scale\" = { linspace = [1.0, 2.0, 0] }\n",
            &["control.kp_scale", "empty range"],
        ),
        ("empty_list.toml", "[parameters]\n\"control.kp_scale\" = []\n", &["control.kp_scale", "empty"]),
        (
            "bad_uniform.toml",
            "design = \"random\"\nsamples = 4\n[parameters]\n\"control.kp_scale\" = { uniform = [2.0, 1.0] }\n",
            &["control.kp_scale", "from < to"],
        ),
        (
            "grid_dist.toml",
            "[parameters]\n\"control.kp_scale\" = { normal = [1.0, 0.1] }\n",
            &["control.kp_scale", "random"],
        ),
        (
            "seed_param.toml",
            "[parameters]\nseed = [1, 2]\n",
            &["parameter `seed`", "seeds_per_point"],
        ),
        ("no_samples.toml", "design = \"lhs\"\n", &["sweep.samples"]),
    ];
    for (name, body, want) in cases {
        let p = write(name, body);
        assert_bad_input(&boomlab(&["check", s(&p)]), want);
        assert_bad_input(
            &boomlab(&["sweep", s(&p), "--out", s(&d.join("never"))]),
            want,
        );
        assert!(!d.join("never").exists(), "{name}: nothing runs");
    }
    // A metric with the name of a fixed column.
    let p = d.join("metric.toml");
    std::fs::write(
        &p,
        read(&write("m.toml", "")).replace("[\"e_c_max_m\"]", "[\"status\"]"),
    )
    .unwrap();
    assert_bad_input(&boomlab(&["check", s(&p)]), &["sweep.metrics", "status"]);
    // Flags and folders.
    let f = small_sweep(&d, 1, "");
    assert_bad_input(
        &boomlab(&["sweep", s(&f), "--shard", "3/3"]),
        &["--shard", "out of range"],
    );
    assert_bad_input(&boomlab(&["sweep", s(&f), "--shard", "x"]), &["--shard"]);
    assert_bad_input(&boomlab(&["sweep", s(&f), "--keep", "some"]), &["--keep"]);
    assert_bad_input(
        &boomlab(&["sweep", s(&f), "--reduced"]),
        &["small.toml", "[reduced]"],
    );
    let other = d.join("from_other");
    let g = d.join("g.toml");
    std::fs::write(&g, read(&f).replace("seed = 5", "seed = 9")).unwrap();
    ok(&["sweep", s(&g), "--out", s(&other), "--dry-run"]);
    ok(&["sweep", s(&g), "--shard", "0/6", "--out", s(&other)]);
    assert_bad_input(
        &boomlab(&["sweep", s(&f), "--shard", "0/6", "--out", s(&other)]),
        &["from_other", "another sweep"],
    );
    let stranger = d.join("stranger");
    std::fs::create_dir_all(&stranger).unwrap();
    std::fs::write(stranger.join("notes.txt"), "mine").unwrap();
    assert_bad_input(
        &boomlab(&["sweep", s(&f), "--out", s(&stranger)]),
        &["stranger", "not empty"],
    );
    // A metric that names no field of the result stops the sweep at its first case.
    let typo = d.join("typo.toml");
    std::fs::write(&typo, read(&f).replace("\"stable\"]", "\"stabel\"]")).unwrap();
    assert_bad_input(
        &boomlab(&["sweep", s(&typo), "--out", s(&d.join("typo"))]),
        &["stabel", "e_c_max_m"],
    );
}

// Rule: a disk that fills mid-sweep stops it with one line naming the file (exit 1), the
// records already written stay valid, and the folder, once there is room, resumes to the
// uninterrupted result. (A 64 kB tmpfs holds the first few records of about 5 kB.)
#[test]
fn a_full_disk_stops_the_sweep_and_its_cases_resume() {
    let d = tmp("full");
    let f = small_sweep(&d, 4, "");
    let whole = d.join("whole");
    ok(&["sweep", s(&f), "--out", s(&whole), "--jobs", "1"]);
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let m = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs", s(&mnt)])
        .status()
        .unwrap();
    assert!(m.success(), "this test needs to mount a small tmpfs (root)");
    let out = mnt.join("sweep");
    let o = boomlab(&["sweep", s(&f), "--out", s(&out), "--jobs", "1"]);
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    // Copy what survived to a disk with room before unmounting.
    let saved = d.join("saved");
    let cp = Command::new("cp")
        .args(["-r", s(&out), s(&saved)])
        .status()
        .unwrap();
    let _ = Command::new("umount").arg(s(&mnt)).status();
    assert!(cp.success());
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("No space left on device") && e.contains("sweep"),
        "{e}"
    );
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    let kept = std::fs::read_dir(saved.join("cases")).unwrap().count();
    assert!((1..24).contains(&kept), "{kept} records");
    for entry in std::fs::read_dir(saved.join("cases")).unwrap() {
        let p = entry.unwrap().path();
        let v: serde_json::Value = serde_json::from_str(&read(&p)).unwrap();
        assert_eq!(v["status"], "ok", "{}", p.display());
    }
    ok(&["sweep", s(&f), "--out", s(&saved), "--jobs", "1"]);
    assert_same_tables(&whole, &saved);
}

// Rule: the shipped sweep files check and run in their reduced form, and their figures are
// SVGs with the axis labels and units.
#[test]
fn the_shipped_sweeps_run_reduced_and_plot() {
    let d = tmp("shipped");
    let dir = common::repo().join("scenes/sweeps");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "compare_20_seeds.toml",
            "hiab_claims.toml",
            "p_limit_supply_payload.toml",
            "sfc_envelope.toml"
        ]
    );
    for n in &names {
        let out = d.join(n.trim_end_matches(".toml"));
        let msg = ok(&["sweep", s(&dir.join(n)), "--reduced", "--out", s(&out)]);
        assert!(msg.contains("0 failed"), "{n}: {msg}");
    }
    // The claims study: an admissible machine (Table I within tolerance) is tuned and has its
    // claims measured, an inadmissible one is identified only.
    let mut rd = csv::Reader::from_path(d.join("hiab_claims/results.csv")).unwrap();
    let head = rd.headers().unwrap().clone();
    let at = |n: &str| head.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        let admissible = &r[at("admissible")] == "true";
        assert_eq!(admissible, !r[at("p_kp_limit_min")].is_empty(), "{r:?}");
        assert_eq!(
            admissible,
            !r[at("margins.c1_sfc_cut_mems")].is_empty(),
            "{r:?}"
        );
    }
    let svg = |args: &[&str], file: &str, want: &[&str]| {
        let out = d.join(file);
        let mut a = vec!["sweep", "plot"];
        a.extend_from_slice(args);
        a.extend(["--out", s(&out)]);
        ok(&a);
        let text = read(&out);
        assert!(text.starts_with("<svg"), "{file}");
        for w in want {
            assert!(text.contains(w), "{file}: expected `{w}`");
        }
        text
    };
    let env = d.join("sfc_envelope");
    let heat = svg(
        &[
            s(&env),
            "--x",
            "control.kp_scale",
            "--y",
            "ka",
            "--metric",
            "e_c_max_m",
            "--where",
            "estimation.feedback=mems",
        ],
        "heat.svg",
        &["control.kp_scale", "ka", "e_c_max_m (m)"],
    );
    assert!(
        heat.matches("<rect").count() >= 4 + 60,
        "four cells and the colour bar"
    );
    let plim = d.join("p_limit_supply_payload");
    svg(
        &[
            s(&plim),
            "--x",
            "hydraulics.supply_pressure_pa",
            "--metric",
            "encoder.lift.p_kp_limit",
        ],
        "line.svg",
        &[
            "hydraulics.supply_pressure_pa (MPa)",
            "links.payload.mass_kg = 600.0",
            "<polyline",
        ],
    );
    let cmp = d.join("compare_20_seeds");
    svg(
        &[s(&cmp), "--metric", "*.e_c_max_m"],
        "intervals.svg",
        &["p_encoder", "sfc_mems"],
    );
    assert_bad_input(
        &boomlab(&[
            "sweep",
            "plot",
            s(&env),
            "--x",
            "control.kp_scale",
            "--y",
            "ka",
            "--metric",
            "e_c_max_m",
        ]),
        &["estimation.feedback", "--where"],
    );
    assert_bad_input(
        &boomlab(&[
            "sweep",
            "plot",
            s(&env),
            "--x",
            "kp",
            "--metric",
            "e_c_max_m",
        ]),
        &["`kp` is not a parameter"],
    );
}

// Rule: --emit slurm writes an array job of N tasks, each running shard $SLURM_ARRAY_TASK_ID/N
// into its own folder with absolute paths (tests/slurm/one_node.sh runs it on a real Slurm).
#[test]
fn emit_slurm_writes_an_array_job() {
    let d = tmp("emit");
    let f = small_sweep(&d, 1, "");
    let out = d.join("cluster");
    let script = ok(&[
        "sweep",
        s(&f),
        "--emit",
        "slurm",
        "--tasks",
        "5",
        "--cpus-per-task",
        "2",
        "--mem",
        "1G",
        "--out",
        s(&out),
    ]);
    for want in [
        "#!/bin/bash",
        "#SBATCH --array=0-4",
        "#SBATCH --cpus-per-task=2",
        "#SBATCH --mem=1G",
        "--shard \"${SLURM_ARRAY_TASK_ID}/5\"",
        "shard_${SLURM_ARRAY_TASK_ID}",
        &format!("'{}'", f.display()),
        "sweep merge",
    ] {
        assert!(script.contains(want), "expected `{want}` in:\n{script}");
    }
    assert!(out.is_dir(), "the log folder exists before sbatch");
}

// Rule: a case that blows up is a `failed` row with its error (the time and the cause), its
// partial summary's metrics kept, and left out of its point's statistics; the sweep goes on
// and exits 0.
#[test]
fn a_blown_up_case_is_a_failed_row_not_the_end_of_the_sweep() {
    let d = tmp("blowup");
    let scene = common::scene_path("hiab_passive_swing.toml");
    let f = d.join("blowup.toml");
    std::fs::write(
        &f,
        format!(
            "[sweep]\nscene = \"{}\"\nseed = 1\nseeds_per_point = 2\nmetrics = [\"sim_time_s\", \"joints.lift.qd_max_abs_rad_s\"]\n[parameters]\n\"physics.gravity_m_s2\" = [3000.0, 9.81]\n",
            scene.display()
        ),
    )
    .unwrap();
    let out = d.join("out");
    let msg = ok(&["sweep", s(&f), "--out", s(&out)]);
    assert!(msg.contains("2 failed"), "{msg}");
    let mut rd = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let head = rd.headers().unwrap().clone();
    let at = |n: &str| head.iter().position(|h| h == n).unwrap();
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    for r in &rows[..2] {
        assert_eq!(&r[at("status")], "failed");
        assert!(
            r[at("error")].starts_with("t = ") && r[at("error")].contains("blow-up"),
            "{:?}",
            r
        );
        let t: f64 = r[at("sim_time_s")].parse().unwrap();
        assert!(t > 0.0, "the partial summary's metrics are kept");
    }
    for r in &rows[2..] {
        assert_eq!((&r[at("status")], &r[at("error")]), ("ok", ""));
    }
    let points = read(&out.join("points.csv"));
    let p: Vec<Vec<&str>> = points.lines().map(|l| l.split(',').collect()).collect();
    let c = |n: &str| p[0].iter().position(|h| *h == n).unwrap();
    assert_eq!(
        (p[1][c("cases")], p[1][c("ok")], p[1][c("sim_time_s.mean")]),
        ("2", "0", "")
    );
    assert_eq!((p[2][c("cases")], p[2][c("ok")]), ("2", "2"));
}

// Rule: `--keep telemetry` adds each case's telemetry.csv, sensors.csv and summary.json under
// cases/<id>/ and leaves the tables as `--keep summary` writes them; no progress bar is drawn
// when stderr is not a terminal; `--keep` is refused for an experiment without run files.
#[test]
fn keep_telemetry_adds_the_run_files_and_leaves_the_tables() {
    let d = tmp("keep");
    let f = small_sweep(&d, 1, "");
    let (plain, kept) = (d.join("plain"), d.join("kept"));
    let o = boomlab(&["sweep", s(&f), "--out", s(&plain)]);
    assert!(o.status.success());
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    ok(&["sweep", s(&f), "--out", s(&kept), "--keep", "telemetry"]);
    assert_same_tables(&plain, &kept);
    for id in 0..6 {
        let case = kept.join(format!("cases/{id:06}"));
        for file in ["telemetry.csv", "sensors.csv", "summary.json"] {
            assert!(case.join(file).is_file(), "{}/{file}", case.display());
        }
        let rows = read(&case.join("telemetry.csv")).lines().count();
        assert_eq!(rows, 1 + 1500, "3 s at 500 Hz and a header");
    }
    assert!(!plain.join("cases/000000").exists());
    let cmp = common::repo().join("scenes/sweeps/compare_20_seeds.toml");
    assert_bad_input(
        &boomlab(&[
            "sweep",
            s(&cmp),
            "--reduced",
            "--keep",
            "all",
            "--out",
            s(&d.join("c")),
        ]),
        &["--keep", "compare"],
    );
}

// Rule: the fingerprint covers the base scene's machine: a URDF edited between two runs into
// one folder makes it another sweep's folder (refused), not a silent mix of two machines.
#[test]
fn an_edited_machine_makes_another_sweep() {
    let d = tmp("urdf");
    std::fs::create_dir_all(d.join("urdf")).unwrap();
    std::fs::create_dir_all(d.join("scenes")).unwrap();
    let urdf = d.join("urdf/hiab031.urdf");
    std::fs::copy(common::repo().join("urdf/hiab031.urdf"), &urdf).unwrap();
    std::fs::copy(
        common::scene_path("hiab_path_sfc_mems.toml"),
        d.join("scenes/base.toml"),
    )
    .unwrap();
    let f = d.join("scenes/s.toml");
    std::fs::write(
        &f,
        "[sweep]\nscene = \"base.toml\"\nseed = 1\nset = [\"duration_s=3.0\", \"path.segment_s=0.6\", \"path.start_s=0.2\"]\nmetrics = [\"e_c_max_m\"]\n",
    )
    .unwrap();
    let out = d.join("out");
    ok(&["sweep", s(&f), "--out", s(&out)]);
    ok(&["sweep", s(&f), "--out", s(&out)]);
    let text = read(&urdf).replace("<mass value=\"475\"/>", "<mass value=\"400\"/>");
    std::fs::write(&urdf, text).unwrap();
    assert_bad_input(
        &boomlab(&["sweep", s(&f), "--out", s(&out)]),
        &["another sweep"],
    );
}
