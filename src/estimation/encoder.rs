//! The truth and the encoder estimator: the encoder angle with the finite differences of the
//! HIAB paper's eqs. (17) and (18).

use crate::estimation::types::{Estimator, EstimatorInput, JointEstimate};
use crate::numerics::filters::{History6, FD_ACCELERATION, FD_VELOCITY};

/// The truth.
pub struct Truth;

impl Estimator for Truth {
    fn name(&self) -> &'static str {
        "truth"
    }
    fn update(&mut self, i: &EstimatorInput, out: &mut [JointEstimate]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = JointEstimate {
                q: i.q_true[j],
                qd: i.qd_true[j],
                qdd: i.qdd_true[j],
            };
        }
    }
}

/// Encoder angle with the finite differences (17), (18).
pub struct EncoderEstimator {
    hist: Vec<History6>,
}

impl EncoderEstimator {
    /// The estimator of `joints` joints, its histories empty.
    pub fn new(joints: usize) -> Self {
        EncoderEstimator {
            hist: vec![History6::default(); joints],
        }
    }
}

impl Estimator for EncoderEstimator {
    fn name(&self) -> &'static str {
        "encoder"
    }
    fn update(&mut self, i: &EstimatorInput, out: &mut [JointEstimate]) {
        let s = i.sensors.expect("encoder estimator has sensors");
        for (j, o) in out.iter_mut().enumerate() {
            self.hist[j].push(s.encoder_angles[j]);
            *o = JointEstimate {
                q: s.encoder_angles[j],
                qd: self.hist[j].apply(&FD_VELOCITY) / i.dt,
                qdd: self.hist[j].apply(&FD_ACCELERATION) / (i.dt * i.dt),
            };
        }
    }
}
