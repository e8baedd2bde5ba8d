//! The fixed-rate loop that owns time.
//!
//! Each control tick (`rates.control_hz`) the valve commands are sampled and held (zero-order
//! hold) and one telemetry row is emitted with the state at the start of the tick. Inside the
//! tick, `physics_hz / control_hz` multibody steps run; before each, every cylinder reads its
//! length and rate from the anchor points, integrates its hydraulics over the step (RK4 substeps,
//! length moving at that rate) and applies its force equal and opposite on the two bodies. The
//! pressures are thus integrated with the velocities the multibody step started from, and the
//! multibody then moves under the new pressures: a symplectic-Euler-like coupling that adds no
//! artificial damping to the hydraulic-mechanical mode.

use nalgebra::{DMatrix, DVector, Point3, Vector3};

use crate::control::kinematics::Boom2;
use crate::control::{Controller, PathRef};
use crate::error::{Error, Result};
use crate::estimation::{self, Estimator, EstimatorInput, Feedback, JointEstimate};
use crate::hydraulics::{Actuator, ActuatorState, CylinderForce};
use crate::model::kinematics::BodyMotion;
use crate::model::{JointKind, MachineModel};
use crate::physics::{Physics, PhysicsOptions};
use crate::scene::{JointLimits, Scene, Signal};
use crate::sensors::SensorSuite;
use crate::telemetry::Sink;

/// Joint rates beyond this are a numerical blow-up, not a boom (rad/s or m/s).
pub const MAX_JOINT_RATE: f64 = 100.0;
/// Chamber pressures beyond this multiple of the relief setting are a blow-up.
pub const MAX_PRESSURE_OVER_RELIEF: f64 = 5.0;
/// A cylinder further than this beyond its stroke ends is a blow-up (m).
pub const MAX_OVERTRAVEL_M: f64 = 0.1;

/// A point fixed on a model body.
#[derive(Clone, Copy, Debug)]
pub struct BodyPoint {
    pub body: usize,
    pub p_b: Vector3<f64>,
}

/// One valve-controlled cylinder placed between two anchors.
#[derive(Clone, Debug)]
pub struct ActuatorSlot {
    pub name: String,
    pub joint: usize,
    pub act: Actuator,
    pub base: BodyPoint,
    pub rod: BodyPoint,
    pub signals: Vec<Signal>,
    pub state: ActuatorState,
    pub force: CylinderForce,
    /// Last command (normalised).
    pub u: f64,
    /// Pin-to-pin length (m) and its rate (m/s) at the last physics step.
    pub length_m: f64,
    pub rate_m_s: f64,
    /// World positions of the base and rod pins at the last physics step.
    pub p_base_w: Vector3<f64>,
    pub p_rod_w: Vector3<f64>,
    /// The velocity-dependent forces' local damping at the last step's (L, v) (N s/m), which
    /// the next step hands to the multibody's implicit joint damping.
    pub damping_n_s_m: f64,
}

/// The simulation: model, scene, multibody and hydraulic state.
pub struct Sim {
    pub model: MachineModel,
    pub scene: Scene,
    physics: Physics,
    pub actuators: Vec<ActuatorSlot>,
    pub gravity_w: Vector3<f64>,
    /// Simulated time (s).
    pub t_s: f64,
    pub physics_steps: u64,
    pub steps_per_tick: usize,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    tip: BodyPoint,
    /// Boom-plane origin, horizontal and vertical unit vectors (world).
    plane: (Vector3<f64>, Vector3<f64>, Vector3<f64>),
    columns: Vec<String>,
    row: Vec<f64>,
    /// Joint damping handed to the multibody each step (scratch).
    damping: Vec<f64>,
    /// Sensors (MEMS chips, encoders), if the scene has them.
    pub sensors: Option<SensorSuite>,
    estimators: Vec<Box<dyn Estimator>>,
    /// Latest estimate of each estimator, per joint.
    pub estimates: Vec<Vec<JointEstimate>>,
    feedback: Feedback,
    feedback_index: usize,
    /// What the controller receives, per joint.
    pub fb: Vec<JointEstimate>,
    motions: Vec<BodyMotion>,
    sensor_columns: Vec<String>,
    sensor_row: Vec<f64>,
    /// The path being tracked, its joint and tip references and the tracking error e_c (m).
    pub path: Option<PathRef>,
    pub controller: Option<Controller>,
    /// Rybarczyk's controller of the linear drive, and the index of its accelerometer chip.
    pub drive: Option<(crate::linear::Rybarczyk, usize)>,
    /// The draw-wire loop and its joint.
    pub wire: Option<(crate::linear::wire::WireLoop, usize)>,
    pub q_ref: Vec<f64>,
    pub tip_ref: [f64; 2],
    pub e_c: f64,
    /// Scratch: valve commands by actuator, and the controller's output by joint.
    cmd: Vec<f64>,
    u_joint: Vec<f64>,
}

