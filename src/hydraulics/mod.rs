//! Valve-controlled hydraulic cylinders: the hydraulic circuit, with no physics-engine types.
//!
//! Per cylinder (after Project Chrono's `ChHydraulicActuator` and the HIAB XS 031 model of
//! Petrović & Mattila, REFERENCE §5), the state is spool position x, spool rate, and the chamber
//! pressures p_A (piston side) and p_B (rod side), gauge, Pa:
//!
//! * 4/3 critical-centre servo valve, normalised spool x ∈ [−1, 1], second order
//!   ẍ = ω_v²(u − x) − 2ζ_v ω_v ẋ (advanced by its exact discrete solution) with |ẋ| ≤ slew;
//!   x > 0 connects P→A and B→T, x < 0 P→B and A→T.
//! * Orifice flow per control edge, Q = K_v x sign(Δp) √|Δp|, K_v = Q_N / √Δp_N with
//!   Q_N = 100 l/min at Δp_N = 3.5 MPa per notch (paper, Sect. III). Below the laminar
//!   transition Δp_lam the square root is replaced by the C¹ odd cubic √Δp_lam·(5r − r³)/4,
//!   r = Δp/Δp_lam, so the flow gain stays finite at Δp = 0.
//! * Chambers: dp/dt = β(p)/V (Q_in − A ṡ ∓ Q_leak − Q_relief), V_A = V_0A + A_A s_p,
//!   V_B = V_0B + A_B (stroke − s_p), s_p = piston position from the retracted end. The effective
//!   bulk modulus drops at low pressure (entrained air): β(p) = β_0 [1 − (1 − f)/(1 + r²)],
//!   r = (p − p_min)/p_knee (β(p_min) = f β_0; β within 1 % of β_0 above 10 p_knee).
//!   Pressures are floored at p_min (cavitation); above p_relief a relief valve opens to tank.
//! * Force on the anchors (positive pushes them apart):
//!   F = p_A A_A − p_B A_B − F_friction(ṡ) + F_cushion(s_p, ṡ), friction
//!   F_f = [F_C + (F_S − F_C) e^{−(v/v_S)²}] tanh(v/v_t) + b v (Coulomb, Stribeck, viscous, smooth at 0).
//!
//! The cylinder is a two-point force element: length and rate in, force out ([`Actuator::step`]
//! then [`Actuator::force`]). Pressures are integrated with classical RK4 on substeps, with the
//! cylinder's length moving linearly over the step, and the oil delivered into each chamber is
//! integrated as part of the same ODE so that continuity can be checked.

use serde::{Deserialize, Serialize};

/// 1 l/min in m³/s.
pub const LPM: f64 = 1.0e-3 / 60.0;

/// Supply and tank (gauge pressures, Pa).
#[derive(Clone, Debug, PartialEq)]
pub struct SupplyParams {
    /// Constant supply pressure (Pa). Paper, Sect. III: 19.0 MPa.
    pub supply_pressure_pa: f64,
    /// Tank (return) pressure (Pa). REFERENCE §7 set A: 0.59 MPa (§5 uses 1 MPa).
    pub tank_pressure_pa: f64,
    /// Cylinder-port relief setting (Pa): a plausible 2 MPa above supply, not from the paper.
    pub relief_pressure_pa: f64,
    /// Relief valve flow gain above its setting (m³/s per Pa): 100 l/min at 1 MPa over.
    pub relief_gain_m3_s_pa: f64,
    /// Cavitation floor (Pa, gauge): pressures are not allowed below it.
    pub min_pressure_pa: f64,
    /// Pump ripple amplitude as a fraction of the supply pressure (0 = none).
    pub ripple_fraction: f64,
    /// Ripple frequency (Hz): pistons × shaft speed.
    pub ripple_hz: f64,
}

impl SupplyParams {
    /// The supply pressure at time t (Pa): constant plus the piston pump's ripple.
    pub fn supply_at(&self, t_s: f64) -> f64 {
        if self.ripple_fraction == 0.0 {
            return self.supply_pressure_pa;
        }
        self.supply_pressure_pa
            * (1.0 + self.ripple_fraction * (std::f64::consts::TAU * self.ripple_hz * t_s).sin())
    }
}

