//! Rule: the ideal MEMS readings are exact rigid-body kinematics: at rest an accelerometer in any
//! mounting orientation reads +g along the world's up direction (within 1 LSB once quantised), a
//! chip on a uniformly rotating link reads the centripetal ω²r toward the axis and the rate ω,
//! an angular acceleration adds the tangential α r; and each chip's noise is its own.

mod common;

use boomlab::model::kinematics::BodyMotion;
use boomlab::sensors::SensorSuite;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

const G: f64 = 9.81;

#[test]
fn at_rest_any_mounting_reads_plus_g_up_within_one_lsb() {
    // Six chips in odd orientations on link 1, quantised at 1/1800 g, otherwise ideal.
    let mut sets = vec![
        "inputs={}".to_string(),
        "duration_s=0.02".to_string(),
        "sensors.preset=\"ideal\"".to_string(),
        "sensors.accel.lsb=0.005448".to_string(),
    ];
    let rpys = [
        [0.0, 0.0, 0.0],
        [0.3, -1.1, 2.0],
        [3.1, 0.2, -0.7],
        [-1.5, 1.2, 0.4],
        [0.9, 0.9, 0.9],
        [2.2, -0.3, 1.7],
    ];
    let chips: Vec<String> = rpys
        .iter()
        .enumerate()
        .map(|(i, r)| {
            format!(
                "{{name = \"c{i}\", link = \"link1\", position_m = [0.0, 0.{}, 0.1], rpy_rad = [{}, {}, {}]}}",
                i + 2,
                r[0],
                r[1],
                r[2]
            )
        })
        .collect();
    sets.push(format!("sensors.mems=[{}]", chips.join(", ")));
    sets.push("estimation.estimators=[\"encoder\", \"truth\"]".into());
    let refs: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
    let (_, sim) = common::run("hiab_valve_steps.toml", &refs);
    let s = sim.sensors().unwrap();
    let lsb = 9.80665 / 1800.0;
    for (i, c) in s.chips.iter().enumerate() {
        let x_wb = sim.model().body_poses(sim.q())[c.body];
        let r_ws = x_wb.rotation * c.x_bs.rotation;
        let up_in_chip = r_ws.inverse() * Vector3::new(0.0, 0.0, G);
        for k in 0..3 {
            assert!(
                (s.measured[i][k] - up_in_chip[k]).abs() <= lsb,
                "chip c{i} axis {k}: {} vs {} (LSB {lsb})",
                s.measured[i][k],
                up_in_chip[k]
            );
        }
    }
}

#[test]
fn uniform_rotation_reads_centripetal_acceleration_and_the_rate() {
    // A link rotating at ω about world x through the origin; chip at r = 0.5 m along the link's y.
    let w = 2.0;
    let q = 0.7;
    let m = BodyMotion {
        x_wb: Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q),
        ),
        w_w: Vector3::new(w, 0.0, 0.0),
        dw_w: Vector3::zeros(),
        v_w: Vector3::zeros(),
        a_w: Vector3::zeros(),
    };
    let x_bs = Isometry3::translation(0.0, 0.5, 0.0);
    let no_gravity = Vector3::zeros();
    let (f, rate) = SensorSuite::ideal_reading(&x_bs, &m, &no_gravity);
    assert!(
        (f - Vector3::new(0.0, -w * w * 0.5, 0.0)).norm() < 1e-12,
        "{f}"
    );
    assert!((rate - Vector3::new(w, 0.0, 0.0)).norm() < 1e-12);
    // Adding α = 3 rad/s² adds the tangential α r along the chip's z; gravity adds +g up.
    let m = BodyMotion {
        dw_w: Vector3::new(3.0, 0.0, 0.0),
        ..m
    };
    let g = Vector3::new(0.0, 0.0, -G);
    let (f, _) = SensorSuite::ideal_reading(&x_bs, &m, &g);
    let up = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), q).inverse()
        * Vector3::new(0.0, 0.0, G);
    let expect = Vector3::new(0.0, -w * w * 0.5, 3.0 * 0.5) + up;
    assert!((f - expect).norm() < 1e-12, "{f} vs {expect}");
}

