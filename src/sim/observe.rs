//! What an outside controller sees at a tick, as one flat vector of `f64` in a fixed layout
//! (the Python package's `Observation` and the lockstep socket's observation frame): what a
//! real controller would have (the sensors' readings, the built-in estimates, the fed-back
//! estimate, the references) and, in a group of its own, the ground truth for scoring.

use super::Sim;
use crate::sensors::position::PositionSensor;
use crate::sensors::SensorChannel;
use crate::telemetry::{Channel, CylinderSignal, Quantity};

/// The observation's groups, in vector order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObsGroup {
    /// `t`: the tick's time (s).
    Time,
    /// `J_q_ref` per joint, `tip_x_ref`, `tip_y_ref` (the path's, or the initial pose held).
    Reference,
    /// `J_q_fb`, `J_qd_fb`, `J_qdd_fb` per joint: the `estimation.feedback` estimate after the
    /// GMA filter and dead zone, what the built-in controllers receive.
    Feedback,
    /// `J_q_est_<name>` … per estimator and joint: each built-in estimator's raw estimate.
    Estimates,
    /// The sensors' readings: each chip's measured axes `<chip>_<axis>` (m/s², rad/s), each
    /// joint's encoder `J_enc` (rad or m), the linear position sensors (`J_wire`, `J_position`,
    /// m).
    Sensors,
    /// The ground truth, for scoring only: `J_q`, `J_qd`, `J_qdd` of every coordinate, each
    /// cylinder's `J_spool`, `J_pa`, `J_pb`, `J_cyl_len`, `J_cyl_vel`, `J_cyl_force`, the tip
    /// `tip_x`, `tip_y` and (path runs) `e_c`.
    Truth,
}

impl ObsGroup {
    /// Every group, in vector order.
    pub const ALL: [ObsGroup; 6] = [
        ObsGroup::Time,
        ObsGroup::Reference,
        ObsGroup::Feedback,
        ObsGroup::Estimates,
        ObsGroup::Sensors,
        ObsGroup::Truth,
    ];

    /// The group's name (`time`, `reference`, `feedback`, `estimates`, `sensors`, `truth`).
    pub fn name(self) -> &'static str {
        match self {
            ObsGroup::Time => "time",
            ObsGroup::Reference => "reference",
            ObsGroup::Feedback => "feedback",
            ObsGroup::Estimates => "estimates",
            ObsGroup::Sensors => "sensors",
            ObsGroup::Truth => "truth",
        }
    }
}

/// The observation vector's layout: each value's name and unit and the span of each group.
#[derive(Clone, Debug, PartialEq)]
pub struct ObsLayout {
    /// Each value's name, in vector order.
    pub names: Vec<String>,
    /// Each value's SI unit as FMI writes units (`s`, `m`, `rad/s`, `m/s2`, `Pa`, `N`; `1` for
    /// a dimensionless value), in vector order.
    pub units: Vec<&'static str>,
    /// Each group with its first index and length, in [`ObsGroup::ALL`] order.
    pub groups: Vec<(ObsGroup, usize, usize)>,
}