fn body_point(model: &MachineModel, frame: &str) -> Option<BodyPoint> {
    model.frame(frame).map(|f| BodyPoint {
        body: f.body,
        p_b: f.x_bf.translation.vector,
    })
}

impl Sim {
    /// Builds the simulation at the scene's initial pose, in static equilibrium.
    pub fn new(scene: &Scene, model: MachineModel) -> Result<Sim> {
        let input_err = |msg: String| Error::Scene {
            file: scene.file.clone(),
            msg,
        };
        let q0 = scene.initial_positions(&model);
        let gravity_w = Vector3::new(0.0, 0.0, -scene.physics.gravity_m_s2);
        let dt = 1.0 / scene.rates.physics_hz;
        let resolved = scene.actuators_resolved(&model);
        let joint_limits = model
            .joints
            .iter()
            .map(|j| match scene.physics.joint_limits {
                JointLimits::On => true,
                JointLimits::Off => false,
                JointLimits::Auto => {
                    !(scene.hydraulics.enabled && resolved.iter().any(|a| a.0 == j.name))
                }
            })
            .collect();
        let physics = Physics::new(
            &model,
            &PhysicsOptions {
                dt_s: dt,
                gravity_m_s2: gravity_w,
                joint_limits,
                solver_iterations: scene.physics.solver_iterations,
                colliders: scene.physics.colliders,
            },
            &q0,
        );
        let mut actuators = Vec::new();
        for (name, base_frame, rod_frame, params) in resolved {
            let joint = model.joint_index(&name).expect("validated joint");
            let base = body_point(&model, &base_frame).ok_or_else(|| {
                input_err(format!(
                    "actuator `{name}`: no frame `{base_frame}` in the machine"
                ))
            })?;
            let rod = body_point(&model, &rod_frame).ok_or_else(|| {
                input_err(format!(
                    "actuator `{name}`: no frame `{rod_frame}` in the machine"
                ))
            })?;
            let (lo, hi) = model.joints[joint].limits.ok_or_else(|| {
                input_err(format!(
                    "actuator `{name}`: joint `{name}` has no limits to place the stroke in"
                ))
            })?;
            let length_at = |qj: f64| {
                let mut q = q0.clone();
                q[joint] = qj;
                anchor_length(&model, &q, &base, &rod)
            };
            let (l_lo, l_hi) = (length_at(lo), length_at(hi));
            let (l_min, l_max) = (l_lo.min(l_hi), l_lo.max(l_hi));
            if (l_max - l_min - params.stroke_m).abs() > 2e-3 {
                return Err(input_err(format!(
                    "actuator `{name}`: the limits of joint `{name}` ({}..{}) span a cylinder length of {} mm, but its stroke is {:.1} mm",
                    crate::error::num(lo, 4),
                    crate::error::num(hi, 4),
                    crate::error::num((l_max - l_min) * 1e3, 1),
                    params.stroke_m * 1e3
                )));
            }
            let act = Actuator::new(
                params,
                scene.hydraulics.supply(),
                scene.hydraulics.fluid(),
                l_min,
            );
            actuators.push(ActuatorSlot {
                name: name.clone(),
                joint,
                act,
                base,
                rod,
                signals: scene.inputs.get(&name).cloned().unwrap_or_default(),
                state: ActuatorState::default(),
                force: CylinderForce::default(),
                u: 0.0,
                length_m: 0.0,
                rate_m_s: 0.0,
                p_base_w: Vector3::zeros(),
                p_rod_w: Vector3::zeros(),
                damping_n_s_m: 0.0,
            });
        }
        let tip = body_point(&model, &scene.output.tip_frame).expect("validated tip frame");
        let plane_joint = scene
            .output
            .plane_joint
            .as_ref()
            .and_then(|n| model.joint_index(n))
            .unwrap_or(0);
        let x_wb = model.body_poses(&q0);
        let (o_w, a_w) = model.joint_axis_world(plane_joint, &x_wb);
        let up = -gravity_w.try_normalize(1e-12).unwrap_or(-Vector3::z());
        // The plane of a revolute joint is normal to its axis; a prismatic joint moves along
        // its axis, so its plane's horizontal is the axis's horizontal part.
        let horizontal = match model.joints.get(plane_joint).map(|j| j.kind) {
            Some(JointKind::Prismatic) => (a_w - up * up.dot(&a_w)).try_normalize(1e-9),
            _ => up.cross(&a_w).try_normalize(1e-9),
        }
        .unwrap_or(Vector3::y());
        let n = model.joints.len();
        let mut sim = Sim {
            steps_per_tick: (scene.rates.physics_hz / scene.rates.control_hz).round() as usize,
            model,
            scene: scene.clone(),
            physics,
            actuators,
            gravity_w,
            t_s: 0.0,
            physics_steps: 0,
            q: q0,
            qd: vec![0.0; n],
            qdd: vec![0.0; n],
            tip,
            plane: (o_w, horizontal, up),
            columns: Vec::new(),
            row: Vec::new(),
            damping: vec![0.0; n],
            sensors: None,
            estimators: Vec::new(),
            estimates: Vec::new(),
            feedback: Feedback::new(&scene.estimation, n),
            feedback_index: 0,
            fb: vec![JointEstimate::default(); n],
            motions: Vec::new(),
            sensor_columns: Vec::new(),
            sensor_row: Vec::new(),
            path: None,
            controller: None,
            drive: None,
            wire: None,
            q_ref: Vec::new(),
            tip_ref: [0.0; 2],
            e_c: 0.0,
            cmd: Vec::new(),
            u_joint: vec![0.0; n],
        };
        sim.q_ref = sim.q.clone();
        if let Some(p) = &scene.path {
            let boom = Boom2::from_model(&sim.model, &scene.output.tip_frame).map_err(input_err)?;
            sim.path = Some(PathRef::new(p, boom).map_err(input_err)?);
        }
        sim.update_cylinder_kinematics();
        if sim.scene.hydraulics.enabled {
            sim.check_step_stability().map_err(input_err)?;
        }
        if scene.sensors.enabled {
            let suite = SensorSuite::new(
                &scene.sensors,
                &sim.model,
                scene.seed,
                scene.rates.physics_hz,
                scene.rates.control_hz,
            );
            sim.sensor_columns = suite.columns(&sim.model);
            sim.sensors = Some(suite);
            sim.sample_mems();
        }
        let kinds = scene.estimation.resolved(
            sim.sensors.as_ref().is_some_and(|s| !s.chips.is_empty()),
            sim.sensors.is_some(),
        );
        // The lag the MEMS estimators predict over: the latency the chips apply (whole samples
        // at their rate) plus the gyro filter's group delay.
        let bw = scene.sensors.errors().gyro.bandwidth_hz;
        let lag = sim.chip_latency_s()
            + if bw > 0.0 && bw.is_finite() {
                std::f64::consts::SQRT_2 / (std::f64::consts::TAU * bw)
            } else {
                0.0
            };
        for &kind in &kinds {
            let e = estimation::build(
                kind,
                &scene.estimation,
                &sim.model,
                sim.sensors.as_ref(),
                scene.rates.control_hz,
                lag,
            )
            .map_err(|m| input_err(format!("field `estimation.estimators`: {m}")))?;
            sim.estimators.push(e);
        }
        sim.feedback_index = kinds
            .iter()
            .position(|k| *k == scene.estimation.feedback)
            .expect("validated feedback");
        sim.estimates = vec![vec![JointEstimate::default(); n]; sim.estimators.len()];
        if let Some(c) = &scene.control {
            sim.controller = Some(Controller::new(c, &sim.model, scene.estimation.feedback));
        }
        if let Some(d) = &scene.drive {
            let j = sim.model.joint_index(&d.joint).expect("validated");
            let act = sim.actuators.iter().find(|a| a.joint == j).ok_or_else(|| {
                input_err(format!(
                    "field `drive.joint`: `{}` has no cylinder",
                    d.joint
                ))
            })?;
            // The model's valve: the flow the real valve gives the unloaded cylinder at the
            // nominal supply, where p_A A = p_B a A and Q_B = a Q_A give
            // p_S − p_A = p_S / (1 + a³).
            let a = act.act.area_b_m2 / act.act.area_a_m2;
            let k = d.model.flow_gain_m3_s.unwrap_or_else(|| {
                act.act.k_v * (d.model.nominal_supply_pa / (1.0 + a.powi(3))).sqrt()
            });
            let chip = sim
                .sensors
                .as_ref()
                .and_then(|s| s.chips.iter().position(|c| c.spec.name == d.accel_chip))
                .expect("validated chip");
            sim.drive = Some((
                crate::linear::Rybarczyk::new(d.clone(), k, j, sim.q[j]),
                chip,
            ));
        }
        if let Some(w) = &scene.wire {
            let j = sim.model.joint_index(&w.joint).expect("validated");
            let lp =
                crate::linear::wire::WireLoop::new(w.clone(), sim.q[j], scene.rates.control_hz);
            sim.wire = Some((lp, j));
        }
        sim.update_reference();
        sim.columns = sim.make_columns();
        if sim.scene.hydraulics.enabled {
            sim.set_equilibrium_pressures().map_err(input_err)?;
        }
        for a in &mut sim.actuators {
            a.damping_n_s_m = a.act.damping(a.length_m, a.rate_m_s);
        }
        Ok(sim)
    }

