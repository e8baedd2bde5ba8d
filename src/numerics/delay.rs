//! An estimate against the truth it estimates: its delay, and what is left once the delay is
//! taken out. The delay d minimises the RMS of est(t) − truth(t − d) over whole-sample shifts
//! up to a bound, refined to a fraction of a sample by the parabola through the smallest RMS
//! and its two neighbours; the residual is that smallest RMS (noise and any distortion of the
//! signal's shape, with the lag removed).

/// The best delay (in samples, ≥ 0) of `est` against `truth` up to `max_shift` samples and the
/// RMS error at it; `None` for series shorter than twice the bound or of different lengths.
pub fn lag_and_residual(truth: &[f64], est: &[f64], max_shift: usize) -> Option<(f64, f64)> {
    let n = truth.len();
    if est.len() != n || n < 2 * max_shift + 2 {
        return None;
    }
    // Every shift is scored over the same samples k ∈ [max_shift, n).
    // Four partial sums (so that the loop vectorises; a run's summary calls this for every
    // joint and estimator, 51 shifts of 8000 samples each on the default scene).
    let ms = |d: usize| -> f64 {
        let m = n - max_shift;
        let (e, t) = (&est[max_shift..], &truth[max_shift - d..n - d]);
        let mut acc = [0.0f64; 4];
        let (mut ce, mut ct) = (e.chunks_exact(4), t.chunks_exact(4));
        for (a, b) in (&mut ce).zip(&mut ct) {
            for i in 0..4 {
                let x = a[i] - b[i];
                acc[i] += x * x;
            }
        }
        let mut sum = (acc[0] + acc[1]) + (acc[2] + acc[3]);
        for (a, b) in ce.remainder().iter().zip(ct.remainder()) {
            sum += (a - b) * (a - b);
        }
        sum / m as f64
    };
    let scores: Vec<f64> = (0..=max_shift).map(ms).collect();
    let (best, &s0) = scores
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let (mut lag, mut min) = (best as f64, s0);
    if best > 0 && best < max_shift {
        let (sm, sp) = (scores[best - 1], scores[best + 1]);
        let curv = sm - 2.0 * s0 + sp;
        if curv > 0.0 {
            let x = 0.5 * (sm - sp) / curv;
            lag += x;
            min = s0 - 0.25 * (sm - sp) * x;
        }
    }
    Some((lag, min.max(0.0).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_fractional_delay_and_the_noise_beside_it() {
        // Rule: a sine delayed by 3.4 samples with white noise of σ 0.05 gives back the delay
        // (to 0.05 sample: the mean-square error is parabolic in the shift to third order for
        // a sine sampled 50 times a period) and σ (to 5 %, 4000 samples).
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let w = std::f64::consts::TAU / 50.0;
        let truth: Vec<f64> = (0..4000).map(|k| (w * k as f64).sin()).collect();
        let est: Vec<f64> = (0..4000)
            .map(|k| {
                let n: f64 = StandardNormal.sample(&mut rng);
                (w * (k as f64 - 3.4)).sin() + 0.05 * n
            })
            .collect();
        let (lag, res) = lag_and_residual(&truth, &est, 20).unwrap();
        assert!((lag - 3.4).abs() < 0.05, "lag {lag}");
        assert!((res - 0.05).abs() < 0.0025, "residual {res}");
        assert!(lag_and_residual(&truth[..30], &est[..30], 20).is_none());
    }
}
