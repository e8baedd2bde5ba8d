//! The MEMS estimators: the paper's direct estimation with a complementary filter (`mems`) and
//! a Kalman filter per link (`mems_kf`), on the shared link geometry and standstill calibration.

use nalgebra::{Matrix2x3, Matrix3, Vector2, Vector3};

use crate::error::Invalid;
use crate::estimation::types::{
    EstimationScene, Estimator, EstimatorInput, EstimatorKind, JointEstimate,
};
use crate::model::{JointKind, MachineModel};
use crate::sensors::{Axis, SensorSuite};

/// The sensors of one link for the MEMS estimators.
#[derive(Clone, Debug)]
struct LinkSensors {
    /// Chip index with the gyro and the triaxial accelerometer (at p).
    p: usize,
    /// Chip index of the extra accelerometer (at p¹).
    p1: usize,
    /// Position of p in the link frame (from the joint centre) and the offset Δ = p¹ − p.
    d_p: Vector3<f64>,
    delta: Vector3<f64>,
    /// Which of (y, z) the p¹ chip measures.
    p1_y: bool,
    p1_z: bool,
    /// The joint's origin in the parent link frame (y, z), for the parent's contribution.
    origin_in_parent: Vector3<f64>,
}

/// Geometry the MEMS estimators share.
#[derive(Clone, Debug)]
struct MemsGeometry {
    links: Vec<LinkSensors>,
}

impl MemsGeometry {
    fn new(model: &MachineModel, sensors: &SensorSuite) -> Result<Self, Invalid> {
        let mut links = Vec::new();
        for (j, joint) in model.joints.iter().enumerate() {
            let err = |m: String| {
                Invalid::at(
                    "estimation.estimators",
                    format!("estimator `mems`: joint `{}`: {m}", joint.name),
                )
            };
            if joint.kind == JointKind::Prismatic {
                return Err(err(
                    "is prismatic; the MEMS estimators need revolute joints".into(),
                ));
            }
            if (joint.axis_j.into_inner() - Vector3::x()).norm() > 1e-9 {
                return Err(err(
                    "its axis is not +x (the estimators take the paper's planar chain)".into(),
                ));
            }
            if joint.x_pj.rotation.angle() > 1e-9 {
                return Err(err(
                    "its origin is rotated; the estimators need link frames aligned at q = 0"
                        .into(),
                ));
            }
            if model.link_of(joint.parent_body)
                != if j == 0 {
                    0
                } else {
                    model.joints[j - 1].child_body
                }
            {
                return Err(err("the machine is not a serial chain".into()));
            }
            // The link's chips: on its body, or on a part of it beyond a compliant hinge (the
            // estimators take the link as rigid; its bending is then their error).
            let body = joint.child_body;
            let on_body: Vec<usize> = (0..sensors.chips.len())
                .filter(|&k| model.link_of(sensors.chips[k].body) == body)
                .collect();
            let x_ls = |k: usize| model.x_link_body(sensors.chips[k].body) * sensors.chips[k].x_bs;
            let has = |k: usize, a: Axis| sensors.chips[k].spec.axes.contains(&a);
            let aligned = |k: usize| x_ls(k).rotation.angle() < 1e-9;
            let p = *on_body
                .iter()
                .find(|&&k| [Axis::Ay, Axis::Az, Axis::Gx].iter().all(|&a| has(k, a)) && aligned(k))
                .ok_or_else(|| {
                    err(format!(
                        "link `{}` needs an aligned chip with ay, az and gx",
                        model.bodies[body].name
                    ))
                })?;
            let p1 = *on_body
                .iter()
                .find(|&&k| k != p && (has(k, Axis::Ay) || has(k, Axis::Az)) && aligned(k))
                .ok_or_else(|| {
                    err(format!(
                        "link `{}` needs a second aligned accelerometer (ay or az)",
                        model.bodies[body].name
                    ))
                })?;
            let d_p = x_ls(p).translation.vector;
            let delta = x_ls(p1).translation.vector - d_p;
            links.push(LinkSensors {
                p,
                p1,
                d_p,
                delta,
                p1_y: has(p1, Axis::Ay),
                p1_z: has(p1, Axis::Az),
                origin_in_parent: (model.x_link_body(joint.parent_body) * joint.x_pj)
                    .translation
                    .vector,
            });
        }
        Ok(MemsGeometry { links })
    }

    /// The link's angular acceleration from its accelerometer pair, given its rate ω.
    fn alpha(&self, i: usize, m: &[[f64; 4]], w: f64) -> f64 {
        let l = &self.links[i];
        let (dy, dz) = (l.delta.y, l.delta.z);
        let (mut num, mut den) = (0.0, 0.0);
        if l.p1_z {
            // Δa_z + ω² Δz = α Δy
            num += dy * (m[l.p1][2] - m[l.p][2] + w * w * dz);
            den += dy * dy;
        }
        if l.p1_y {
            // Δa_y + ω² Δy = −α Δz
            num += -dz * (m[l.p1][1] - m[l.p][1] + w * w * dy);
            den += dz * dz;
        }
        num / den
    }

