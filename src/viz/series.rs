//! Where each telemetry and sensor column is plotted: its entity, the factor to its plotted
//! unit and its legend name, from the column's typed [`Channel`].

use super::convert::entity_name;
use crate::control::loops::{DriveSignal, LoopChannel, WireSignal};
use crate::sensors::SensorChannel;
use crate::telemetry::{Channel, CylinderSignal, Quantity};

/// Where a telemetry or sensor column goes: entity path and the factor to its plotted unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub entity: String,
    pub scale: f64,
    pub label: String,
}

/// The plot of one quantity: its signal folder for a joint's coordinate, rate, acceleration.
fn signal(q: Quantity) -> &'static str {
    match q {
        Quantity::Q => "angle",
        Quantity::Qd => "rate",
        Quantity::Qdd => "accel",
    }
}

/// Maps a telemetry channel to its plot entity; `joints` are the model's joint names.
pub fn telemetry_series(ch: &Channel, joints: &[String]) -> Option<Series> {
    let s = |entity: String, scale: f64, label: String| {
        Some(Series {
            entity,
            scale,
            label,
        })
    };
    // A joint's coordinate, rate or acceleration: the truth, the reference, the fed-back value
    // and each estimator's, side by side.
    let joint = |j: usize, q: Quantity, series: String| {
        let name = &joints[j];
        s(
            format!("plots/{}/{}/{series}", signal(q), entity_name(name)),
            1.0,
            format!("{name} {}", series.replace('_', " ")),
        )
    };
    match *ch {
        Channel::Time => None,
        Channel::Joint(j, q) => joint(j, q, "true".into()),
        Channel::Reference(j) => joint(j, Quantity::Q, "ref".into()),
        Channel::FedBack(j, q) => joint(j, q, "fed_back".into()),
        Channel::Estimate(e, j, q) => joint(j, q, entity_name(&format!("est_{}", e.name()))),
        Channel::Cylinder(j, c) => {
            let (name, je) = (&joints[j], entity_name(&joints[j]));
            let (path, scale, what) = match c {
                CylinderSignal::Command => ("valve/{}/command", 1.0, "command"),
                CylinderSignal::Spool => ("valve/{}/spool", 1.0, "spool"),
                CylinderSignal::PressureA => ("pressure/{}/chamber_a", 1e-6, "p_A"),
                CylinderSignal::PressureB => ("pressure/{}/chamber_b", 1e-6, "p_B"),
                CylinderSignal::Force => ("force/{}/cylinder", 1e-3, "force"),
                CylinderSignal::Length => ("cylinder/{}/length", 1.0, "length"),
                CylinderSignal::Rate => ("cylinder/{}/rate", 1.0, "rate"),
            };
            s(
                format!("plots/{}", path.replace("{}", &je)),
                scale,
                format!("{name} {what}"),
            )
        }
        Channel::Loop(l) => {
            // The linear drive's controller and the draw-wire loop, by quantity.
            let (group, label) = match l {
                LoopChannel::Drive(d) => match d {
                    DriveSignal::ModelPosition => ("drive/position", "model y_m"),
                    DriveSignal::SetPoint => ("drive/position", "set point x"),
                    DriveSignal::ReferencePosition => ("drive/position", "reference sensor"),
                    DriveSignal::ModelVelocity => ("drive/velocity", "model"),
                    DriveSignal::Accel => ("drive/accel", "rod accelerometer"),
                    DriveSignal::HA => ("drive/integrals", "h_a"),
                    DriveSignal::HB => ("drive/integrals", "h_b"),
                    DriveSignal::Phase => ("drive/phase", "phase"),
                },
                LoopChannel::Wire(w) => match w {
                    WireSignal::Reading => ("wire/position", "reading"),
                    WireSignal::Sampled => ("wire/position", "sampled"),
                    WireSignal::Reference => ("wire/position", "reference"),
                    WireSignal::Command => ("wire/command", "valve command"),
                },
            };
            s(
                format!("plots/{group}/{}", entity_name(label)),
                1.0,
                label.to_string(),
            )
        }
        Channel::TrackingError => s("plots/e_c/e_c".into(), 1.0, "e_c".into()),
        Channel::Health(e) => s(
            format!("plots/health/healthy/{}", entity_name(e.name())),
            1.0,
            format!("{} healthy", e.name()),
        ),
        Channel::DataAge(e) => s(
            format!("plots/health/data_age/{}", entity_name(e.name())),
            1.0,
            format!("{} data age", e.name()),
        ),
        Channel::Fallback => s(
            "plots/health/fallback/fallback".into(),
            1.0,
            "fallback".into(),
        ),
        Channel::TrackingAlarm => s(
            "plots/health/alarms/tracking".into(),
            1.0,
            "tracking alarm".into(),
        ),
        Channel::ValveAlarm => s(
            "plots/health/alarms/valve".into(),
            1.0,
            "valve alarm".into(),
        ),
        Channel::Energy => s("plots/energy/mechanical".into(), 1.0, "energy".into()),
        Channel::TipX | Channel::TipY | Channel::TipXRef | Channel::TipYRef => {
            let axis = if matches!(ch, Channel::TipX | Channel::TipXRef) {
                "x"
            } else {
                "y"
            };
            let kind = if matches!(ch, Channel::TipXRef | Channel::TipYRef) {
                "ref"
            } else {
                "true"
            };
            s(
                format!("plots/tip/{axis}/{kind}"),
                1.0,
                format!("tip {axis} {kind}"),
            )
        }
    }
}

/// Maps a `sensors.csv` channel to its entity `sensors/<sensor>/<axis>/{measured,true}` (an
/// encoder's axis is `enc`); `chips` and `joints` are the chips' and the joints' names.
pub fn sensor_series(ch: &SensorChannel, chips: &[String], joints: &[String]) -> Option<Series> {
    let kind = |truth: bool| if truth { "true" } else { "measured" };
    let (sensor, axis, kind) = match *ch {
        SensorChannel::Time => return None,
        SensorChannel::Chip { chip, axis, truth } => (&chips[chip], axis.name(), kind(truth)),
        SensorChannel::Encoder { joint, truth } => (&joints[joint], "enc", kind(truth)),
    };
    Some(Series {
        entity: format!(
            "sensors/{}/{}/{kind}",
            entity_name(sensor),
            entity_name(axis)
        ),
        scale: 1.0,
        label: format!("{sensor} {axis} {kind}"),
    })
}

/// Several series plotted together, sent as one entity (one row per tick holding all of them:
/// a quarter of the rows, row ids and timestamps that one entity per series would cost).
#[derive(Clone, Debug)]
pub(super) struct Group {
    pub(super) entity: String,
    /// Column index, factor to the plotted unit, legend name.
    pub(super) members: Vec<(usize, f64, String)>,
}

/// Groups series by their entity's parent: `plots/angle/lift/{true,ref,…}` → `plots/angle/lift`.
pub(super) fn group_series(series: &[Option<Series>]) -> Vec<Group> {
    let mut groups: Vec<Group> = Vec::new();
    for (i, s) in series.iter().enumerate() {
        let Some(s) = s else { continue };
        let parent = s.entity.rsplit_once('/').map_or(s.entity.as_str(), |p| p.0);
        let member = (i, s.scale, s.label.clone());
        match groups.iter_mut().find(|g| g.entity == parent) {
            Some(g) => g.members.push(member),
            None => groups.push(Group {
                entity: parent.to_string(),
                members: vec![member],
            }),
        }
    }
    groups
}
