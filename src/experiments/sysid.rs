//! `boomlab sysid`: ARX identification from the draw-wire record (the draw-wire paper,
//! Sect. 3, its eq. (9) excitation and Fig. 6 fit).
//!
//! The model is A(q) y(k) = B(q) u(k) + e(k) with A = 1 + a_1 q⁻¹ + … + a_na q⁻na and
//! B = b_1 q^-nk + … (nb terms), fitted by least squares on the first half of the record; the
//! fit on the second half is the toolbox's "best fit", 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖) with ŷ the
//! model simulated from the measured input. y is the wire reading in metres, u the valve
//! command (−1…1), so gains are in 1/m.

use crate::error::Result;
use crate::experiments::toolkit::wire::{identify_arx, Identification};
use crate::scene::SceneSource;

/// `boomlab sysid`: the record of the scene and ARX(4, 4, 1) fitted to it.
pub fn sysid(source: &SceneSource, sets: &[String]) -> Result<Identification> {
    identify_arx(source, sets)
}

/// `sysid --json`.
pub fn identification_json(id: &Identification) -> serde_json::Value {
    serde_json::json!({
        "fit_percent": id.fit_percent,
        "a": id.arx.a,
        "b": id.arx.b,
        "nk": id.arx.nk,
        "ts_s": id.arx.ts,
        "samples": id.samples,
        "estimation_samples": id.estimation_samples,
        "residual_autocorr": id.residual_autocorr,
        "residual_input_xcorr": id.residual_input_xcorr,
        "bound_99": id.bound_99,
    })
}