    /// θ_acc of link i: the inclination from gravity once the estimated linear acceleration of
    /// p is removed. `a_origin` is the joint origin's acceleration in the link frame.
    fn inclination(
        &self,
        i: usize,
        m: &[[f64; 4]],
        w: f64,
        alpha: f64,
        a_origin: &Vector3<f64>,
    ) -> f64 {
        let l = &self.links[i];
        let d = l.d_p;
        // α × d + ω × (ω × d) about x, in the link frame.
        let v = a_origin + Vector3::new(0.0, -alpha * d.z - w * w * d.y, alpha * d.y - w * w * d.z);
        let u = Vector3::new(m[l.p][0], m[l.p][1], m[l.p][2]) - v;
        u.y.atan2(u.z)
    }

    /// Acceleration of the next joint's origin in the next link's frame, from this link's
    /// origin acceleration, rate and angular acceleration, and the next joint's angle.
    fn next_origin_accel(
        &self,
        next: usize,
        a_origin: &Vector3<f64>,
        w: f64,
        alpha: f64,
        phi_next: f64,
    ) -> Vector3<f64> {
        let r = self.links[next].origin_in_parent;
        let a = a_origin + Vector3::new(0.0, -alpha * r.z - w * w * r.y, alpha * r.y - w * w * r.z);
        // Into the next link's frame: rotate by −φ about x.
        let (s, c) = phi_next.sin_cos();
        Vector3::new(a.x, c * a.y + s * a.z, -s * a.y + c * a.z)
    }
}

/// Standstill calibration shared by the MEMS estimators: the gyro bias of each link, and the
/// averaging of the first inclinations, over the first `until_s` seconds.
#[derive(Clone, Debug)]
struct BiasCal {
    sum: Vec<f64>,
    n: usize,
    until_s: f64,
}

impl BiasCal {
    fn active(&self, t: f64) -> bool {
        t < self.until_s
    }
    fn update(&mut self, t: f64, gyro: impl Iterator<Item = f64>) {
        if self.active(t) {
            for (s, g) in self.sum.iter_mut().zip(gyro) {
                *s += g;
            }
            self.n += 1;
        }
    }
    fn bias(&self, i: usize) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.sum[i] / self.n as f64
        }
    }
    /// Weight of a new inclination sample while calibrating: a running mean.
    fn mean_weight(&self) -> f64 {
        1.0 / self.n.max(1) as f64
    }
}

/// Walks the links of the chain in order, turning each link's absolute inclination, rate and
/// angular acceleration into the joint's (eqs. 2, 8, 11: differences with the preceding link),
/// predicted over the sensor delay, and carrying the next joint origin's acceleration (eq. 4).
struct LinkChain {
    prev: (f64, f64, f64),
    /// Acceleration of the current link's joint origin, in the link frame.
    a_origin: Vector3<f64>,
}

impl LinkChain {
    fn new() -> Self {
        LinkChain {
            prev: (0.0, 0.0, 0.0),
            a_origin: Vector3::zeros(),
        }
    }

    /// The joint estimate of link k from its (θ, ω, α); `phi_next` is the next joint's angle,
    /// used to carry the origin acceleration into the next link's frame.
    fn joint(
        &mut self,
        geo: &MemsGeometry,
        k: usize,
        link: (f64, f64, f64),
        phi_next: f64,
        lag_s: f64,
    ) -> JointEstimate {
        let (th, w, alpha) = link;
        let est = predict(
            JointEstimate {
                q: th - self.prev.0,
                qd: w - self.prev.1,
                qdd: alpha - self.prev.2,
            },
            lag_s,
        );
        if k + 1 < geo.links.len() {
            self.a_origin = geo.next_origin_accel(k + 1, &self.a_origin, w, alpha, phi_next);
        }
        self.prev = link;
        est
    }
}

/// Forward prediction of an estimate over a known sensor delay τ.
fn predict(e: JointEstimate, tau: f64) -> JointEstimate {
    JointEstimate {
        q: e.q + e.qd * tau + 0.5 * e.qdd * tau * tau,
        qd: e.qd + e.qdd * tau,
        qdd: e.qdd,
    }
}

/// The paper's direct MEMS estimation with a complementary filter.
pub struct MemsEstimator {
    geo: MemsGeometry,
    cal: BiasCal,
    tau_s: f64,
    lag_s: f64,
    theta: Vec<f64>,
    started: bool,
}

