//! Rule: on Rybarczyk's linear drive the rod runs open loop in position behind a model-based
//! PID, so its final position follows the supply pressure; the MEMS set-point compensation
//! (eq. 2, with the shipped calibration) brings it within 4 mm of the set point at every tested
//! pressure and set point, between the calibration points too.

mod common;

use boomlab::experiments::calibrate;
use boomlab::scene::SceneSource;

/// (final error from the reference sensor in m, the model's corrected set point in m).
fn final_error(scene: &str, sets: &[&str]) -> (f64, f64) {
    let (_, sim) = common::run(scene, sets);
    let d = sim.drive_outcome().expect("a drive scene");
    (d.ref_position_m - d.set_point_m, d.corrected_set_point_m)
}

#[test]
fn without_compensation_the_error_grows_as_the_pressure_leaves_the_nominal() {
    // Rule: the rod runs open loop in position, so its travel scales with its speed, ~√p0.
    for u in ["80", "110"] {
        let e = |p: &str| final_error(&format!("linear_comp_u{u}_p{p}_off.toml"), &[]).0;
        let (e5, e9, e11) = (e("5"), e("9"), e("11"));
        // Lower pressure: slower rod, it stops short; higher: it overshoots the set point.
        assert!(e5 < -0.015 && e11 > 0.004, "u {u}: {e5} {e9} {e11}");
        assert!(e5.abs() > 4.0 * e9.abs() && e11.abs() > 2.0 * e9.abs());
    }
}

#[test]
fn with_compensation_all_six_cases_end_within_four_millimetres() {
    // Rule (Rybarczyk Sect. 6): with eq. (2) the final error is at most 4 mm in all six cases.
    for u in ["80", "110"] {
        for p in ["5", "9", "11"] {
            let (e, x) = final_error(&format!("linear_comp_u{u}_p{p}_on.toml"), &[]);
            assert!(e.abs() <= 4e-3, "u {u} mm, p0 {p} MPa: {:.2} mm", e * 1e3);
            // The correction did act: the model's set point moved away from u.
            let u_m: f64 = u.parse::<f64>().unwrap() * 1e-3;
            if p != "9" {
                assert!((x - u_m).abs() > 3e-3, "x {x} for u {u_m}");
            }
        }
    }
}

#[test]
fn compensation_holds_between_the_calibration_points() {
    // Rule: the fitted c_a c_u interpolates: set points and pressures that were not calibrated
    // (calibrated: 80/95/110 mm, 5/7/9/11 MPa) also end within 4 mm.
    for (u, p) in [
        ("0.088", "6.5e6"),
        ("0.092", "8e6"),
        ("0.103", "6e6"),
        ("0.107", "10e6"),
    ] {
        let (e, _) = final_error(
            "linear_comp_u80_p5_on.toml",
            &[
                &format!("drive.set_point_m={u}"),
                &format!("hydraulics.supply_pressure_pa={p}"),
            ],
        );
        assert!(e.abs() <= 4e-3, "u {u} m, p0 {p} Pa: {:.2} mm", e * 1e3);
    }
}

#[test]
fn calibration_fits_the_moves_and_separates_the_pressures() {
    // Rule (Rybarczyk Table 2): h_b separates the pressures far beyond its scatter; the fitted
    // c_a c_u reproduces each move's needed set point within 4 mm.
    let src = SceneSource::from_file(&common::scene_path("linear_drive.toml")).unwrap();
    let cal = calibrate::calibrate(
        &src,
        &calibrate::CalibrationOptions {
            pressures_pa: vec![5e6, 7e6, 9e6, 11e6],
            set_points_m: vec![0.08, 0.11],
            repeats: 3,
            sets: vec![],
        },
    )
    .unwrap();
    assert_eq!(cal.moves.len(), 24);
    assert!(cal.max_fit_error_m < 4e-3, "{}", cal.max_fit_error_m);
    for u in [0.08, 0.11] {
        let hb: Vec<_> = cal.h_b.iter().filter(|s| s.set_point_m == u).collect();
        for w in hb.windows(2) {
            let gap = (w[1].mean - w[0].mean).abs();
            assert!(gap > 20.0 * (w[0].std + w[1].std), "{:?}", w);
        }
        // Type-A uncertainty is s_x / √n (the paper's u(x) = s_x / √10).
        assert!(hb
            .iter()
            .all(|s| (s.type_a - s.std / (s.n as f64).sqrt()).abs() < 1e-15));
    }
}

#[test]
fn a_calibration_that_cannot_determine_the_fit_is_refused() {
    // Rule: a cubic c_a needs four pressures and a linear c_u two set points.
    let src = SceneSource::from_file(&common::scene_path("linear_drive.toml")).unwrap();
    let e = calibrate::calibrate(
        &src,
        &calibrate::CalibrationOptions {
            pressures_pa: vec![9e6],
            set_points_m: vec![0.08],
            repeats: 1,
            sets: vec![],
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("4 distinct pressures"), "{e}");
}

#[test]
fn compensation_outside_the_calibrated_range_stops_the_run_instead_of_driving_to_the_stop() {
    // Rule: an h_b the calibration never saw (a chip mounted reversed) is not extrapolated.
    let (scene, model) = common::load(
        "linear_comp_u80_p9_on.toml",
        &[
            r#"sensors.mems=[{name="rod_accel", link="rod_accel", position_m=[0,0,0], rpy_rad=[0,0,3.14159265], axes=["ax"]}]"#,
        ],
    );
    let mut sim = boomlab::sim::Sim::new(&scene, model).unwrap();
    let e = sim
        .run(&mut boomlab::telemetry::NullSink)
        .unwrap_err()
        .to_string();
    assert!(e.contains("outside the calibrated range"), "{e}");
}

#[test]
fn bad_drive_input_is_refused_with_the_field_named() {
    // Rule: bad drive input is one line naming the field, exit 2, before anything runs.
    use std::process::Command;
    for (set, needle) in [
        ("drive.set_point_m=0.3", "drive.set_point_m"),
        ("drive.set_point_m=-0.01", "drive.set_point_m"),
        ("drive.valve_rating_pa=8e6", "drive.valve_rating_pa"),
        ("drive.accel_chip=\"nowhere\"", "drive.accel_chip"),
        ("drive.model.mass_kg=0", "drive.model.mass_kg"),
        (
            "drive.pid.proportional_band=0",
            "drive.pid.proportional_band",
        ),
        (
            "drive.model.flow_gain_m3_s=-1",
            "drive.model.flow_gain_m3_s",
        ),
        ("drive.model.stroke_m=0.05", "drive.model.stroke_m"),
        ("initial.positions.rod=0.06", "initial.positions.rod"),
    ] {
        let o = Command::new(common::boomlab_bin())
            .args(["check", "scenes/linear_drive.toml", "--set", set])
            .current_dir(common::repo())
            .output()
            .unwrap();
        common::assert_bad_input(&o, &[needle]);
    }
}
