//! The phasor of a sampled sinusoid by least squares.

use nalgebra::{Complex, DMatrix, DVector};

/// The fitted window's length in whole periods at `freq_hz`: the least number covering `window_s`.
pub fn whole_periods(window_s: f64, freq_hz: f64) -> f64 {
    (window_s * freq_hz).ceil().max(1.0)
}

/// The phasor of `y` at `freq_hz` over the samples with t in [t0, t0 + n/f), n the least whole
/// number of periods covering `window_s`: least squares on sin, cos, 1 and t.
pub fn phasor(
    t: &[f64],
    y: &[f64],
    freq_hz: f64,
    t_ref: f64,
    t0: f64,
    window_s: f64,
) -> Complex<f64> {
    let t1 = t0 + whole_periods(window_s, freq_hz) / freq_hz;
    let sel: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= t0 && t[k] < t1).collect();
    let w = 2.0 * std::f64::consts::PI * freq_hz;
    let a = DMatrix::from_fn(sel.len(), 4, |r, c| {
        let tk = t[sel[r]];
        match c {
            0 => (w * (tk - t_ref)).sin(),
            1 => (w * (tk - t_ref)).cos(),
            2 => 1.0,
            _ => tk - t0,
        }
    });
    let b = DVector::from_iterator(sel.len(), sel.iter().map(|&k| y[k]));
    // s sin(ωτ) + c cos(ωτ) = A sin(ωτ + φ) with s = A cos φ, c = A sin φ: against the input
    // sin(ωτ) its phasor A e^{jφ} is s + j c.
    match a.svd(true, true).solve(&b, 1e-12) {
        Ok(x) => Complex::new(x[0], x[1]),
        Err(_) => Complex::new(f64::NAN, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn phasor_recovers_a_sine_on_a_drifting_line() {
        // Rule: the least-squares phasor of A sin(ωt + φ) + a + b t is A e^{jφ}, exactly.
        let f = 3.0;
        let t: Vec<f64> = (0..2000).map(|k| k as f64 * 0.002).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                0.7 * (2.0 * std::f64::consts::PI * f * (t - 0.1) + 0.4).sin() + 2.0 - 0.3 * t
            })
            .collect();
        let c = phasor(&t, &y, f, 0.1, 1.0, 2.0);
        assert!((c.norm() - 0.7).abs() < 1e-9, "{c}");
        assert!((c.arg() - 0.4).abs() < 1e-9, "{c}");
    }
}