impl Estimator for MemsEstimator {
    fn name(&self) -> &'static str {
        "mems"
    }
    fn update(&mut self, i: &EstimatorInput, out: &mut [JointEstimate]) {
        let s = i.sensors.expect("mems estimator has sensors");
        let m = &s.measured;
        let geo = &self.geo;
        self.cal.update(i.t, geo.links.iter().map(|l| m[l.p][3]));
        let a = self.tau_s / (self.tau_s + i.dt);
        let mut chain = LinkChain::new();
        for k in 0..geo.links.len() {
            let w = m[geo.links[k].p][3] - self.cal.bias(k);
            let alpha = geo.alpha(k, m, w);
            let theta_acc = geo.inclination(k, m, w, alpha, &chain.a_origin);
            self.theta[k] = if self.started {
                // Complementary filter, unwrapped against the gyro prediction; a running mean
                // while the machine stands still for the calibration.
                let pred = self.theta[k] + w * i.dt;
                let meas = pred + wrap(theta_acc - pred);
                let wa = if self.cal.active(i.t) {
                    self.cal.mean_weight()
                } else {
                    1.0 - a
                };
                (1.0 - wa) * pred + wa * meas
            } else {
                theta_acc
            };
            // The next joint's angle: the next link's inclination from last tick carried to
            // this one by its gyro, less this link's (at rest the origin's acceleration is
            // zero, so the first tick needs none).
            let phi_next = match geo.links.get(k + 1) {
                Some(next) if self.started => {
                    let w_next = m[next.p][3] - self.cal.bias(k + 1);
                    self.theta[k + 1] + w_next * i.dt - self.theta[k]
                }
                _ => 0.0,
            };
            out[k] = chain.joint(geo, k, (self.theta[k], w, alpha), phi_next, self.lag_s);
        }
        self.started = true;
    }
}

/// x wrapped into [−π, π). Angles already there skip the (software) fmod with the same bits.
fn wrap(x: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let y = x + PI;
    if (0.0..TAU).contains(&y) {
        y - PI
    } else {
        y.rem_euclid(TAU) - PI
    }
}

/// A Kalman filter per link on (θ, ω, b): the pair's α drives ω, the gyro measures ω + b and the
/// gravity inclination measures θ. F, H, Q and R are constant, so the filter runs with its
/// steady-state gain (the Riccati recursion iterated to convergence when it is built).
pub struct MemsKfEstimator {
    geo: MemsGeometry,
    cal: BiasCal,
    lag_s: f64,
    x: Vec<Vector3<f64>>,
    gain: nalgebra::Matrix3x2<f64>,
    started: bool,
}

impl MemsKfEstimator {
    /// Steady-state Kalman gain for step dt, angular-acceleration noise variance q_alpha,
    /// bias random-walk rate q_bias, gyro and inclination noise variances.
    fn steady_gain(
        dt: f64,
        q_alpha: f64,
        q_bias: f64,
        r_gyro: f64,
        r_theta: f64,
    ) -> nalgebra::Matrix3x2<f64> {
        let f = Matrix3::new(1.0, dt, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        let h = Matrix2x3::new(0.0, 1.0, 1.0, 1.0, 0.0, 0.0);
        // α enters as the input, θ ← θ + dt² α, ω ← ω + dt α: Q = G q_α Gᵀ, G = (dt², dt, 0),
        // plus the bias random walk.
        let g = Vector3::new(dt * dt, dt, 0.0);
        let mut q = g * g.transpose() * q_alpha;
        q[(2, 2)] = dt * q_bias;
        let r = nalgebra::Matrix2::new(r_gyro, 0.0, 0.0, r_theta);
        let mut p = Matrix3::from_diagonal(&Vector3::new(r_theta, r_gyro, 1e-6));
        let mut k = nalgebra::Matrix3x2::zeros();
        for _ in 0..20_000 {
            let pp = f * p * f.transpose() + q;
            let s = h * pp * h.transpose() + r;
            let Some(si) = s.try_inverse() else { break };
            let k_new = pp * h.transpose() * si;
            p = (Matrix3::identity() - k_new * h) * pp;
            let done = (k_new - k).abs().max() < 1e-12;
            k = k_new;
            if done {
                break;
            }
        }
        k
    }
}

impl Estimator for MemsKfEstimator {
    fn name(&self) -> &'static str {
        "mems_kf"
    }
    fn update(&mut self, i: &EstimatorInput, out: &mut [JointEstimate]) {
        let s = i.sensors.expect("mems_kf estimator has sensors");
        let m = &s.measured;
        let dt = i.dt;
        self.cal
            .update(i.t, self.geo.links.iter().map(|l| m[l.p][3]));
        let mut chain = LinkChain::new();
        for k in 0..self.geo.links.len() {
            let gyro = m[self.geo.links[k].p][3] - self.cal.bias(k);
            if !self.started {
                let alpha0 = self.geo.alpha(k, m, gyro);
                let th = self.geo.inclination(k, m, gyro, alpha0, &chain.a_origin);
                self.x[k] = Vector3::new(th, gyro, 0.0);
            }
            // Predict with the measured angular acceleration as the input, the angle with the
            // new rate: θ_{n+1} = θ_n + dt ω_{n+1}, as the multibody integrates (semi-implicit
            // Euler; the trapezoidal ½dt²α left the angle ½ dt ω behind).
            let x0 = self.x[k];
            let alpha = self.geo.alpha(k, m, x0[1]);
            let mut x = Vector3::new(x0[0] + dt * (x0[1] + dt * alpha), x0[1] + dt * alpha, x0[2]);
            // Correct with the gyro (ω + b) and the inclination (θ).
            let th_acc = self.geo.inclination(k, m, x[1], alpha, &chain.a_origin);
            if self.cal.active(i.t) {
                // Standing still for the calibration: θ is the running mean of θ_acc.
                x = Vector3::new(
                    x0[0] + self.cal.mean_weight() * wrap(th_acc - x0[0]),
                    gyro,
                    0.0,
                );
            } else {
                let innov = Vector2::new(gyro - (x[1] + x[2]), wrap(th_acc - x[0]));
                x += self.gain * innov;
            }
            self.x[k] = x;
            let (th, w) = (x[0], x[1]);
            // As in `mems`: the next link's last angle carried over the tick by its gyro.
            let phi_next = match (self.started, self.x.get(k + 1)) {
                (true, Some(next)) => {
                    let gyro_next = m[self.geo.links[k + 1].p][3] - self.cal.bias(k + 1);
                    next[0] + dt * (gyro_next - next[2]) - th
                }
                _ => 0.0,
            };
            out[k] = chain.joint(&self.geo, k, (th, w, alpha), phi_next, self.lag_s);
        }
        self.started = true;
    }
}

