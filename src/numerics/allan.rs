//! Allan deviation (IEEE Std 952) and the Gauss–Markov bias-instability fit.

/// Overlapping Allan deviation of cluster means `y` (each over `tau0` s) at cluster sizes `m`.
pub fn allan_deviation(y: &[f64], tau0: f64, ms: &[usize]) -> Vec<(f64, f64)> {
    let mut cum = Vec::with_capacity(y.len() + 1);
    cum.push(0.0);
    for v in y {
        cum.push(cum.last().unwrap() + v);
    }
    ms.iter()
        .filter(|&&m| 2 * m < y.len())
        .map(|&m| {
            let n = y.len() + 1 - 2 * m;
            let mut s = 0.0;
            for k in 0..n {
                let a = (cum[k + m] - cum[k]) / m as f64;
                let b = (cum[k + 2 * m] - cum[k + m]) / m as f64;
                s += (b - a) * (b - a);
            }
            (m as f64 * tau0, (0.5 * s / n as f64).sqrt())
        })
        .collect()
}

/// Allan variance of a unit-variance first-order Gauss–Markov process at x = τ/T_c.
pub fn gauss_markov_avar(x: f64) -> f64 {
    let e = (-x).exp();
    2.0 * (1.0 / x - (1.0 - e) / (x * x)) - (1.0 - e).powi(2) / (x * x)
}

/// The bias instability B from an Allan curve (τ, σ) with the fitted white-noise density
/// `n_fit` over a record of `duration_s` (see `boomlab allan`).
pub fn fit_bias_instability(curve: &[(f64, f64)], n_fit: f64, duration_s: f64) -> f64 {
    let pts: Vec<(f64, f64, f64)> = curve
        .iter()
        .filter(|(t, _)| *t >= 2.0 && *t <= duration_s / 20.0)
        .map(|&(t, s)| {
            // Relative variance of an overlapping Allan variance estimate ≈ τ/T (clusters).
            let w = (duration_s / t) / (s * s).powi(2);
            (t, s * s - n_fit * n_fit / (2.0 * t), w)
        })
        .collect();
    let mut best = (f64::INFINITY, 0.0);
    for k in 0..200 {
        let tc = 10f64.powf(k as f64 / 40.0); // 1 s … 1e5 s
        let (mut num, mut den) = (0.0, 0.0);
        for &(t, r, w) in &pts {
            let g = gauss_markov_avar(t / tc);
            num += w * g * r;
            den += w * g * g;
        }
        if den <= 0.0 {
            continue;
        }
        let var = (num / den).max(0.0);
        let cost: f64 = pts
            .iter()
            .map(|&(t, r, w)| w * (r - var * gauss_markov_avar(t / tc)).powi(2))
            .sum();
        if cost < best.0 {
            best = (cost, var);
        }
    }
    0.618 * best.1.sqrt() / 0.664
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_has_the_allan_deviation_of_a_rate_ramp() {
        // Rule (IEEE Std 952): a drift at rate R gives σ(τ) = R τ / √2, and a constant none.
        let (r, tau0) = (0.3, 0.05);
        let y: Vec<f64> = (0..2000).map(|k| r * tau0 * k as f64).collect();
        for (tau, s) in allan_deviation(&y, tau0, &[1, 10, 100, 999]) {
            assert!(
                (s - r * tau / 2f64.sqrt()).abs() < 1e-9 * r * tau,
                "τ {tau}: {s}"
            );
        }
        assert!(allan_deviation(&[2.5; 100], 1.0, &[1, 5, 20])
            .iter()
            .all(|&(_, s)| s == 0.0));
        // Clusters longer than half the record are left out.
        assert_eq!(allan_deviation(&y, tau0, &[1000]).len(), 0);
    }

    #[test]
    fn the_gauss_markov_allan_variance_has_its_limits() {
        // Rule: for τ ≫ T_c the process averages like white noise, σ² → 2 T_c/τ; for τ ≪ T_c it
        // is a random walk, σ² → 2τ/(3 T_c); the hump peaks at 0.618².
        let x = 1e4;
        assert!((gauss_markov_avar(x) * x / 2.0 - 1.0).abs() < 1e-3);
        let x = 1e-3;
        assert!((gauss_markov_avar(x) * 1.5 / x - 1.0).abs() < 1e-2);
        let peak = (1..400)
            .map(|k| gauss_markov_avar(k as f64 * 0.01))
            .fold(0.0, f64::max);
        assert!((peak.sqrt() - 0.618).abs() < 2e-3, "{}", peak.sqrt());
    }
}