    /// Solves the chamber pressures that hold the initial pose: cylinder forces F with
    /// Σ_c F_c ∂L_c/∂q_j = −τ_g,j (least squares), then each cylinder's pressures for its F.
    fn set_equilibrium_pressures(&mut self) -> std::result::Result<(), String> {
        let tau_g = self.model.gravity_torques(&self.q, &self.gravity_w);
        let n = self.model.joints.len();
        let m = self.actuators.len();
        if m == 0 {
            return Ok(());
        }
        let x_wb = self.model.body_poses(&self.q);
        let mut g = DMatrix::zeros(n, m);
        for (c, a) in self.actuators.iter().enumerate() {
            let pb = (x_wb[a.base.body] * Point3::from(a.base.p_b)).coords;
            let pr = (x_wb[a.rod.body] * Point3::from(a.rod.p_b)).coords;
            let u = (pr - pb).normalize();
            for j in 0..n {
                let d = self.model.point_jacobian_column(j, a.rod.body, &pr, &x_wb)
                    - self.model.point_jacobian_column(j, a.base.body, &pb, &x_wb);
                g[(j, c)] = u.dot(&d);
            }
        }
        let rhs = -DVector::from_vec(tau_g);
        let forces = g
            .clone()
            .svd(true, true)
            .solve(&rhs, 1e-12)
            .map_err(|e| format!("cannot solve the initial equilibrium: {e}"))?;
        let low = self.scene.hydraulics.initial_low_pressure_pa;
        for (c, a) in self.actuators.iter_mut().enumerate() {
            let (pa, pb) = a
                .act
                .equilibrium_pressures(forces[c], low)
                .map_err(|e| format!("actuator `{}` at the initial pose: {e}", a.name))?;
            a.state.pa_pa = pa;
            a.state.pb_pa = pb;
            a.force = a.act.force(&a.state, a.length_m, 0.0);
        }
        Ok(())
    }