impl Sim {
    /// The observation vector's layout (fixed for the simulation's life).
    pub fn observation_layout(&self) -> ObsLayout {
        let joints = self.model.coord_names();
        let n = self.model.joints.len();
        let mut names = Vec::new();
        let mut units: Vec<&'static str> = Vec::new();
        let mut groups = Vec::new();
        let prismatic = |k: usize| self.model.coord(k).kind == crate::model::JointKind::Prismatic;
        let joint_units = |k: usize| {
            if prismatic(k) {
                ["m", "m/s", "m/s2"]
            } else {
                ["rad", "rad/s", "rad/s2"]
            }
        };
        for g in ObsGroup::ALL {
            let start = names.len();
            let channel = |c: Channel| c.name(&joints);
            match g {
                ObsGroup::Time => {
                    names.push("t".to_string());
                    units.push("s");
                }
                ObsGroup::Reference => {
                    names.extend((0..n).map(|j| channel(Channel::Reference(j))));
                    units.extend((0..n).map(|j| joint_units(j)[0]));
                    names.extend([channel(Channel::TipXRef), channel(Channel::TipYRef)]);
                    units.extend(["m", "m"]);
                }
                ObsGroup::Feedback => {
                    for j in 0..n {
                        names.extend(Quantity::ALL.map(|q| channel(Channel::FedBack(j, q))));
                        units.extend(joint_units(j));
                    }
                }
                ObsGroup::Estimates => {
                    for &e in &self.estimator_kinds {
                        for j in 0..n {
                            names
                                .extend(Quantity::ALL.map(|q| channel(Channel::Estimate(e, j, q))));
                            units.extend(joint_units(j));
                        }
                    }
                }
                ObsGroup::Sensors => {
                    if let Some(s) = &self.sensors {
                        for (chip, c) in s.chips.iter().enumerate() {
                            for &axis in &c.spec.axes {
                                let ch = SensorChannel::Chip {
                                    chip,
                                    axis,
                                    truth: false,
                                };
                                names.push(s.channel_name(&ch, &self.model));
                                units.push(match axis {
                                    crate::sensors::Axis::Gx => "rad/s",
                                    _ => "m/s2",
                                });
                            }
                        }
                        for joint in 0..n {
                            let ch = SensorChannel::Encoder {
                                joint,
                                truth: false,
                            };
                            names.push(s.channel_name(&ch, &self.model));
                            units.push(joint_units(joint)[0]);
                        }
                    }
                    for p in &self.positions {
                        units.push("m");
                        names.push(match p {
                            PositionSensor::DrawWire { joint, .. } => {
                                format!("{}_wire", joints[*joint])
                            }
                            PositionSensor::Quantised { joint, .. } => {
                                format!("{}_position", joints[*joint])
                            }
                        });
                    }
                }
                ObsGroup::Truth => {
                    for k in 0..joints.len() {
                        names.extend(Quantity::ALL.map(|q| channel(Channel::Joint(k, q))));
                        units.extend(joint_units(k));
                    }
                    for a in &self.actuators {
                        for &s in CylinderSignal::ALL.iter() {
                            if s != CylinderSignal::Command {
                                names.push(channel(Channel::Cylinder(a.joint, s)));
                                units.push(s.unit());
                            }
                        }
                    }
                    names.extend([channel(Channel::TipX), channel(Channel::TipY)]);
                    units.extend(["m", "m"]);
                    if self.path.is_some() {
                        names.push(channel(Channel::TrackingError));
                        units.push("m");
                    }
                }
            }
            groups.push((g, start, names.len() - start));
        }
        debug_assert_eq!(names.len(), units.len());
        ObsLayout {
            names,
            units,
            groups,
        }
    }

    /// Writes the observation of the tick (after [`Sim::sense`]) into `out`, in
    /// [`Sim::observation_layout`]'s order.
    pub fn observe_into(&self, out: &mut Vec<f64>) {
        out.clear();
        out.push(self.t_s);
        out.extend_from_slice(&self.q_ref);
        out.extend(self.tip_ref);
        self.push_estimates(out);
        if let Some(s) = &self.sensors {
            for (i, c) in s.chips.iter().enumerate() {
                out.extend(c.spec.axes.iter().map(|a| s.measured[i][a.index()]));
            }
            out.extend_from_slice(&s.encoder_angles);
        }
        out.extend_from_slice(&self.position_readings);
        for k in 0..self.q.len() {
            out.extend([self.q[k], self.qd[k], self.qdd[k]]);
        }
        for a in &self.actuators {
            out.extend(a.measured_signals());
        }
        let (x, y) = self.tip_xy();
        out.extend([x, y]);
        if self.path.is_some() {
            out.push(self.e_c);
        }
    }

    /// The valve commands' names, one per actuator in [`Sim::tick`]'s order (`J_u`).
    pub fn command_names(&self) -> Vec<String> {
        let joints = self.model.coord_names();
        self.actuators
            .iter()
            .map(|a| Channel::Cylinder(a.joint, CylinderSignal::Command).name(&joints))
            .collect()
    }

    /// The time from which the built-in joint controllers command the valves: the end of the
    /// sensors' standstill calibration (`estimation.bias_calibration_s`); an outside
    /// controller that keeps the valves closed until then sees the same gyro biases.
    pub fn engage_s(&self) -> f64 {
        self.scene.estimation.bias_calibration_s
    }

    /// Empties the controller slot, handing the valves to an outside controller that drives
    /// [`Sim::tick`]; the telemetry loses the slot's columns (the drive's and the wire loop's;
    /// the joint controllers have none).
    pub fn detach_controller(&mut self) {
        self.control = None;
        self.columns = self.make_columns();
    }

    /// The estimators that run, in the observation's (and the telemetry's) order.
    pub fn estimator_kinds(&self) -> &[crate::estimation::EstimatorKind] {
        &self.estimator_kinds
    }
}