/// Builds a `mems` or `mems_kf` estimator on the scene's chips; `sensor_lag_s` is the gyro
/// path's delay the estimates are predicted over.
pub fn build(
    kind: EstimatorKind,
    scene: &EstimationScene,
    model: &MachineModel,
    s: &SensorSuite,
    control_hz: f64,
    sensor_lag_s: f64,
) -> Result<Box<dyn Estimator>, Invalid> {
    let sensors = Some(s);

    let geo = MemsGeometry::new(model, s)?;
    // The gyro path's delay: a second-order Butterworth's DC group delay √2/(2π f_c)
    // plus the transport latency.
    let lag_s = if scene.lag_compensation {
        sensor_lag_s
    } else {
        0.0
    };
    let cal = BiasCal {
        sum: vec![0.0; geo.links.len()],
        n: 0,
        until_s: scene.bias_calibration_s,
    };
    let e: Box<dyn Estimator> = if kind == EstimatorKind::Mems {
        Box::new(MemsEstimator {
            theta: vec![0.0; geo.links.len()],
            geo,
            cal,
            lag_s,
            tau_s: scene.complementary_tau_s,
            started: false,
        })
    } else {
        // Noise levels of the scene's chips at their output: white noise through their output
        // filter's noise bandwidth.
        let (e, rate) = sensors.map_or_else(
            || (crate::sensors::mems::MemsErrors::scc1300(), control_hz),
            |s| (s.errors.clone(), s.rate_hz),
        );
        let acc_rms = e.accel.noise_density * e.accel.noise_bandwidth_hz(rate).sqrt();
        let gyro_rms = e.gyro.noise_density * e.gyro.noise_bandwidth_hz(rate).sqrt();
        let dy = geo
            .links
            .iter()
            .map(|l| l.delta.y.abs())
            .fold(f64::INFINITY, f64::min);
        // The pair's α noise plus an allowance of 1 (rad/s²)² for its lag in transients.
        let q_alpha = (2.0f64.sqrt() * acc_rms / dy).powi(2) + 1.0;
        let q_bias = (e.gyro.bias_instability).powi(2) / 100.0;
        let r_gyro = gyro_rms.powi(2).max(1e-10);
        // θ_acc carries the accelerometer noise and the error of the removed linear
        // acceleration during motion: 0.3° is allowed.
        let r_theta = (acc_rms / crate::sensors::mems::G0).powi(2).max(1e-10) + (5e-3f64).powi(2);
        Box::new(MemsKfEstimator {
            x: vec![Vector3::zeros(); geo.links.len()],
            gain: MemsKfEstimator::steady_gain(1.0 / control_hz, q_alpha, q_bias, r_gyro, r_theta),
            geo,
            cal,
            lag_s,
            started: false,
        })
    };
    Ok(e)
}