impl Default for SupplyParams {
    fn default() -> Self {
        SupplyParams {
            supply_pressure_pa: 19.0e6,
            tank_pressure_pa: 0.59e6,
            relief_pressure_pa: 21.0e6,
            relief_gain_m3_s_pa: 100.0 * LPM / 1.0e6,
            min_pressure_pa: 0.0,
            ripple_fraction: 0.0,
            ripple_hz: 225.0,
        }
    }
}

/// Oil properties.
#[derive(Clone, Debug, PartialEq)]
pub struct FluidParams {
    /// Effective bulk modulus of oil, hoses and cylinder at high pressure (Pa).
    /// REFERENCE §5: 800 MPa (HIAB XS 031 model); §7 sets 0.765 and 1.13 GPa. Calibrated to
    /// 0.9 GPa so that the halt test gives the paper's ω_n ≈ 18 rad/s (see `identify`).
    pub bulk_modulus_pa: f64,
    /// Pressure scale over which entrained air softens the oil near p_min (Pa); 0 = constant β.
    pub air_knee_pa: f64,
    /// β(p_min) / β_0: the softest the oil gets at the cavitation floor.
    pub min_bulk_fraction: f64,
}

impl Default for FluidParams {
    fn default() -> Self {
        FluidParams {
            bulk_modulus_pa: 0.9e9,
            air_knee_pa: 0.5e6,
            min_bulk_fraction: 0.1,
        }
    }
}

impl FluidParams {
    /// Effective bulk modulus at gauge pressure p (Pa).
    pub fn bulk_modulus(&self, p_pa: f64, min_pressure_pa: f64) -> f64 {
        if self.air_knee_pa <= 0.0 {
            return self.bulk_modulus_pa;
        }
        let r = (p_pa - min_pressure_pa).max(0.0) / self.air_knee_pa;
        let r2 = r * r;
        self.bulk_modulus_pa * (1.0 - (1.0 - self.min_bulk_fraction) / (1.0 + r2))
    }
}

/// Servo valve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ValveParams {
    /// Nominal flow per control notch at full spool (m³/s). Paper Sect. III: 100 l/min.
    pub nominal_flow_m3_s: f64,
    /// Pressure drop per notch at which the nominal flow is rated (Pa). Paper: 3.5 MPa.
    pub nominal_dp_pa: f64,
    /// Small-signal spool bandwidth (Hz). Paper Sect. III: 100 Hz for a ±5 % input.
    pub bandwidth_hz: f64,
    /// Spool damping ratio. REFERENCE §5: 0.707.
    pub damping: f64,
    /// Spool slew limit (normalised stroke per second): full stroke in 20 ms, in the range of
    /// NG10 servo-solenoid valves; well above the 31/s that ±5 % at 100 Hz needs.
    pub slew_rate_per_s: f64,
    /// Laminar transition pressure drop (Pa). REFERENCE §5 (Chrono): 2 bar.
    pub laminar_dp_pa: f64,
}

impl Default for ValveParams {
    fn default() -> Self {
        ValveParams {
            nominal_flow_m3_s: 100.0 * LPM,
            nominal_dp_pa: 3.5e6,
            bandwidth_hz: 100.0,
            damping: 0.707,
            slew_rate_per_s: 50.0,
            laminar_dp_pa: 2.0e5,
        }
    }
}

/// Seal friction of the cylinder.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionParams {
    /// Coulomb (sliding) friction (N). REFERENCE §5: 4000 N; §7 set A 2.25–3.3 kN. Calibrated
    /// to 2000 N so that the halt test gives the paper's δ_n ≈ 0.05 (Coulomb friction is what
    /// damps the halt oscillation; see `identify`).
    pub coulomb_n: f64,
    /// Breakaway (static) friction at the Stribeck peak (N), ≥ coulomb_n. Kept within
    /// 0.86 (F_S − F_C)/v_S < viscous, so the Stribeck dip never makes the net damping negative.
    pub static_n: f64,
    /// Stribeck velocity (m/s): how fast friction falls from static to Coulomb.
    pub stribeck_velocity_m_s: f64,
    /// Viscous friction (N s/m). REFERENCE §5: 3000 N s/m.
    pub viscous_n_s_m: f64,
    /// Velocity of the tanh smoothing through zero (m/s). REFERENCE §7: ≈ 7–8 mm/s, the most
    /// sensitive parameter (F_C / v_t acts as a large damper near rest).
    pub smoothing_velocity_m_s: f64,
}

