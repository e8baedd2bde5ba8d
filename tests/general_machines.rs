//! Rule: the loader and loop are general, not HIAB code: a continuous-joint pendulum swings at
//! its textbook period, and a valve-driven prismatic cylinder (the linear drive URDF) extends at
//! the speed the orifice-flow balance predicts by hand.

mod common;

use boomlab::scene::{self, SceneSource};
use boomlab::sim::Sim;
use boomlab::telemetry::Recording;

fn run_text(dir: &std::path::Path, name: &str, text: &str) -> (Recording, Sim) {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    let (scene, model) =
        scene::load(&SceneSource::from_file(&p).unwrap(), &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut sim = Sim::new(&scene, model).unwrap();
    let mut rec = Recording::default();
    sim.run(&mut rec).unwrap();
    (rec, sim)
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("boomlab-gen-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_continuous_joint_pendulum_swings_at_its_textbook_period() {
    // A 2 kg rod-like body, COM 0.5 m below a continuous joint about x, I_c = 0.05 kg m²:
    // T = 2π √((I_c + m d²) / (m g d)) for small swings.
    let d = tmpdir("pendulum");
    std::fs::write(
        d.join("pendulum.urdf"),
        r#"<robot name="pendulum">
  <link name="world_frame"/>
  <joint name="hinge" type="continuous">
    <parent link="world_frame"/><child link="bob"/><axis xyz="1 0 0"/>
  </joint>
  <link name="bob">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
      <inertia ixx="0.05" iyy="0.05" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
</robot>"#,
    )
    .unwrap();
    let (rec, _) = run_text(
        &d,
        "pendulum.toml",
        r#"seed = 1
machine = "pendulum.urdf"
duration_s = 6.0
[rates]
physics_hz = 4000.0
[physics]
joint_limits = "off"
[initial.positions]
hinge = 0.02
[output]
tip_frame = "bob"
"#,
    );
    let (t, q) = (rec.column("t"), rec.column("hinge_q"));
    let ups: Vec<f64> = (1..q.len())
        .filter(|&k| q[k - 1] < 0.0 && q[k] >= 0.0)
        .map(|k| t[k - 1] + (t[k] - t[k - 1]) * (-q[k - 1]) / (q[k] - q[k - 1]))
        .collect();
    assert!(ups.len() >= 3);
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    let (m, dd, ic, g): (f64, f64, f64, f64) = (2.0, 0.5, 0.05, 9.81);
    let expect = 2.0 * std::f64::consts::PI * ((ic + m * dd * dd) / (m * g * dd)).sqrt();
    assert!(
        (period - expect).abs() / expect < 0.002,
        "period {period} s vs {expect} s"
    );
}

#[test]
fn a_valve_driven_prismatic_cylinder_extends_at_the_flow_balance_speed() {
    // Horizontal ø40/25 cylinder, valve at x: steady extension where
    //   Q_A = K x √(p_S − p_A) = A_A v,  Q_B = K x √(p_B − p_T) = A_B v,
    //   p_A A_A − p_B A_B = F_C + b v  (friction, no other load; Stribeck gone at this speed).
    let d = tmpdir("linear");
    let urdf = common::repo().join("urdf/linear_cylinder.urdf");
    let text = format!(
        r#"seed = 1
machine = "{}"
duration_s = 0.6
[initial.positions]
rod = 0.02
[actuators.rod.cylinder]
bore_m = 0.040
rod_m = 0.025
stroke_m = 0.25
[actuators.rod.cylinder.valve]
nominal_flow_m3_s = 5.0e-4   # 30 l/min (Parker VCD, Rybarczyk Sect. 5)
[[inputs.rod]]
kind = "constant"
value = 0.2
[output]
tip_frame = "rod_end"
"#,
        urdf.display()
    );
    let (rec, sim) = run_text(&d, "linear.toml", &text);
    let a = &sim.actuators()[0].act;
    let v_sim = {
        let (t, q) = (rec.column("t"), rec.column("rod_q"));
        let sel: Vec<usize> = (0..t.len()).filter(|&k| t[k] > 0.3).collect();
        (q[*sel.last().unwrap()] - q[sel[0]]) / (t[*sel.last().unwrap()] - t[sel[0]])
    };
    // Solve the balance for v by bisection.
    let (ps, pt) = (a.supply.supply_pressure_pa, a.supply.tank_pressure_pa);
    let kx = a.k_v * 0.2;
    let fr = &a.cyl.friction;
    let residual = |v: f64| {
        let pa = ps - (a.area_a_m2 * v / kx).powi(2);
        let pb = pt + (a.area_b_m2 * v / kx).powi(2);
        pa * a.area_a_m2 - pb * a.area_b_m2 - (fr.coulomb_n + fr.viscous_n_s_m * v)
    };
    let (mut lo, mut hi) = (1e-6, 2.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid
        } else {
            hi = mid
        }
    }
    let v_hand = 0.5 * (lo + hi);
    assert!(v_sim > 0.05, "the rod moves: {v_sim} m/s");
    assert!(
        (v_sim - v_hand).abs() / v_hand < 0.01,
        "simulated {v_sim} m/s, flow balance {v_hand} m/s"
    );
}