    /// The transport latency the MEMS chips apply (s): the scene's latency in whole samples at
    /// the chips' rate.
    pub fn chip_latency_s(&self) -> f64 {
        let rate = self
            .sensors
            .as_ref()
            .map_or(self.scene.rates.control_hz, |s| s.rate_hz);
        self.scene.sensors.errors().latency_samples(rate) as f64 / rate
    }

    /// Number of colliders in the physics world.
    pub fn collider_count(&self) -> usize {
        self.physics.collider_count()
    }

    /// Refuses time steps the hydraulics cannot be integrated with: the oil-spring mode of each
    /// cylinder (stiffest over its stroke, against the joint's inertia at the initial pose) must
    /// keep ω·dt < 1 for the staggered coupling, and the pressure ODE's fastest rate (the
    /// laminar flow gain of a fully open valve into the smallest chamber) λ·h < 2.5 for RK4.
    fn check_step_stability(&self) -> std::result::Result<(), String> {
        let m = self.model.mass_matrix(&self.q);
        let dt = self.physics.dt();
        let h = dt / self.scene.rates.hydraulic_substeps as f64;
        for a in &self.actuators {
            let act = &a.act;
            let beta = act.fluid.bulk_modulus_pa;
            let k = [0.0, act.cyl.stroke_m]
                .iter()
                .map(|&s| {
                    let (va, vb) = act.chamber_volumes(act.retracted_length_m + s);
                    beta * (act.area_a_m2.powi(2) / va + act.area_b_m2.powi(2) / vb)
                })
                .fold(0.0, f64::max);
            let r = cylinder_arm(&self.model, &self.physics, a, a.joint);
            let omega = r.abs() * (k / m[(a.joint, a.joint)]).sqrt();
            if omega * dt >= 1.0 {
                return Err(format!(
                    "rates.physics_hz: actuator `{}` has an oil-spring mode at {omega:.0} rad/s; the {:.2} ms step needs physics_hz ≥ {:.0}",
                    a.name,
                    dt * 1e3,
                    omega.ceil()
                ));
            }
            let v_min = act.cyl.dead_volume_a_m3.min(act.cyl.dead_volume_b_m3);
            let gain = act.k_v * 1.25 / act.cyl.valve.laminar_dp_pa.sqrt()
                + act.cyl.leakage_m3_s_pa
                + act.supply.relief_gain_m3_s_pa;
            let lambda = beta / v_min * gain;
            if lambda * h >= 2.5 {
                // Name the largest of the three flow gains that set λ = β/V_min · Σ ∂Q/∂p.
                let parts = [
                    (
                        act.k_v * 1.25 / act.cyl.valve.laminar_dp_pa.sqrt(),
                        format!(
                            "actuators.{}.cylinder.valve (nominal_flow_m3_s, laminar_dp_pa)",
                            a.name
                        ),
                    ),
                    (
                        act.cyl.leakage_m3_s_pa,
                        format!("actuators.{}.cylinder.leakage_m3_s_pa", a.name),
                    ),
                    (
                        act.supply.relief_gain_m3_s_pa,
                        "hydraulics.relief_gain_m3_s_pa".to_string(),
                    ),
                ];
                let cause = parts
                    .iter()
                    .max_by(|x, y| x.0.total_cmp(&y.0))
                    .map(|p| p.1.clone())
                    .unwrap_or_default();
                return Err(format!(
                    "rates.hydraulic_substeps: actuator `{}` has pressure dynamics at {lambda:.3e} 1/s (mostly from {cause}); RK4 needs substeps of at most {:.3e} ms (now {:.3} ms)",
                    a.name,
                    2.5 / lambda * 1e3,
                    h * 1e3
                ));
            }
        }
        Ok(())
    }

