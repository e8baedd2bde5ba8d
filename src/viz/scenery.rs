//! What the 3D view needs of a simulation, taken once before the run.

use nalgebra::Isometry3;

use super::convert::{entity_name, v3};
use super::series::{sensor_series, Series};
use crate::model::MachineModel;
use crate::sim::{BodyPoint, Sim};
use crate::telemetry::{Channel, Quantity};

/// A cylinder as drawn: pins and the lengths of its barrel and rod.
#[derive(Clone, Debug)]
pub(super) struct CylinderView {
    pub(super) entity: String,
    pub(super) base: BodyPoint,
    pub(super) rod: BodyPoint,
    pub(super) barrel_len_m: f64,
    pub(super) barrel_radius_m: f64,
    pub(super) rod_len_m: f64,
    pub(super) rod_radius_m: f64,
}

/// A MEMS chip as drawn.
#[derive(Clone, Debug)]
pub(super) struct SensorView {
    pub(super) entity: String,
    pub(super) name: String,
    pub(super) x_bs: Isometry3<f64>,
}

/// What the 3D view needs of a simulation, taken once before the run.
#[derive(Clone, Debug)]
pub struct Scenery {
    pub(super) model: MachineModel,
    pub(super) body_entities: Vec<String>,
    pub(super) cylinders: Vec<CylinderView>,
    pub(super) sensors: Vec<(usize, SensorView)>,
    /// The desired tip path in world coordinates (path runs).
    pub(super) path_w: Option<Vec<[f32; 3]>>,
    pub(super) tip: BodyPoint,
    /// Where each `sensors.csv` column is plotted.
    pub(super) sensor_series: Vec<Option<Series>>,
    /// The angle channel of each joint.
    pub(super) q_channels: Vec<Channel>,
}

impl Scenery {
    pub fn of(sim: &Sim) -> Scenery {
        let model = sim.model().clone();
        let body_entities = model
            .bodies
            .iter()
            .map(|b| format!("world/machine/{}", entity_name(&b.name)))
            .collect();
        let cylinders = sim
            .actuators()
            .iter()
            .map(|a| {
                let stroke = a.act.cyl.stroke_m;
                let retracted = a.act.retracted_length_m;
                // The barrel runs from the base pin to just short of the retracted rod pin; the
                // rod, a stroke plus a gland longer, ends at the rod pin.
                let barrel_len_m = (retracted - 0.04).max(0.5 * retracted);
                CylinderView {
                    entity: format!("world/cylinders/{}", entity_name(&a.name)),
                    base: a.base,
                    rod: a.rod,
                    barrel_len_m,
                    barrel_radius_m: 0.5 * a.act.cyl.bore_m + 0.008,
                    rod_len_m: (stroke + 0.06).min(retracted + stroke),
                    rod_radius_m: 0.5 * a.act.cyl.rod_m,
                }
            })
            .collect();
        let sensors = sim
            .sensors()
            .map(|s| {
                s.chips
                    .iter()
                    .map(|c| {
                        let body = c.body;
                        let name = c.spec.name.clone();
                        (
                            body,
                            SensorView {
                                entity: format!(
                                    "world/machine/{}/sensors/{}",
                                    entity_name(&model.bodies[body].name),
                                    entity_name(&name)
                                ),
                                name,
                                x_bs: c.x_bs,
                            },
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        let joints: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        let sensor_series = sim
            .sensors()
            .map(|s| {
                let chips: Vec<String> = s.chips.iter().map(|c| c.spec.name.clone()).collect();
                s.channels(joints.len())
                    .iter()
                    .map(|c| sensor_series(c, &chips, &joints))
                    .collect()
            })
            .unwrap_or_default();
        let (o, h, up) = sim.boom_plane();
        let path_w = sim.path().map(|p| {
            p.points
                .iter()
                .map(|xy| v3(&(o + h * xy[0] + up * xy[1])))
                .collect()
        });
        // The bodies are posed from every coordinate, the compliant joints' deflections included.
        let q_channels = (0..model.n_coords())
            .map(|j| Channel::Joint(j, Quantity::Q))
            .collect();
        Scenery {
            body_entities,
            cylinders,
            sensors,
            path_w,
            tip: sim.tip_point(),
            q_channels,
            sensor_series,
            model,
        }
    }
}