#[test]
fn adding_a_sensor_does_not_change_another_sensors_noise() {
    let (a, _) = common::run("hiab_valve_steps.toml", &["duration_s=1"]);
    let extra = "sensors.mems=[\
        {name = \"link1_p\", link = \"link1\", position_m = [0.0, 0.21, 0.23]},\
        {name = \"link1_p1\", link = \"link1\", position_m = [0.0, 1.33, 0.16], axes = [\"ay\", \"az\"]},\
        {name = \"extra\", link = \"link1\", position_m = [0.0, 0.8, 0.1]},\
        {name = \"link2_p\", link = \"link2\", position_m = [0.0, 0.24, 0.22]},\
        {name = \"link2_p1\", link = \"link2\", position_m = [0.0, 1.32, 0.145], axes = [\"ay\", \"az\"]}]";
    let (b, _) = common::run("hiab_valve_steps.toml", &["duration_s=1", extra]);
    let (sa, sb) = (a.sensors.unwrap(), b.sensors.unwrap());
    for col in ["link1_p_az", "link1_p_gx", "link2_p1_az", "lift_enc"] {
        assert_eq!(
            sa.column(col),
            sb.column(col),
            "{col} changed when a sensor was added"
        );
    }
    // And the noise is there: the measured value is not the ideal one.
    let (m, t) = (sa.column("link1_p_az"), sa.column("link1_p_az_true"));
    assert!(common::max_abs_diff(&m, &t) > 0.01);
}

#[test]
fn the_loops_body_frame_readings_equal_the_world_frame_formula_in_motion() {
    // Rule: the loop's ideal readings (each body's motion taken into its own axes once, the
    // multibody's poses) equal SensorSuite::ideal_reading on the model's kinematics at the same
    // q, q̇, q̈, to rounding (1e-9 m/s², 1e-12 rad/s), for tilted chips on both links while
    // both joints accelerate.
    let rpys = [[0.3, -1.1, 2.0], [3.1, 0.2, -0.7], [0.0, 0.0, 0.0]];
    let mut chips = Vec::new();
    for link in ["link1", "link2"] {
        for (i, r) in rpys.iter().enumerate() {
            chips.push(format!(
                "{{name = \"{link}_c{i}\", link = \"{link}\", position_m = [0.02, 0.{}, 0.1], rpy_rad = [{}, {}, {}]}}",
                i + 3,
                r[0],
                r[1],
                r[2]
            ));
        }
    }
    let sets = [
        "duration_s=0.7".to_string(),
        "sensors.preset=\"ideal\"".to_string(),
        format!("sensors.mems=[{}]", chips.join(", ")),
        "estimation.estimators=[\"encoder\", \"truth\"]".into(),
        // Both valves open from 0.5 s, so that at the end both links accelerate and turn.
        "inputs.tilt=[{kind = \"step\", t_s = 0.5, duration_s = 1.0, value = 0.3}]".into(),
    ];
    let refs: Vec<&str> = sets.iter().map(|s| s.as_str()).collect();
    let (_, sim) = common::run("hiab_valve_steps.toml", &refs);
    assert!(
        sim.qd().iter().all(|w| w.abs() > 0.01) && sim.qdd().iter().all(|a| a.abs() > 0.01),
        "both joints should move: qd {:?}, qdd {:?}",
        sim.qd(),
        sim.qdd()
    );
    let mut motions = Vec::new();
    sim.model()
        .body_motions_into(sim.q(), sim.qd(), sim.qdd(), &mut motions);
    let g = sim.gravity_w();
    let s = sim.sensors().unwrap();
    for (i, c) in s.chips.iter().enumerate() {
        let (f, w) = SensorSuite::ideal_reading(&c.x_bs, &motions[c.body], &g);
        for k in 0..3 {
            assert!(
                (s.ideal[i][k] - f[k]).abs() < 1e-9,
                "{} axis {k}: {} vs {}",
                c.spec.name,
                s.ideal[i][k],
                f[k]
            );
        }
        assert!((s.ideal[i][3] - w.x).abs() < 1e-12, "{} gx", c.spec.name);
    }
}