    /// Telemetry column names.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// `sensors.csv` column names (empty without sensors).
    pub fn sensor_columns(&self) -> &[String] {
        &self.sensor_columns
    }

    fn make_columns(&self) -> Vec<String> {
        let mut c = vec!["t".to_string()];
        for (j, joint) in self.model.joints.iter().enumerate() {
            let n = &joint.name;
            c.extend([format!("{n}_q"), format!("{n}_qd"), format!("{n}_qdd")]);
            if self.actuators.iter().any(|a| a.joint == j) {
                for s in ["u", "spool", "pa", "pb", "cyl_len", "cyl_vel", "cyl_force"] {
                    c.push(format!("{n}_{s}"));
                }
            }
        }
        c.extend(["tip_x".into(), "tip_y".into(), "energy_j".into()]);
        if self.path.is_some() {
            for j in &self.model.joints {
                c.push(format!("{}_q_ref", j.name));
            }
            c.extend(["tip_x_ref".into(), "tip_y_ref".into(), "e_c".into()]);
        }
        for j in &self.model.joints {
            for s in ["q", "qd", "qdd"] {
                c.push(format!("{}_{s}_fb", j.name));
            }
        }
        for e in &self.estimators {
            for j in &self.model.joints {
                for s in ["q", "qd", "qdd"] {
                    c.push(format!("{}_{s}_est_{}", j.name, e.name()));
                }
            }
        }
        if self.drive.is_some() {
            c.extend(crate::linear::COLUMNS.map(String::from));
        }
        if self.wire.is_some() {
            c.extend(crate::linear::wire::WIRE_COLUMNS.map(String::from));
        }
        c
    }

    /// Samples the MEMS chips from the current multibody state.
    fn sample_mems(&mut self) {
        if let Some(s) = &mut self.sensors {
            self.model.body_motions_at_poses(
                self.physics.body_poses(),
                &self.qd,
                &self.qdd,
                &mut self.motions,
            );
            s.sample_mems(&self.motions, &self.gravity_w);
        }
    }

    /// Reads the encoders and runs every estimator and the feedback filter for this tick.
    fn estimate(&mut self) {
        if let Some(s) = &mut self.sensors {
            s.read_encoders(&self.q);
        }
        let input = EstimatorInput {
            dt: 1.0 / self.scene.rates.control_hz,
            t: self.t_s,
            sensors: self.sensors.as_ref(),
            q_true: &self.q,
            qd_true: &self.qd,
            qdd_true: &self.qdd,
        };
        for (e, out) in self.estimators.iter_mut().zip(self.estimates.iter_mut()) {
            e.update(&input, out);
        }
        if let Some(est) = self.estimates.get(self.feedback_index) {
            self.feedback.apply(est, &mut self.fb);
        }
    }

    /// The tip point (on the last body of the path's plane).
    pub fn tip_point(&self) -> BodyPoint {
        self.tip
    }

