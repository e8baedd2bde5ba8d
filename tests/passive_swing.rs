//! Rule: with the hydraulics off the boom is a conservative double pendulum: its mechanical
//! energy stays constant, and Rapier's multibody follows an independent integration of the same
//! URDF (Lagrangian dynamics M(q)q̈ + C(q, q̇)q̇ = τ_g(q), M from the model's body Jacobians, C
//! by differentiating M, integrated by RK4 at a fine step).

mod common;

use boomlab::model::MachineModel;
use nalgebra::{DMatrix, DVector, Vector3};

fn mass_matrix(m: &MachineModel, q: &[f64]) -> DMatrix<f64> {
    m.mass_matrix(q)
}

/// q̈ from the Lagrangian: M q̈ = τ_g − (Ṁ q̇ − ½ ∂(q̇ᵀ M q̇)/∂q), derivatives by central differences.
fn accel(m: &MachineModel, g: &Vector3<f64>, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let n = q.len();
    let h = 1e-6;
    let qdv = DVector::from_column_slice(qd);
    let mut mdot = DMatrix::zeros(n, n);
    let mut dke = DVector::zeros(n);
    for k in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[k] += h;
        qm[k] -= h;
        let dm = (mass_matrix(m, &qp) - mass_matrix(m, &qm)) / (2.0 * h);
        mdot += &dm * qd[k];
        dke[k] = 0.5 * (qdv.transpose() * &dm * &qdv)[(0, 0)];
    }
    let tau = DVector::from_vec(m.gravity_torques(q, g));
    let rhs = tau - (&mdot * &qdv - dke);
    mass_matrix(m, q)
        .lu()
        .solve(&rhs)
        .unwrap()
        .iter()
        .copied()
        .collect()
}

fn rk4(m: &MachineModel, g: &Vector3<f64>, q0: &[f64], t_end: f64, h: f64) -> Vec<(f64, Vec<f64>)> {
    let n = q0.len();
    let mut y: Vec<f64> = q0
        .iter()
        .copied()
        .chain(std::iter::repeat_n(0.0, n))
        .collect();
    let f = |y: &[f64]| -> Vec<f64> {
        let a = accel(m, g, &y[..n], &y[n..]);
        y[n..].iter().copied().chain(a).collect()
    };
    let steps = (t_end / h).round() as usize;
    let mut out = vec![(0.0, q0.to_vec())];
    for s in 0..steps {
        let k1 = f(&y);
        let y2: Vec<f64> = y.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = f(&y2);
        let y3: Vec<f64> = y.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = f(&y3);
        let y4: Vec<f64> = y.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = f(&y4);
        for i in 0..2 * n {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out.push(((s + 1) as f64 * h, y[..n].to_vec()));
    }
    out
}

#[test]
fn mechanical_energy_is_conserved_in_the_passive_swing() {
    let (rec, sim) = common::run("hiab_passive_swing.toml", &[]);
    let g = sim.gravity_w();
    let (q1, q2) = (rec.column("lift_q"), rec.column("tilt_q"));
    let (v1, v2) = (rec.column("lift_qd"), rec.column("tilt_qd"));
    // Energy from the model (independent of Rapier's body velocities) and from Rapier's bodies.
    let e_model: Vec<f64> = (0..q1.len())
        .map(|k| {
            sim.model()
                .mechanical_energy(&[q1[k], q2[k]], &[v1[k], v2[k]], &g)
        })
        .collect();
    let e_rapier = rec.column("energy_j");
    let e0 = e_model[0];
    // The scale: the largest kinetic energy of the swing (potential turned into motion).
    let ke_max = (0..q1.len())
        .map(|k| {
            sim.model()
                .mechanical_energy(&[q1[k], q2[k]], &[v1[k], v2[k]], &g)
                - sim
                    .model()
                    .mechanical_energy(&[q1[k], q2[k]], &[0.0, 0.0], &g)
        })
        .fold(0.0, f64::max);
    assert!(ke_max > 2e3, "the boom really swings: {ke_max} J");
    let drift = e_model.iter().map(|e| (e - e0).abs()).fold(0.0, f64::max);
    assert!(
        drift < 0.005 * ke_max,
        "energy drifted {drift:.1} J of a {ke_max:.0} J swing"
    );
    let disagree = common::max_abs_diff(&e_model, &e_rapier);
    assert!(
        disagree < 0.005 * ke_max,
        "model and Rapier energies differ by {disagree:.1} J"
    );
}

/// Largest joint-angle difference (rad) between Rapier at `hz` and the RK4 reference, and the swing.
fn mismatch(hz: &str) -> (f64, f64) {
    let rate = format!("rates.physics_hz={hz}");
    let (rec, sim) = common::run("hiab_passive_swing.toml", &["duration_s=2", &rate]);
    let q0 = [rec.column("lift_q")[0], rec.column("tilt_q")[0]];
    let reference = rk4(sim.model(), &sim.gravity_w(), &q0, 2.0, 1e-3);
    let t = rec.column("t");
    let (q1, q2) = (rec.column("lift_q"), rec.column("tilt_q"));
    let mut worst: f64 = 0.0;
    for (k, &tk) in t.iter().enumerate() {
        let idx = (tk / 1e-3).round() as usize;
        let (tr, qr) = &reference[idx];
        assert!((tr - tk).abs() < 1e-9);
        worst = worst.max((q1[k] - qr[0]).abs()).max((q2[k] - qr[1]).abs());
    }
    (worst, common::range(&q1).max(common::range(&q2)))
}

#[test]
fn rapier_multibody_matches_an_independent_lagrangian_integration() {
    let (coarse, _) = mismatch("2000");
    let (fine, swing) = mismatch("8000");
    assert!(swing > 0.5, "the swing is large: {swing} rad");
    assert!(
        fine < 0.01 * swing,
        "multibody and reference differ by {fine:.2e} rad over a {swing:.2} rad swing"
    );
    // The difference is the multibody's first-order time discretisation, not a model mismatch:
    // four times the rate cuts it about four times.
    assert!(
        fine < 0.4 * coarse,
        "2 kHz: {coarse:.2e} rad, 8 kHz: {fine:.2e} rad: not converging"
    );
}