impl Default for FrictionParams {
    fn default() -> Self {
        FrictionParams {
            coulomb_n: 2000.0,
            static_n: 2150.0,
            stribeck_velocity_m_s: 0.05,
            viscous_n_s_m: 3000.0,
            smoothing_velocity_m_s: 0.0075,
        }
    }
}

impl FrictionParams {
    /// Friction force opposing motion at velocity v (N, same sign as v).
    pub fn force(&self, v_m_s: f64) -> f64 {
        let s = (v_m_s / self.stribeck_velocity_m_s).powi(2);
        let level = self.coulomb_n + (self.static_n - self.coulomb_n) * (-s).exp();
        level * (v_m_s / self.smoothing_velocity_m_s).tanh() + self.viscous_n_s_m * v_m_s
    }
}

impl FrictionParams {
    /// [`FrictionParams::force`] and [`FrictionParams::slope`] at one velocity, sharing their
    /// exponential and tanh (bit-identical to the two calls).
    pub fn force_and_slope(&self, v_m_s: f64) -> (f64, f64) {
        let x = v_m_s / self.stribeck_velocity_m_s;
        let e = (-x * x).exp();
        let level = self.coulomb_n + (self.static_n - self.coulomb_n) * e;
        let dlevel = (self.static_n - self.coulomb_n) * e * (-2.0 * x / self.stribeck_velocity_m_s);
        let th = (v_m_s / self.smoothing_velocity_m_s).tanh();
        (
            level * th + self.viscous_n_s_m * v_m_s,
            dlevel * th
                + level * (1.0 - th * th) / self.smoothing_velocity_m_s
                + self.viscous_n_s_m,
        )
    }

    /// dF/dv of [`FrictionParams::force`] (N s/m).
    pub fn slope(&self, v_m_s: f64) -> f64 {
        let x = v_m_s / self.stribeck_velocity_m_s;
        let e = (-x * x).exp();
        let level = self.coulomb_n + (self.static_n - self.coulomb_n) * e;
        let dlevel = (self.static_n - self.coulomb_n) * e * (-2.0 * x / self.stribeck_velocity_m_s);
        let th = (v_m_s / self.smoothing_velocity_m_s).tanh();
        dlevel * th + level * (1.0 - th * th) / self.smoothing_velocity_m_s + self.viscous_n_s_m
    }
}

/// End-of-stroke cushions and stops.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CushionParams {
    /// Length of the cushion zone at each end (m): plausible 25 mm.
    pub length_m: f64,
    /// Cushion damping reached at the very end when moving into it (N s/m): plausible.
    pub damping_n_s_m: f64,
    /// Stiffness of the mechanical stop beyond the stroke (N/m). REFERENCE §5: 1e7 N/m.
    pub stop_stiffness_n_m: f64,
    /// Damping of the mechanical stop (N s/m). REFERENCE §5: 5e3 N s/m.
    pub stop_damping_n_s_m: f64,
}

impl Default for CushionParams {
    fn default() -> Self {
        CushionParams {
            length_m: 0.025,
            damping_n_s_m: 2.0e5,
            stop_stiffness_n_m: 1.0e7,
            stop_damping_n_s_m: 5.0e3,
        }
    }
}

/// One cylinder with its valve.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct CylinderParams {
    /// Piston (bore) diameter (m). Paper Sect. III: ø80 mm.
    pub bore_m: f64,
    /// Rod diameter (m). Paper Sect. III: ø45 mm.
    pub rod_m: f64,
    /// A through rod (double-rod cylinder): both chambers have the annulus area. The draw-wire
    /// paper's actuator model (seeds/001_…, eqs. 2–5: one area A, the load pressure P_L) is
    /// such a symmetric cylinder.
    #[serde(default)]
    pub double_rod: bool,
    /// Stroke (m). Paper Sect. III: 545 mm. Must match the stroke the URDF joint limits imply.
    pub stroke_m: f64,
    /// Dead volume of the piston-side chamber and its hose (m³). REFERENCE §5: 3–5 L; §7 ≈ 2.75 L.
    pub dead_volume_a_m3: f64,
    /// Dead volume of the rod-side chamber and its hose (m³).
    pub dead_volume_b_m3: f64,
    /// Internal leakage across the piston (m³/s per Pa): a good seal, 1.2 cm³/min at 10 MPa.
    pub leakage_m3_s_pa: f64,
    pub friction: FrictionParams,
    pub cushion: CushionParams,
    pub valve: ValveParams,
}

