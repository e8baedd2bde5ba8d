//! Rule: `boomlab run` on the default scene with random but type-correct values of its keys
//! (pressures, masses, rates, gains, chip and valve figures; far outside the sensible range,
//! zero and negative too) exits 0, 1 or 2 only, never with a panic or an abort, within 60 s;
//! and a run that says `ok` has no NaN or infinity in its telemetry or summary. 48 cases from a
//! fixed seed (the same every time), each setting 1 to 4 keys.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A number from a mix of sensible scales and extremes: log-uniform over 1e-12 … 1e12, either
/// sign, or one of the edge values.
fn wild(rng: &mut ChaCha8Rng) -> f64 {
    match rng.random_range(0..10) {
        0 => 0.0,
        1 => -1.0,
        2 => 1e300,
        3 => f64::MIN_POSITIVE,
        _ => {
            let mag = 10f64.powf(rng.random_range(-12.0..12.0));
            if rng.random_bool(0.2) {
                -mag
            } else {
                mag
            }
        }
    }
}

/// A key and a value of its type.
fn pick(rng: &mut ChaCha8Rng) -> String {
    const FLOATS: &[&str] = &[
        "hydraulics.supply_pressure_pa",
        "hydraulics.tank_pressure_pa",
        "hydraulics.relief_pressure_pa",
        "hydraulics.bulk_modulus_pa",
        "hydraulics.air_knee_pa",
        "hydraulics.min_bulk_fraction",
        "hydraulics.initial_low_pressure_pa",
        "hydraulics.ripple_fraction",
        "links.payload.mass_kg",
        "links.link2.mass_kg",
        "actuators.lift.cylinder.bore_m",
        "actuators.tilt.cylinder.stroke_m",
        "actuators.lift.cylinder.dead_volume_a_m3",
        "actuators.tilt.cylinder.leakage_m3_s_pa",
        "actuators.lift.cylinder.valve.bandwidth_hz",
        "actuators.lift.cylinder.valve.overlap",
        "actuators.tilt.cylinder.valve.null_leakage_m3_s_pa",
        "actuators.tilt.cylinder.friction.coulomb_n",
        "actuators.lift.cylinder.friction.stribeck_velocity_m_s",
        "control.kp.lift",
        "control.ka.tilt",
        "control.kv.lift",
        "control.kp_scale",
        "sensors.accel.noise_density",
        "sensors.gyro.bandwidth_hz",
        "sensors.accel.range",
        "sensors.latency_s",
        "sensors.latency_jitter_s",
        "estimation.gma_gamma",
        "estimation.dead_zone_rad_s2",
        "estimation.complementary_tau_s",
        "estimation.bias_calibration_s",
        "physics.gravity_m_s2",
        "initial.positions.lift",
    ];
    match rng.random_range(0..10) {
        // Rates: values a run can afford (the physics rate bounds the work), some invalid.
        0 => {
            let hz = [0.0, -500.0, 7.0, 100.0, 250.0, 500.0, 1000.0, 333.3, 2000.0];
            format!("rates.control_hz={}", hz[rng.random_range(0..hz.len())])
        }
        1 => {
            let hz = [0.0, 1.0, 499.0, 500.0, 1000.0, 5000.0];
            format!("rates.physics_hz={}", hz[rng.random_range(0..hz.len())])
        }
        2 => format!("rates.hydraulic_substeps={}", rng.random_range(0..12)),
        _ => format!(
            "{}={:e}",
            FLOATS[rng.random_range(0..FLOATS.len())],
            wild(rng)
        ),
    }
}

fn no_nan_in_csv(path: &std::path::Path) -> Result<(), String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| e.to_string())?;
    for (k, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| e.to_string())?;
        for v in rec.iter() {
            let x: f64 = v
                .parse()
                .map_err(|_| format!("row {k}: `{v}` is not a number"))?;
            if !x.is_finite() {
                return Err(format!("row {k}: {v}"));
            }
        }
    }
    Ok(())
}

/// The path of a null other than the fields that are null by design, if any.
fn null_number(v: &serde_json::Value, path: &str) -> Option<String> {
    const MAY_BE_NULL: &[&str] = &[
        "error",
        "end_s",
        "flagged_at_s",
        "flagged_by",
        "detection_delay_s",
    ];
    match v {
        serde_json::Value::Null => {
            let key = path.rsplit('.').next().unwrap_or("");
            (!MAY_BE_NULL.contains(&key)).then(|| path.to_string())
        }
        serde_json::Value::Object(m) => m
            .iter()
            .find_map(|(k, x)| null_number(x, &format!("{path}.{k}"))),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| null_number(x, &format!("{path}[{i}]"))),
        _ => None,
    }
}

#[test]
fn random_scene_values_exit_0_1_or_2_and_ok_runs_are_finite() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let dir = std::env::temp_dir().join(format!("boomlab_prop_{}", std::process::id()));
    let mut codes = [0usize; 3];
    for case in 0..48 {
        let sets: Vec<String> = (0..rng.random_range(1..=4))
            .map(|_| pick(&mut rng))
            .collect();
        let out = dir.join(format!("{case}"));
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_boomlab"));
        cmd.args(["run", "--no-record", "--out"]).arg(&out);
        for s in &sets {
            cmd.args(["--set", s]);
        }
        let mut child = cmd
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t0 = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if t0.elapsed() > Duration::from_secs(60) {
                let _ = child.kill();
                panic!("case {case} {sets:?}: still running after 60 s");
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        assert!(
            matches!(code, Some(0..=2)),
            "case {case} {sets:?}: exit {code:?} (a signal if None)\n{err}"
        );
        assert!(!err.contains("panicked"), "case {case} {sets:?}: {err}");
        codes[code.unwrap() as usize] += 1;
        if code == Some(0) {
            let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
            assert!(
                summary.contains("\"status\": \"ok\""),
                "case {case}: {summary}"
            );
            // serde_json writes a NaN or an infinity as null: only these fields may be null.
            let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
            if let Some(path) = null_number(&v, "") {
                panic!("case {case} {sets:?}: summary.json {path} is null (NaN?)\n{summary}");
            }
            if let Err(e) = no_nan_in_csv(&out.join("telemetry.csv")) {
                panic!("case {case} {sets:?}: telemetry.csv {e}");
            }
        }
        let _ = std::fs::remove_dir_all(&out);
    }
    println!("exit 0 / 1 / 2: {codes:?}");
    // The generator reaches both runs and refusals (failed runs, exit 1, are rarer: the
    // validation refuses most values that would blow up).
    assert!(codes[0] > 0 && codes[2] > 0, "{codes:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
