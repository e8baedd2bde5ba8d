//! Damped modes of a sampled signal by the matrix-pencil method.

/// One damped mode found in a signal: x(t) ∋ 2|r| e^{−σt} cos(ω_d t + φ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Undamped natural frequency |s| (rad/s).
    pub omega_n: f64,
    /// Damping ratio −Re(s)/|s|.
    pub zeta: f64,
    /// Amplitude of the mode at the window's start (signal units).
    pub amplitude: f64,
}

/// The damped oscillatory modes of a uniformly sampled signal, by the matrix-pencil method
/// (Hua & Sarkar 1990): poles z = e^{sTs} from the rank-`order` shift structure of the signal's
/// Hankel matrix, amplitudes by least squares. Sorted by frequency.
pub fn pencil_modes(x: &[f64], ts: f64, order: usize) -> Vec<Mode> {
    use nalgebra::{Complex, DMatrix, DVector};
    let n = x.len();
    if n < 3 * order + 3 {
        return Vec::new();
    }
    let l = n / 3;
    let y = DMatrix::from_fn(n - l, l + 1, |i, j| x[i + j]);
    let svd = y.svd(false, true);
    let Some(vt) = svd.v_t else { return Vec::new() };
    let m = order.min(vt.nrows());
    let v = vt.rows(0, m).transpose(); // (l+1) × m
    let v1 = v.rows(0, l).into_owned();
    let v2 = v.rows(1, l).into_owned();
    let Ok(pinv) = v1.pseudo_inverse(1e-12) else {
        return Vec::new();
    };
    let a = pinv * v2; // m × m, eigenvalues = poles
    let poles = a.complex_eigenvalues();
    // Amplitudes: x[k] = Σ r_i z_i^k, least squares.
    let zs: Vec<Complex<f64>> = poles.iter().copied().collect();
    let vand = DMatrix::from_fn(n, zs.len(), |k, i| zs[i].powu(k as u32));
    let rhs = DVector::from_iterator(n, x.iter().map(|&v| Complex::new(v, 0.0)));
    let Ok(res) = vand.svd(true, true).solve(&rhs, 1e-12) else {
        return Vec::new();
    };
    let mut modes: Vec<Mode> = zs
        .iter()
        .zip(res.iter())
        .filter_map(|(z, r)| {
            let s = z.ln() / ts;
            (s.im > 1e-6 && z.norm() > 0.0).then(|| Mode {
                omega_n: s.norm(),
                zeta: -s.re / s.norm(),
                amplitude: 2.0 * r.norm(),
            })
        })
        .collect();
    modes.sort_by(|p, q| p.omega_n.total_cmp(&q.omega_n));
    modes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pencil_recovers_two_damped_modes() {
        // Rule: a sum of two exponentially damped cosines gives back their natural frequencies,
        // damping ratios and amplitudes (the exact signal, so to 1e-6), sorted by frequency.
        let ts = 0.002;
        let modes = [(18.0, 0.05, 0.4), (45.0, 0.12, 0.1)];
        let x: Vec<f64> = (0..600)
            .map(|k| {
                let t = k as f64 * ts;
                modes
                    .iter()
                    .map(|&(wn, z, a): &(f64, f64, f64)| {
                        let wd = wn * (1.0 - z * z).sqrt();
                        a * (-z * wn * t).exp() * (wd * t).cos()
                    })
                    .sum()
            })
            .collect();
        let got = pencil_modes(&x, ts, 4);
        assert_eq!(got.len(), 2, "{got:?}");
        for (m, &(wn, z, a)) in got.iter().zip(&modes) {
            assert!((m.omega_n - wn).abs() < 1e-6 * wn, "{m:?}");
            assert!((m.zeta - z).abs() < 1e-6, "{m:?}");
            assert!((m.amplitude - a).abs() < 1e-6, "{m:?}");
        }
        // Too short a record has no modes.
        assert!(pencil_modes(&x[..10], ts, 4).is_empty());
    }
}