impl Default for CylinderParams {
    fn default() -> Self {
        CylinderParams {
            bore_m: 0.080,
            rod_m: 0.045,
            double_rod: false,
            stroke_m: 0.545,
            dead_volume_a_m3: 2.75e-3,
            dead_volume_b_m3: 3.0e-3,
            leakage_m3_s_pa: 2.0e-15,
            friction: FrictionParams::default(),
            cushion: CushionParams::default(),
            valve: ValveParams::default(),
        }
    }
}

/// The dynamic state of one valve + cylinder.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatorState {
    /// Normalised spool position.
    pub spool: f64,
    /// Spool rate (1/s).
    pub spool_rate: f64,
    /// Piston-side pressure (Pa, gauge).
    pub pa_pa: f64,
    /// Rod-side pressure (Pa, gauge).
    pub pb_pa: f64,
    /// Oil delivered into chamber A since the start (valve flow − leakage − relief, m³).
    pub vol_in_a_m3: f64,
    /// Oil delivered into chamber B since the start (m³).
    pub vol_in_b_m3: f64,
}

/// The force a cylinder exerts, by source (N; positive pushes the anchors apart).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CylinderForce {
    pub pressure_n: f64,
    pub friction_n: f64,
    pub cushion_n: f64,
    pub total_n: f64,
}

/// Flows at one instant (m³/s), positive in the named direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows {
    pub p_to_a: f64,
    pub a_to_t: f64,
    pub p_to_b: f64,
    pub b_to_t: f64,
    pub a_to_b_leak: f64,
    pub relief_a: f64,
    pub relief_b: f64,
}

impl Flows {
    pub fn net_a(&self) -> f64 {
        self.p_to_a - self.a_to_t - self.a_to_b_leak - self.relief_a
    }
    pub fn net_b(&self) -> f64 {
        self.p_to_b - self.b_to_t + self.a_to_b_leak - self.relief_b
    }
}

/// A valve-controlled cylinder: parameters and the geometry that ties it to its anchors.
#[derive(Clone, Debug)]
pub struct Actuator {
    pub cyl: CylinderParams,
    pub supply: SupplyParams,
    pub fluid: FluidParams,
    /// Pin-to-pin length when fully retracted (m).
    pub retracted_length_m: f64,
    /// Piston area (m²).
    pub area_a_m2: f64,
    /// Annulus area (m²).
    pub area_b_m2: f64,
    /// Orifice coefficient per notch (m³/s per √Pa).
    pub k_v: f64,
    /// The spool transition matrix of the last substep length used: (h, exp(A h)).
    spool_phi: std::cell::Cell<(f64, [f64; 4])>,
}

/// exp(A h) for the spool error dynamics d/dt [e, ė] = [[0, 1], [−ω², −2ζω]] [e, ė], by scaling
/// and squaring a Taylor series (valid for any damping). Row-major [a, b, c, d].
pub fn spool_transition(w: f64, zeta: f64, h: f64) -> [f64; 4] {
    let a = [0.0, h, -w * w * h, -2.0 * zeta * w * h];
    let norm = a.iter().map(|x: &f64| x.abs()).fold(0.0, f64::max);
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.25 {
        scale *= 0.5;
        squarings += 1;
    }
    let m = a.map(|x| x * scale);
    let mul = |p: [f64; 4], q: [f64; 4]| {
        [
            p[0] * q[0] + p[1] * q[2],
            p[0] * q[1] + p[1] * q[3],
            p[2] * q[0] + p[3] * q[2],
            p[2] * q[1] + p[3] * q[3],
        ]
    };
    let mut term = [1.0, 0.0, 0.0, 1.0];
    let mut sum = term;
    for k in 1..=12 {
        term = mul(term, m).map(|x| x / k as f64);
        for i in 0..4 {
            sum[i] += term[i];
        }
    }
    for _ in 0..squarings {
        sum = mul(sum, sum);
    }
    sum
}

