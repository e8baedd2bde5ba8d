//! Typed telemetry channels: what each `telemetry.csv` column holds. The simulation lays out its
//! row as a list of [`Channel`]s; the column names are derived from them (and stay as the README
//! documents them), and experiments and plots find a quantity by its channel, never by parsing
//! a name.

use crate::control::loops::LoopChannel;
use crate::estimation::EstimatorKind;

/// Which of a joint's coordinate, rate and acceleration.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Angle (rad) or position (m).
    Q,
    /// Rate (rad/s or m/s).
    Qd,
    /// Acceleration (rad/s² or m/s²).
    Qdd,
}

impl Quantity {
    pub const ALL: [Quantity; 3] = [Quantity::Q, Quantity::Qd, Quantity::Qdd];

    /// The column suffix: `q`, `qd`, `qdd`.
    pub fn suffix(self) -> &'static str {
        match self {
            Quantity::Q => "q",
            Quantity::Qd => "qd",
            Quantity::Qdd => "qdd",
        }
    }
}

/// A cylinder's signals, in its joint's columns.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CylinderSignal {
    /// The valve command (normalised, ±1).
    Command,
    /// The spool position (normalised).
    Spool,
    /// Chamber pressures (Pa).
    PressureA,
    PressureB,
    /// Pin-to-pin length (m), its rate (m/s) and the cylinder's force along it (N).
    Length,
    Rate,
    Force,
}

impl CylinderSignal {
    pub const ALL: [CylinderSignal; 7] = [
        CylinderSignal::Command,
        CylinderSignal::Spool,
        CylinderSignal::PressureA,
        CylinderSignal::PressureB,
        CylinderSignal::Length,
        CylinderSignal::Rate,
        CylinderSignal::Force,
    ];

    pub fn suffix(self) -> &'static str {
        match self {
            CylinderSignal::Command => "u",
            CylinderSignal::Spool => "spool",
            CylinderSignal::PressureA => "pa",
            CylinderSignal::PressureB => "pb",
            CylinderSignal::Length => "cyl_len",
            CylinderSignal::Rate => "cyl_vel",
            CylinderSignal::Force => "cyl_force",
        }
    }
}

/// One telemetry column. Joints are indices into the machine model's joints.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Channel {
    /// Simulated time at the tick's start (s).
    Time,
    /// A joint's true coordinate, rate or acceleration.
    Joint(usize, Quantity),
    /// A signal of the cylinder on a joint.
    Cylinder(usize, CylinderSignal),
    /// The tip in the boom plane (m) and the multibody's mechanical energy (J).
    TipX,
    TipY,
    Energy,
    /// A joint's reference, the tip's reference and the tracking error e_c (path scenes).
    Reference(usize),
    TipXRef,
    TipYRef,
    TrackingError,
    /// What the controller received for a joint.
    FedBack(usize, Quantity),
    /// An estimator's estimate for a joint.
    Estimate(EstimatorKind, usize, Quantity),
    /// A column of the controller slot (the drive controller's, the wire loop's).
    Loop(LoopChannel),
    /// Health monitoring (scenes with faults): an estimator's health (1 healthy, 0 flagged)
    /// and the age of its newest data (s), whether the fallback acts, the tracking alarm.
    Health(EstimatorKind),
    DataAge(EstimatorKind),
    Fallback,
    TrackingAlarm,
    ValveAlarm,
}

impl Channel {
    /// The column name, as in `telemetry.csv`; `joints` are the model's joint names.
    pub fn name(&self, joints: &[String]) -> String {
        match *self {
            Channel::Time => "t".into(),
            Channel::Joint(j, q) => format!("{}_{}", joints[j], q.suffix()),
            Channel::Cylinder(j, s) => format!("{}_{}", joints[j], s.suffix()),
            Channel::TipX => "tip_x".into(),
            Channel::TipY => "tip_y".into(),
            Channel::Energy => "energy_j".into(),
            Channel::Reference(j) => format!("{}_q_ref", joints[j]),
            Channel::TipXRef => "tip_x_ref".into(),
            Channel::TipYRef => "tip_y_ref".into(),
            Channel::TrackingError => "e_c".into(),
            Channel::FedBack(j, q) => format!("{}_{}_fb", joints[j], q.suffix()),
            Channel::Estimate(e, j, q) => {
                format!("{}_{}_est_{}", joints[j], q.suffix(), e.name())
            }
            Channel::Loop(c) => c.name().into(),
            Channel::Health(e) => format!("health_{}", e.name()),
            Channel::DataAge(e) => format!("age_{}_s", e.name()),
            Channel::Fallback => "fallback".into(),
            Channel::TrackingAlarm => "tracking_alarm".into(),
            Channel::ValveAlarm => "valve_alarm".into(),
        }
    }
}

/// A run's telemetry layout: each column's channel and name, in row order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Columns {
    pub channels: Vec<Channel>,
    pub names: Vec<String>,
}

impl Columns {
    /// The layout of `channels` with the model's joint names.
    pub fn new(channels: Vec<Channel>, joints: &[String]) -> Self {
        let names = channels.iter().map(|c| c.name(joints)).collect();
        Columns { channels, names }
    }

    /// The column that holds `ch`, if the run has it.
    pub fn index(&self, ch: Channel) -> Option<usize> {
        self.channels.iter().position(|c| *c == ch)
    }

    pub fn len(&self) -> usize {
        self.channels.len()
    }

    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }
}
