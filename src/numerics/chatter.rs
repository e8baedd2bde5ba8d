//! Valve-command chatter: the high-frequency part of a command signal.

/// The chatter of a valve-command series sampled at `rate_hz`: the largest RMS, over 0.5 s
/// windows stepped by 0.1 s, of the command less its centred 0.1 s moving average. The moving
/// average keeps what a path or a step asks for (below ≈5 Hz); what is left is oscillation and
/// noise. 0 for a series shorter than one window.
pub fn chatter(u: &[f64], rate_hz: f64) -> f64 {
    let half = ((0.05 * rate_hz).round() as usize).max(1);
    let win = ((0.5 * rate_hz).round() as usize).max(1);
    let step = ((0.1 * rate_hz).round() as usize).max(1);
    if u.len() < win {
        return 0.0;
    }
    let mut cum = Vec::with_capacity(u.len() + 1);
    cum.push(0.0);
    for v in u {
        cum.push(cum.last().unwrap() + v);
    }
    let mut sq = Vec::with_capacity(u.len() + 1);
    sq.push(0.0);
    for (i, v) in u.iter().enumerate() {
        let (a, b) = (i.saturating_sub(half), (i + half + 1).min(u.len()));
        let hp = v - (cum[b] - cum[a]) / (b - a) as f64;
        sq.push(sq.last().unwrap() + hp * hp);
    }
    (0..=u.len() - win)
        .step_by(step)
        .map(|i| ((sq[i + win] - sq[i]) / win as f64).sqrt())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Rule: chatter keeps what a path asks for and measures what oscillates: a path-like command
    // (a rest-to-rest quintic of 0.3 over 3.25 s) scores below 1e-4, a 10 Hz sine of amplitude
    // 0.02 riding on it scores its RMS 0.0141 within 5 % (the 0.1 s average cancels one period).
    #[test]
    fn chatter_separates_oscillation_from_the_commanded_motion() {
        let rate = 500.0;
        let path: Vec<f64> = (0..(5.0 * rate) as usize)
            .map(|k| {
                let t = k as f64 / rate;
                {
                    let s = ((t - 0.5) / 3.25).clamp(0.0, 1.0);
                    0.3 * s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
                }
            })
            .collect();
        assert!(chatter(&path, rate) < 1e-4, "{}", chatter(&path, rate));
        let shaken: Vec<f64> = path
            .iter()
            .enumerate()
            .map(|(k, v)| v + 0.02 * (std::f64::consts::TAU * 10.0 * k as f64 / rate).sin())
            .collect();
        let c = chatter(&shaken, rate);
        assert!((c / (0.02 / 2f64.sqrt()) - 1.0).abs() < 0.05, "{c}");
        assert_eq!(chatter(&shaken[..100], rate), 0.0);
    }
}