/// Signed square root, regularised below `p_lam` by the C¹ odd cubic √p_lam (5r − r³)/4.
pub fn regularised_sqrt(dp: f64, p_lam: f64) -> f64 {
    if dp.abs() >= p_lam {
        dp.signum() * dp.abs().sqrt()
    } else {
        let r = dp / p_lam;
        p_lam.sqrt() * (5.0 * r - r * r * r) / 4.0
    }
}

impl Actuator {
    pub fn new(
        cyl: CylinderParams,
        supply: SupplyParams,
        fluid: FluidParams,
        retracted_length_m: f64,
    ) -> Self {
        let bore_area = std::f64::consts::PI * cyl.bore_m * cyl.bore_m / 4.0;
        let area_b_m2 = bore_area - std::f64::consts::PI * cyl.rod_m * cyl.rod_m / 4.0;
        let area_a_m2 = if cyl.double_rod { area_b_m2 } else { bore_area };
        let k_v = cyl.valve.nominal_flow_m3_s / cyl.valve.nominal_dp_pa.sqrt();
        Actuator {
            cyl,
            supply,
            fluid,
            retracted_length_m,
            area_a_m2,
            area_b_m2,
            k_v,
            spool_phi: std::cell::Cell::new((f64::NAN, [0.0; 4])),
        }
    }

    /// Piston position from the retracted end (m); may leave [0, stroke] against the stops.
    pub fn piston_position(&self, length_m: f64) -> f64 {
        length_m - self.retracted_length_m
    }

    /// Chamber volumes (m³) at a cylinder length, each at least a tenth of its dead volume.
    pub fn chamber_volumes(&self, length_m: f64) -> (f64, f64) {
        let s = self.piston_position(length_m).clamp(0.0, self.cyl.stroke_m);
        (
            self.cyl.dead_volume_a_m3 + self.area_a_m2 * s,
            self.cyl.dead_volume_b_m3 + self.area_b_m2 * (self.cyl.stroke_m - s),
        )
    }

    /// Valve, leakage and relief flows at spool x and chamber pressures (constant supply).
    pub fn flows(&self, x: f64, pa: f64, pb: f64) -> Flows {
        self.flows_at(x, pa, pb, self.supply.supply_pressure_pa)
    }

    /// Valve, leakage and relief flows with the supply at `ps` (Pa).
    pub fn flows_at(&self, x: f64, pa: f64, pb: f64, ps: f64) -> Flows {
        let sp = &self.supply;
        let lam = self.cyl.valve.laminar_dp_pa;
        let g = |dp: f64| regularised_sqrt(dp, lam);
        let mut f = Flows::default();
        if x > 0.0 {
            f.p_to_a = self.k_v * x * g(ps - pa);
            f.b_to_t = self.k_v * x * g(pb - sp.tank_pressure_pa);
        } else if x < 0.0 {
            f.p_to_b = self.k_v * -x * g(ps - pb);
            f.a_to_t = self.k_v * -x * g(pa - sp.tank_pressure_pa);
        }
        f.a_to_b_leak = self.cyl.leakage_m3_s_pa * (pa - pb);
        f.relief_a = sp.relief_gain_m3_s_pa * (pa - sp.relief_pressure_pa).max(0.0);
        f.relief_b = sp.relief_gain_m3_s_pa * (pb - sp.relief_pressure_pa).max(0.0);
        f
    }

    /// d/dt of (p_A, p_B, V_in,A, V_in,B) at spool x, length L and rate v.
    fn derivatives(&self, x: f64, y: [f64; 4], length_m: f64, v_m_s: f64, ps: f64) -> [f64; 4] {
        let (va, vb) = self.chamber_volumes(length_m);
        let f = self.flows_at(x, y[0], y[1], ps);
        let (qa, qb) = (f.net_a(), f.net_b());
        let pmin = self.supply.min_pressure_pa;
        [
            self.fluid.bulk_modulus(y[0], pmin) / va * (qa - self.area_a_m2 * v_m_s),
            self.fluid.bulk_modulus(y[1], pmin) / vb * (qb + self.area_b_m2 * v_m_s),
            qa,
            qb,
        ]
    }