    /// Boom-plane origin, horizontal and vertical unit vectors (world).
    pub fn boom_plane(&self) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        self.plane
    }

    /// The tip in the boom plane: (horizontal reach, height) from the plane joint (m).
    pub fn tip_xy(&self) -> (f64, f64) {
        let (p, _) = self.physics.point_state(self.tip.body, &self.tip.p_b);
        let (o, h, up) = &self.plane;
        ((p - o).dot(h), (p - o).dot(up))
    }

    /// Total mechanical energy of the multibody (J), from the physics bodies' state.
    pub fn mechanical_energy(&self) -> f64 {
        self.physics.mechanical_energy(&self.model)
    }

    fn fill_row(&mut self) {
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(self.t_s);
        for j in 0..self.model.joints.len() {
            row.extend([self.q[j], self.qd[j], self.qdd[j]]);
            if let Some(a) = self.actuators.iter().find(|a| a.joint == j) {
                row.extend([
                    a.u,
                    a.state.spool,
                    a.state.pa_pa,
                    a.state.pb_pa,
                    a.length_m,
                    a.rate_m_s,
                    a.force.total_n,
                ]);
            }
        }
        let (x, y) = self.tip_xy();
        row.extend([x, y, self.mechanical_energy()]);
        if self.path.is_some() {
            row.extend_from_slice(&self.q_ref);
            row.extend([self.tip_ref[0], self.tip_ref[1], self.e_c]);
        }
        for f in &self.fb {
            row.extend([f.q, f.qd, f.qdd]);
        }
        for est in &self.estimates {
            for e in est {
                row.extend([e.q, e.qd, e.qdd]);
            }
        }
        if let Some((d, _)) = &self.drive {
            d.fill_row(&mut row);
        }
        if let Some((w, _)) = &self.wire {
            w.fill_row(&mut row);
        }
        self.row = row;
    }

    /// Each cylinder's pin positions, length and rate from the multibody's pose.
    fn update_cylinder_kinematics(&mut self) {
        for a in &mut self.actuators {
            let (pb, vb) = self.physics.point_state(a.base.body, &a.base.p_b);
            let (pr, vr) = self.physics.point_state(a.rod.body, &a.rod.p_b);
            let d = pr - pb;
            a.length_m = d.norm();
            a.rate_m_s = d.dot(&(vr - vb)) / a.length_m;
            a.p_base_w = pb;
            a.p_rod_w = pr;
        }
    }

    /// The open-loop command of an actuator's scene signals at time t (their sum, within ±1).
    pub fn scene_command(a: &ActuatorSlot, t: f64) -> f64 {
        a.signals
            .iter()
            .map(|s| s.value(t))
            .sum::<f64>()
            .clamp(-1.0, 1.0)
    }

    /// One multibody step with the held commands, staggered like leapfrog: the forces from the
    /// pressures at t_n move the multibody to t_{n+1}; then the hydraulics integrate over
    /// [t_n, t_{n+1}] with each cylinder moving at its exact mean rate (L_{n+1} − L_n)/h over
    /// the step, and give the forces for the next step. Second order for the
    /// hydraulic-mechanical mode, and the oil volumes balance the displacement exactly.
    fn physics_step(&mut self) -> Result<()> {
        let dt = self.physics.dt();
        let substeps = self.scene.rates.hydraulic_substeps;
        let hydraulics = self.scene.hydraulics.enabled;
        self.physics.clear_forces();
        self.damping.copy_from_slice(self.physics.base_damping());
        for a in &self.actuators {
            // The velocity-dependent part (friction slope, cushion) goes to the multibody's
            // implicit joint damping c·r², r = ∂L/∂q; the explicit force is what remains.
            let c = if hydraulics { a.damping_n_s_m } else { 0.0 };
            if c > 0.0 {
                for (j, d) in self.damping.iter_mut().enumerate() {
                    let r = cylinder_arm(&self.model, &self.physics, a, j);
                    *d += c * r * r;
                }
            }
            let f_w = (a.p_rod_w - a.p_base_w) / a.length_m * (a.force.total_n + c * a.rate_m_s);
            self.physics
                .add_force_at_point(a.rod.body, &f_w, &a.p_rod_w);
            self.physics
                .add_force_at_point(a.base.body, &-f_w, &a.p_base_w);
        }
        self.physics.set_joint_damping(&self.damping);
        self.physics.step();
        let t0 = self.physics_steps as f64 * dt;
        self.physics_steps += 1;
        // qdd first holds the old rates, then their difference quotient (exact for the
        // multibody's semi-implicit Euler step).
        self.qdd.copy_from_slice(&self.qd);
        self.physics.joint_positions(&mut self.q);
        self.physics.joint_velocities(&mut self.qd);
        for j in 0..self.q.len() {
            self.qdd[j] = (self.qd[j] - self.qdd[j]) / dt;
        }
        let old_lengths: [f64; 8] =
            std::array::from_fn(|i| self.actuators.get(i).map_or(0.0, |a| a.length_m));
        self.update_cylinder_kinematics();
        if hydraulics {
            for (i, a) in self.actuators.iter_mut().enumerate() {
                let l0 = if i < old_lengths.len() {
                    old_lengths[i]
                } else {
                    a.length_m - a.rate_m_s * dt
                };
                let mean_rate = (a.length_m - l0) / dt;
                a.act
                    .step_at(&mut a.state, a.u, l0, mean_rate, dt, substeps, t0);
                (a.force, a.damping_n_s_m) =
                    a.act.force_and_damping(&a.state, a.length_m, a.rate_m_s);
            }
        }
        self.t_s = self.physics_steps as f64 * dt;
        if let Some(n) = self.sensors.as_ref().map(|s| s.steps_per_sample) {
            if self.physics_steps.is_multiple_of(n as u64) {
                self.sample_mems();
            }
        }
        self.check_bounds()
    }

    /// ∂L/∂q of the cylinder that drives joint `j`, at the current pose (m/rad or m/m): positive
    /// when lengthening it (a positive valve command opens P→A) raises the joint.
    pub fn cylinder_arm(&self, j: usize) -> Option<f64> {
        self.actuators
            .iter()
            .find(|a| a.joint == j)
            .map(|a| cylinder_arm(&self.model, &self.physics, a, j))
    }

    /// Stops a run that has left the physical region, naming the time and the quantity.
    fn check_bounds(&self) -> Result<()> {
        let fail = |msg: String| Err(Error::Numerical { t_s: self.t_s, msg });
        for (j, joint) in self.model.joints.iter().enumerate() {
            if !self.q[j].is_finite() || !self.qd[j].is_finite() {
                return fail(format!(
                    "joint `{}` state is not finite (numerical blow-up)",
                    joint.name
                ));
            }
            if self.qd[j].abs() > MAX_JOINT_RATE {
                return fail(format!(
                    "joint `{}` rate {:.3e} is beyond the physical bound {MAX_JOINT_RATE} (numerical blow-up)",
                    joint.name, self.qd[j]
                ));
            }
        }
        // Detached cylinders (hydraulics off) follow the joints wherever they go.
        let attached = if self.scene.hydraulics.enabled {
            &self.actuators[..]
        } else {
            &[]
        };
        for a in attached {
            let bound = MAX_PRESSURE_OVER_RELIEF * a.act.supply.relief_pressure_pa;
            for (p, ch) in [(a.state.pa_pa, "A"), (a.state.pb_pa, "B")] {
                if !p.is_finite() || p > bound {
                    return fail(format!(
                        "actuator `{}` chamber {ch} pressure {p:.3e} Pa is beyond the physical bound {bound:.3e} Pa (numerical blow-up)",
                        a.name
                    ));
                }
            }
            let s = a.act.piston_position(a.length_m);
            if !s.is_finite() || s < -MAX_OVERTRAVEL_M || s > a.act.cyl.stroke_m + MAX_OVERTRAVEL_M
            {
                return fail(format!(
                    "actuator `{}` piston at {s:.4} m is beyond its end stops 0..{} m by more than {MAX_OVERTRAVEL_M} m (numerical blow-up)",
                    a.name, a.act.cyl.stroke_m
                ));
            }
        }
        Ok(())
    }

    /// One control tick: hold `u` (one per actuator), emit the row at the tick's start, step.
    pub fn tick(&mut self, u: &[f64], sink: &mut dyn Sink) -> Result<()> {
        self.estimate();
        let mut cmd = std::mem::take(&mut self.cmd);
        cmd.clear();
        cmd.extend_from_slice(u);
        self.update_reference();
        // The controller engages once the sensors' standstill calibration is over: the valves
        // stay closed until then (a moving machine would corrupt the gyro biases).
        let engaged = self.t_s >= self.scene.estimation.bias_calibration_s;
        if let (Some(c), true) = (&mut self.controller, engaged) {
            let dt = 1.0 / self.scene.rates.control_hz;
            c.update(&self.q_ref, &self.fb, dt, &mut self.u_joint);
            for (k, a) in self.actuators.iter().enumerate() {
                cmd[k] = self.u_joint[a.joint];
            }
        }
        // The linear stand's loops (at most one of them) command one joint's valve.
        let mut joint_cmd: Option<(usize, f64, &str)> = None;
        if let Some((d, chip)) = &mut self.drive {
            let dt = 1.0 / self.scene.rates.control_hz;
            let j = d.joint;
            let accel = self.sensors.as_ref().map_or(0.0, |s| s.measured[*chip][0]);
            let res = d.scene.reference_resolution_m;
            let reference = (self.q[j] / res).round() * res;
            let u = d
                .update(self.t_s, accel, reference, dt)
                .map_err(|msg| Error::Numerical { t_s: self.t_s, msg })?;
            joint_cmd = Some((j, u, "drive: the controller's"));
        }
        if let Some((w, j)) = &mut self.wire {
            let j = *j;
            w.sensor.update(self.q[j], self.qd[j], self.qdd[j]);
            joint_cmd = Some((j, w.update(self.t_s), "wire: the loop's"));
        }
        if let Some((j, u, _)) = joint_cmd {
            for (k, a) in self.actuators.iter().enumerate() {
                if a.joint == j {
                    cmd[k] = u;
                }
            }
        }
        // One check of every command, whichever loop set it.
        for (a, &ui) in self.actuators.iter().zip(&cmd) {
            if !ui.is_finite() {
                let msg = match joint_cmd {
                    Some((j, _, who)) if j == a.joint => {
                        format!("{who} valve command is not finite")
                    }
                    _ => {
                        let f = &self.fb[a.joint];
                        format!(
                            "the controller's valve command for joint `{}` is not finite (fed-back q {:.4e}, qd {:.4e}, qdd {:.4e})",
                            self.model.joints[a.joint].name, f.q, f.qd, f.qdd
                        )
                    }
                };
                return Err(Error::Numerical { t_s: self.t_s, msg });
            }
        }
        for (a, &ui) in self.actuators.iter_mut().zip(&cmd) {
            a.u = ui.clamp(-1.0, 1.0);
        }
        self.cmd = cmd;
        if sink.wants_rows() {
            self.fill_row();
            sink.row(&self.row)?;
            if let Some(s) = &self.sensors {
                s.fill_row(self.t_s, &self.q, &mut self.sensor_row);
                sink.sensor_row(&self.sensor_row)?;
            }
        }
        for _ in 0..self.steps_per_tick {
            self.physics_step()?;
        }
        Ok(())
    }

    /// The path's references at the current time (or the initial pose held), and e_c.
    fn update_reference(&mut self) {
        if let Some(p) = &self.path {
            let tip = p.tip_at(self.t_s);
            if let Some(q) = p.boom.inverse(tip) {
                self.q_ref.copy_from_slice(&q);
            }
            self.tip_ref = tip;
            let (x, y) = self.tip_xy();
            self.e_c = ((tip[0] - x).powi(2) + (tip[1] - y).powi(2)).sqrt();
        }
    }

    /// Number of control ticks in the scene's duration.
    pub fn total_ticks(&self) -> usize {
        (self.scene.duration_s * self.scene.rates.control_hz).round() as usize
    }

    /// Runs the scene's open-loop inputs for its whole duration.
    pub fn run(&mut self, sink: &mut dyn Sink) -> Result<()> {
        sink.begin(&self.columns)?;
        if self.sensors.is_some() {
            sink.begin_sensors(&self.sensor_columns)?;
        }
        let ticks = self.total_ticks();
        let dt_c = 1.0 / self.scene.rates.control_hz;
        let mut u = vec![0.0; self.actuators.len()];
        for k in 0..ticks {
            for (ui, a) in u.iter_mut().zip(&self.actuators) {
                *ui = Self::scene_command(a, k as f64 * dt_c);
            }
            self.tick(&u, sink)?;
        }
        Ok(())
    }
}

