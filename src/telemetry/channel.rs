//! Typed telemetry channels: what each `telemetry.csv` column holds. The simulation lays out its
//! row as a list of [`Channel`]s; the column names are derived from them (and stay as the guide's
//! outputs chapter, docs/src/outputs.md, documents them), and experiments and plots find a quantity by its channel, never by parsing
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
    /// Coordinate, rate, acceleration: the column order.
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
    /// Chamber A (piston side) pressure (Pa, gauge).
    PressureA,
    /// Chamber B (rod side) pressure (Pa, gauge).
    PressureB,
    /// Pin-to-pin length (m).
    Length,
    /// Rate of the pin-to-pin length (m/s).
    Rate,
    /// The cylinder's force along it (N; positive pushes the pins apart).
    Force,
}

impl CylinderSignal {
    /// Every cylinder signal, in column order.
    pub const ALL: [CylinderSignal; 7] = [
        CylinderSignal::Command,
        CylinderSignal::Spool,
        CylinderSignal::PressureA,
        CylinderSignal::PressureB,
        CylinderSignal::Length,
        CylinderSignal::Rate,
        CylinderSignal::Force,
    ];

    /// The signal's SI unit as FMI writes units: the command and the spool are normalised
    /// (`1`), the pressures `Pa`, the length `m`, the rate `m/s`, the force `N`.
    pub fn unit(self) -> &'static str {
        match self {
            CylinderSignal::Command | CylinderSignal::Spool => "1",
            CylinderSignal::PressureA | CylinderSignal::PressureB => "Pa",
            CylinderSignal::Length => "m",
            CylinderSignal::Rate => "m/s",
            CylinderSignal::Force => "N",
        }
    }

    /// The column suffix after the joint name: `u`, `spool`, `pa`, `pb`, `cyl_len`, `cyl_vel`,
    /// `cyl_force`.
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
    /// The tip's reach x in the boom plane, from the lift joint (m).
    TipX,
    /// The tip's height y in the boom plane, from the lift joint (m).
    TipY,
    /// The multibody's mechanical energy (J).
    Energy,
    /// A joint's reference (rad or m; path scenes).
    Reference(usize),
    /// The path's reference for the tip's x (m).
    TipXRef,
    /// The path's reference for the tip's y (m).
    TipYRef,
    /// The tracking error e_c, eq. (22) (m).
    TrackingError,
    /// What the controller received for a joint.
    FedBack(usize, Quantity),
    /// An estimator's estimate for a joint.
    Estimate(EstimatorKind, usize, Quantity),
    /// A column of the controller slot (the drive controller's, the wire loop's).
    Loop(LoopChannel),
    /// Health monitoring (scenes with faults): an estimator's health (1 healthy, 0 flagged).
    Health(EstimatorKind),
    /// The age of an estimator's newest data (s).
    DataAge(EstimatorKind),
    /// Whether the fallback acts (1) or not (0).
    Fallback,
    /// Whether the fed-back angle has strayed from its reference (1) or not (0).
    TrackingAlarm,
    /// Whether a spool has strayed from its command (1) or not (0).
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
    /// Each column's channel.
    pub channels: Vec<Channel>,
    /// Each column's name in `telemetry.csv`.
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

    /// The number of columns.
    pub fn len(&self) -> usize {
        self.channels.len()
    }

    /// Whether there are no columns.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }
}