    /// Advances spool and pressures by `dt` in `substeps` RK4 steps, the valve command `u` held
    /// and the cylinder moving from `length_m` at constant rate `v_m_s`, starting at t = 0.
    pub fn step(
        &self,
        s: &mut ActuatorState,
        u: f64,
        length_m: f64,
        v_m_s: f64,
        dt: f64,
        substeps: usize,
    ) {
        self.step_at(s, u, length_m, v_m_s, dt, substeps, 0.0)
    }

    /// [`Actuator::step`] from time `t0_s` (the pump ripple's phase); the supply pressure is
    /// taken at each substep's midpoint.
    #[allow(clippy::too_many_arguments)]
    pub fn step_at(
        &self,
        s: &mut ActuatorState,
        u: f64,
        length_m: f64,
        v_m_s: f64,
        dt: f64,
        substeps: usize,
        t0_s: f64,
    ) {
        let h = dt / substeps as f64;
        let u = u.clamp(-1.0, 1.0);
        let vp = &self.cyl.valve;
        let w = 2.0 * std::f64::consts::PI * vp.bandwidth_hz;
        let phi = match self.spool_phi.get() {
            (ch, phi) if ch == h => phi,
            _ => {
                let phi = spool_transition(w, vp.damping, h);
                self.spool_phi.set((h, phi));
                phi
            }
        };
        let max_dx = vp.slew_rate_per_s * h;
        for k in 0..substeps {
            // Spool: the exact discrete-time solution of the linear second-order model over h
            // (command held), then the slew and stroke limits.
            let x0 = s.spool;
            let (e0, y0) = (s.spool - u, s.spool_rate);
            let e1 = phi[0] * e0 + phi[1] * y0;
            let y1 = phi[2] * e0 + phi[3] * y0;
            s.spool = x0 + (u + e1 - x0).clamp(-max_dx, max_dx);
            s.spool_rate = y1.clamp(-vp.slew_rate_per_s, vp.slew_rate_per_s);
            if s.spool.abs() > 1.0 {
                s.spool = s.spool.signum();
                s.spool_rate = 0.0;
            }
            let x = 0.5 * (x0 + s.spool);
            // Pressures and delivered volumes: RK4 with the length moving linearly.
            let l0 = length_m + v_m_s * h * k as f64;
            let y = [s.pa_pa, s.pb_pa, s.vol_in_a_m3, s.vol_in_b_m3];
            let add = |a: [f64; 4], b: [f64; 4], c: f64| {
                [
                    a[0] + b[0] * c,
                    a[1] + b[1] * c,
                    a[2] + b[2] * c,
                    a[3] + b[3] * c,
                ]
            };
            let ps = self.supply.supply_at(t0_s + (k as f64 + 0.5) * h);
            let k1 = self.derivatives(x, y, l0, v_m_s, ps);
            let k2 = self.derivatives(x, add(y, k1, h / 2.0), l0 + v_m_s * h / 2.0, v_m_s, ps);
            let k3 = self.derivatives(x, add(y, k2, h / 2.0), l0 + v_m_s * h / 2.0, v_m_s, ps);
            let k4 = self.derivatives(x, add(y, k3, h), l0 + v_m_s * h, v_m_s, ps);
            let pmin = self.supply.min_pressure_pa;
            let next = |i: usize| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            // The floor; a NaN stays NaN so that the loop's bound check sees a blow-up.
            let floor = |p: f64| if p < pmin { pmin } else { p };
            s.pa_pa = floor(next(0));
            s.pb_pa = floor(next(1));
            s.vol_in_a_m3 = next(2);
            s.vol_in_b_m3 = next(3);
        }
    }

    /// The force on the anchors at the current pressures, length and rate.
    pub fn force(&self, s: &ActuatorState, length_m: f64, v_m_s: f64) -> CylinderForce {
        self.force_with_friction(s, length_m, v_m_s, self.cyl.friction.force(v_m_s))
    }