/// ∂L/∂q_j of a cylinder at its pins' current world positions: how fast joint j lengthens it
/// (m/rad or m/m).
fn cylinder_arm(model: &MachineModel, physics: &Physics, a: &ActuatorSlot, j: usize) -> f64 {
    let moves_rod = model.moves(j, a.rod.body);
    let moves_base = model.moves(j, a.base.body);
    if moves_rod == moves_base {
        return 0.0;
    }
    let (o, axis) = physics.joint_axis_world(model, j);
    let dp = |p: &Vector3<f64>| match model.joints[j].kind {
        JointKind::Prismatic => axis,
        _ => axis.cross(&(p - o)),
    };
    let d = if moves_rod {
        dp(&a.p_rod_w)
    } else {
        -dp(&a.p_base_w)
    };
    (a.p_rod_w - a.p_base_w).dot(&d) / a.length_m
}

/// Pin-to-pin length of two anchors at joint coordinates q (m), from the model.
pub fn anchor_length(model: &MachineModel, q: &[f64], a: &BodyPoint, b: &BodyPoint) -> f64 {
    let x_wb = model.body_poses(q);
    let pa = x_wb[a.body] * Point3::from(a.p_b);
    let pb = x_wb[b.body] * Point3::from(b.p_b);
    (pb - pa).norm()
}