    /// [`Actuator::force`] and [`Actuator::damping`] at one (L, v), in one pass.
    pub fn force_and_damping(
        &self,
        s: &ActuatorState,
        length_m: f64,
        v_m_s: f64,
    ) -> (CylinderForce, f64) {
        let (friction_n, slope) = self.cyl.friction.force_and_slope(v_m_s);
        let cushion_damping = self.cushion_damping(self.piston_position(length_m), v_m_s);
        (
            self.force_with_friction(s, length_m, v_m_s, friction_n),
            slope.max(0.0) + cushion_damping,
        )
    }

    /// The anchor force given the friction force at rate v.
    fn force_with_friction(
        &self,
        s: &ActuatorState,
        length_m: f64,
        v_m_s: f64,
        friction_n: f64,
    ) -> CylinderForce {
        let pressure_n = s.pa_pa * self.area_a_m2 - s.pb_pa * self.area_b_m2;
        let cushion_n = self.cushion_force(length_m, v_m_s);
        CylinderForce {
            pressure_n,
            friction_n,
            cushion_n,
            total_n: pressure_n - friction_n + cushion_n,
        }
    }

    /// Cushion damping inside the last `length_m` of each end when moving into it, and a stiff
    /// stop beyond the stroke (N, positive extends).
    pub fn cushion_force(&self, length_m: f64, v_m_s: f64) -> f64 {
        let c = &self.cyl.cushion;
        let s = self.piston_position(length_m);
        let spring = if s < 0.0 {
            c.stop_stiffness_n_m * -s
        } else if s > self.cyl.stroke_m {
            -c.stop_stiffness_n_m * (s - self.cyl.stroke_m)
        } else {
            0.0
        };
        spring - self.cushion_damping(s, v_m_s) * v_m_s
    }

    /// Damping coefficient of the cushion and stop at piston position s moving at v (N s/m):
    /// rising linearly to `damping_n_s_m` across the cushion zone when moving into an end, plus
    /// the stop's damping beyond the stroke.
    fn cushion_damping(&self, s: f64, v_m_s: f64) -> f64 {
        let c = &self.cyl.cushion;
        let stroke = self.cyl.stroke_m;
        let depth = if v_m_s < 0.0 {
            c.length_m - s
        } else if v_m_s > 0.0 {
            s - (stroke - c.length_m)
        } else {
            0.0
        };
        let mut d = c.damping_n_s_m * (depth / c.length_m).clamp(0.0, 1.0);
        if (s < 0.0 && v_m_s < 0.0) || (s > stroke && v_m_s > 0.0) {
            d += c.stop_damping_n_s_m;
        }
        d
    }

    /// The local damping of the cylinder's velocity-dependent forces at (L, v): the slope of
    /// friction plus the cushion's and stop's damping (N s/m, ≥ 0). The loop hands this part to
    /// the multibody's implicit joint damping and applies only the rest explicitly, so that the
    /// steep friction smoothing (F_C/v_t ≈ 3e5 N s/m) stays stable on light bodies.
    pub fn damping(&self, length_m: f64, v_m_s: f64) -> f64 {
        self.cyl.friction.slope(v_m_s).max(0.0)
            + self.cushion_damping(self.piston_position(length_m), v_m_s)
    }

    /// Chamber pressures that hold the static force `force_n` (positive pushes) at rest: the
    /// non-holding chamber sits at `low_pressure_pa`, the holding one balances the load.
    pub fn equilibrium_pressures(
        &self,
        force_n: f64,
        low_pressure_pa: f64,
    ) -> Result<(f64, f64), String> {
        let (pa, pb) = if force_n >= 0.0 {
            (
                (force_n + low_pressure_pa * self.area_b_m2) / self.area_a_m2,
                low_pressure_pa,
            )
        } else {
            (
                low_pressure_pa,
                (low_pressure_pa * self.area_a_m2 - force_n) / self.area_b_m2,
            )
        };
        let relief = self.supply.relief_pressure_pa;
        if pa > relief || pb > relief {
            return Err(format!(
                "holding {} kN needs p_A = {} MPa, p_B = {} MPa, above the relief setting {} MPa",
                crate::error::num(force_n / 1e3, 1),
                crate::error::num(pa / 1e6, 2),
                crate::error::num(pb / 1e6, 2),
                crate::error::num(relief / 1e6, 2)
            ));
        }
        Ok((pa, pb))
    }
}

#[cfg(test)]
mod tests;
