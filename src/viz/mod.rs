//! Rerun output (issue 5): a [`Sink`] that streams a run to a Rerun recording stream (a file, a
//! spawned or a running viewer) while it keeps the rows for the CSV files.
//!
//! Everything is on the `sim_time` timeline (a duration, seconds), world Z up. Rows are buffered
//! and sent in columns (`send_columns`) in blocks of simulated time ([`RerunSink::CHUNK_S`] to a
//! file, [`RerunSink::LIVE_CHUNK_S`] to a live viewer, which follows the run with that latency),
//! built on a worker thread; nothing that grows with the run is ever re-sent (the traced tip
//! path goes out in pieces, one per block).
//!
//! Entity layout (documented in the README):
//! - `world/machine/<body>`: the pose of each body of the reduced tree, per tick; its children
//!   `visual_<k>` are the URDF visual shapes (static, body frame) and `sensors/<chip>` the MEMS
//!   chips with their axes (x red, y green, z blue).
//! - `world/cylinders/<actuator>`: a frame at the base pin with z along the cylinder, per tick;
//!   `barrel` (static) and `rod` (moves along z, per tick) under it.
//! - `world/path/desired` (static), `world/path/tip` (per tick), `world/path/traced/<k>` (one piece
//!   of the traced tip path per chunk).
//! - `plots/<signal>/<joint>/<series>`: the telemetry columns as scalars (angles rad, rates rad/s,
//!   accelerations rad/s², valve command and spool, pressures MPa, forces kN, cylinder length and
//!   rate, tip, e_c m, energy J).
//! - `sensors/<chip>/<axis>/{measured,true}`: the `sensors.csv` channels (m/s², rad/s; encoders
//!   `sensors/<joint>/enc/...` in rad).

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};

use crate::error::{Error, Result};
use crate::model::{MachineModel, ShapeKind};
use crate::sim::{BodyPoint, Sim};
use crate::telemetry::{Recording, Sink};

/// The timeline every temporal value is logged on.
pub const TIMELINE: &str = "sim_time";

/// Where a run's recording goes.
#[derive(Clone, Debug, Default)]
pub struct RecordOptions {
    /// Write an `.rrd` file here.
    pub save: Option<PathBuf>,
    /// Start a viewer (`rerun` on PATH) and stream to it.
    pub spawn: bool,
    /// Stream to a running viewer at this gRPC URL (`rerun+http://host:port/proxy`).
    pub connect: Option<String>,
}

impl RecordOptions {
    pub fn is_empty(&self) -> bool {
        self.save.is_none() && !self.spawn && self.connect.is_none()
    }
}

/// The default viewer URL (`rerun --serve`/`rerun` listen there).
pub const DEFAULT_URL: &str = "rerun+http://127.0.0.1:9876/proxy";

/// Host and port of a `rerun+http(s)://host:port/...` URL.
fn url_host_port(url: &str) -> Option<String> {
    let rest = url
        .strip_prefix("rerun+http://")
        .or_else(|| url.strip_prefix("rerun+https://"))
        .or_else(|| url.strip_prefix("rerun://"))
        .or_else(|| url.strip_prefix("http://"))?;
    let host = rest.split('/').next()?;
    if host.is_empty() {
        return None;
    }
    Some(if host.contains(':') {
        host.to_string()
    } else {
        format!("{host}:9876")
    })
}

/// Opens the recording stream the options ask for. A sink that cannot be used (an unwritable
/// file, no viewer to spawn, nobody listening at the address) is reported in the returned
/// messages, each naming it, and the stream goes to what is left (`None` if nothing is).
pub fn open_stream(app: &str, opts: &RecordOptions) -> (Option<RecordingStream>, Vec<String>) {
    use rerun::sink::{FileSink, GrpcSink, LogSink};
    let mut warnings = Vec::new();
    let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
    if let Some(path) = &opts.save {
        // Create the file here so that an unwritable path is an error that names it.
        let parent = path.parent().filter(|d| !d.as_os_str().is_empty());
        let created = match parent {
            Some(d) if d.exists() && !d.is_dir() => Err(std::io::Error::other(format!(
                "{} is not a directory",
                d.display()
            ))),
            Some(d) => std::fs::create_dir_all(d),
            None => Ok(()),
        }
        .and_then(|_| std::fs::File::create(path).map(drop));
        match created
            .map_err(|e| e.to_string())
            .and_then(|_| FileSink::new(path).map_err(|e| e.to_string()))
        {
            Ok(sink) => sinks.push(Box::new(sink)),
            Err(e) => warnings.push(format!(
                "{}: cannot write the recording ({e}); not recording to a file",
                path.display()
            )),
        }
    }
    // (flag that names the request in messages, URL)
    let mut urls: Vec<(String, String)> = Vec::new();
    if let Some(url) = &opts.connect {
        urls.push((format!("--connect {url}"), url.clone()));
    }
    if opts.spawn {
        // Wait until the new viewer listens (up to ~30 s), so that the check below is fair.
        let spawn_opts = rerun::SpawnOptions {
            wait_for_bind: true,
            ..Default::default()
        };
        match rerun::spawn(&spawn_opts) {
            Ok(_) => {
                if !urls.iter().any(|(_, u)| u == DEFAULT_URL) {
                    urls.push(("--spawn".into(), DEFAULT_URL.to_string()));
                }
            }
            Err(e) => {
                let why = match e {
                    rerun::SpawnError::ExecutableNotFoundInPath { .. }
                    | rerun::SpawnError::ExecutableNotFound { .. } => {
                        "no `rerun` executable on PATH".to_string()
                    }
                    // Keep the message on one line.
                    other => other.to_string().replace('\n', " "),
                };
                warnings.push(format!(
                    "--spawn: could not start the Rerun viewer: {why} (install it with `pip install rerun-sdk==0.36.3`); not streaming"
                ))
            }
        }
    }
    for (flag, url) in urls {
        let reachable = url_host_port(&url).and_then(|hp| {
            use std::net::ToSocketAddrs;
            let addr = hp.to_socket_addrs().ok()?.next()?;
            std::net::TcpStream::connect_timeout(&addr, std::time::Duration::from_secs(2)).ok()
        });
        match (reachable, url.parse::<rerun::external::re_uri::ProxyUri>()) {
            (Some(_), Ok(uri)) => sinks.push(Box::new(GrpcSink::new(uri))),
            (None, _) => warnings.push(format!(
                "{flag}: no Rerun viewer is listening at {url}; not streaming"
            )),
            (_, Err(e)) => warnings.push(format!("{flag}: {url} is not a viewer URL ({e})")),
        }
    }
    if sinks.is_empty() {
        return (None, warnings);
    }
    match RecordingStreamBuilder::new("boomlab")
        .recording_name(app)
        .set_sinks(sinks)
    {
        Ok(rec) => (Some(rec), warnings),
        Err(e) => {
            warnings.push(format!("rerun: cannot open the recording stream ({e})"));
            (None, warnings)
        }
    }
}

fn rr_err(e: impl std::fmt::Display) -> Error {
    Error::Input(format!("rerun: {e}"))
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let c = q.coords; // x, y, z, w
    rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

fn transform(x: &Isometry3<f64>) -> rerun::Transform3D {
    rerun::Transform3D::from_translation_rotation(v3(&x.translation.vector), quat(&x.rotation))
}

fn color(rgba: Option<[f64; 4]>, fallback: [u8; 4]) -> rerun::Color {
    let c = rgba
        .map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
        .unwrap_or(fallback);
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// Pose of the frame whose z axis runs from `a` to `b`, at `a`.
fn frame_along(a: &Vector3<f64>, b: &Vector3<f64>) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let d = b - a;
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    (*a, rot)
}

/// A cylinder as drawn: pins and the lengths of its barrel and rod.
#[derive(Clone, Debug)]
struct CylinderView {
    entity: String,
    base: BodyPoint,
    rod: BodyPoint,
    barrel_len_m: f64,
    barrel_radius_m: f64,
    rod_len_m: f64,
    rod_radius_m: f64,
}

/// A MEMS chip as drawn.
#[derive(Clone, Debug)]
struct SensorView {
    entity: String,
    name: String,
    x_bs: Isometry3<f64>,
}

/// What the 3D view needs of a simulation, taken once before the run.
#[derive(Clone, Debug)]
pub struct Scenery {
    model: MachineModel,
    body_entities: Vec<String>,
    cylinders: Vec<CylinderView>,
    sensors: Vec<(usize, SensorView)>,
    /// The desired tip path in world coordinates (path runs).
    path_w: Option<Vec<[f32; 3]>>,
    tip: BodyPoint,
    /// `<joint>_q` column of each joint.
    q_columns: Vec<String>,
}

/// Entity names may not hold spaces or slashes.
fn entity_name(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl Scenery {
    pub fn of(sim: &Sim) -> Scenery {
        let model = sim.model.clone();
        let body_entities = model
            .bodies
            .iter()
            .map(|b| format!("world/machine/{}", entity_name(&b.name)))
            .collect();
        let cylinders = sim
            .actuators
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
            .sensors
            .as_ref()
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
        let (o, h, up) = sim.boom_plane();
        let path_w = sim.path.as_ref().map(|p| {
            p.points
                .iter()
                .map(|xy| v3(&(o + h * xy[0] + up * xy[1])))
                .collect()
        });
        let q_columns = model
            .joints
            .iter()
            .map(|j| format!("{}_q", j.name))
            .collect();
        Scenery {
            body_entities,
            cylinders,
            sensors,
            path_w,
            tip: sim.tip_point(),
            q_columns,
            model,
        }
    }
}

/// Where a telemetry or sensor column goes: entity path and the factor to its plotted unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub entity: String,
    pub scale: f64,
    pub label: String,
}

/// Maps a `telemetry.csv` column to its plot entity.
pub fn telemetry_series(col: &str, joints: &[String]) -> Option<Series> {
    if col == "t" {
        return None;
    }
    let s = |entity: String, scale: f64, label: String| {
        Some(Series {
            entity,
            scale,
            label,
        })
    };
    // Longest joint name first, so that `a_b_q` matches joint `a_b` rather than `a`.
    let mut by_len: Vec<&String> = joints.iter().collect();
    by_len.sort_by_key(|j| std::cmp::Reverse(j.len()));
    for j in by_len {
        let Some(rest) = col
            .strip_prefix(j.as_str())
            .and_then(|r| r.strip_prefix('_'))
        else {
            continue;
        };
        let je = entity_name(j);
        // q, qd, qdd with an optional suffix (ref, fb, est_<name>).
        for (base, signal) in [("qdd", "accel"), ("qd", "rate"), ("q", "angle")] {
            let suffix = if rest == base {
                Some("true")
            } else {
                rest.strip_prefix(base).and_then(|r| r.strip_prefix('_'))
            };
            if let Some(suffix) = suffix {
                let series = match suffix {
                    "fb" => "fed_back".to_string(),
                    other => entity_name(other),
                };
                return s(
                    format!("plots/{signal}/{je}/{series}"),
                    1.0,
                    format!("{j} {}", series.replace('_', " ")),
                );
            }
        }
        return match rest {
            "u" => s(
                format!("plots/valve/{je}/command"),
                1.0,
                format!("{j} command"),
            ),
            "spool" => s(format!("plots/valve/{je}/spool"), 1.0, format!("{j} spool")),
            "pa" => s(
                format!("plots/pressure/{je}/chamber_a"),
                1e-6,
                format!("{j} p_A"),
            ),
            "pb" => s(
                format!("plots/pressure/{je}/chamber_b"),
                1e-6,
                format!("{j} p_B"),
            ),
            "cyl_force" => s(
                format!("plots/force/{je}/cylinder"),
                1e-3,
                format!("{j} force"),
            ),
            "cyl_len" => s(
                format!("plots/cylinder/{je}/length"),
                1.0,
                format!("{j} length"),
            ),
            "cyl_vel" => s(
                format!("plots/cylinder/{je}/rate"),
                1.0,
                format!("{j} rate"),
            ),
            other => s(
                format!("plots/other/{je}/{}", entity_name(other)),
                1.0,
                format!("{j} {other}"),
            ),
        };
    }
    // The linear drive's controller and the draw-wire loop, by quantity.
    let stand = match col {
        "drive_y_model" => Some(("drive/position", "model y_m")),
        "drive_set_point" => Some(("drive/position", "set point x")),
        "drive_ref_position" => Some(("drive/position", "reference sensor")),
        "drive_v_model" => Some(("drive/velocity", "model")),
        "drive_accel" => Some(("drive/accel", "rod accelerometer")),
        "drive_h_a" => Some(("drive/integrals", "h_a")),
        "drive_h_b" => Some(("drive/integrals", "h_b")),
        "drive_phase" => Some(("drive/phase", "phase")),
        "wire_reading" => Some(("wire/position", "reading")),
        "wire_sampled" => Some(("wire/position", "sampled")),
        "wire_reference" => Some(("wire/position", "reference")),
        "wire_u" => Some(("wire/command", "valve command")),
        _ => None,
    };
    if let Some((group, label)) = stand {
        return s(
            format!("plots/{group}/{}", entity_name(label)),
            1.0,
            label.to_string(),
        );
    }
    match col {
        "e_c" => s("plots/e_c/e_c".into(), 1.0, "e_c".into()),
        "energy_j" => s("plots/energy/mechanical".into(), 1.0, "energy".into()),
        "tip_x" | "tip_y" | "tip_x_ref" | "tip_y_ref" => {
            let axis = &col[4..5];
            let kind = if col.ends_with("_ref") { "ref" } else { "true" };
            s(
                format!("plots/tip/{axis}/{kind}"),
                1.0,
                format!("tip {axis} {kind}"),
            )
        }
        other => s(
            format!("plots/other/{}", entity_name(other)),
            1.0,
            other.to_string(),
        ),
    }
}

/// Maps a `sensors.csv` column (`<sensor>_<axis>` or `<sensor>_<axis>_true`) to its entity.
pub fn sensor_series(col: &str) -> Option<Series> {
    if col == "t" {
        return None;
    }
    let (base, kind) = match col.strip_suffix("_true") {
        Some(b) => (b, "true"),
        None => (col, "measured"),
    };
    let (sensor, axis) = base.rsplit_once('_')?;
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
struct Group {
    entity: String,
    /// Column index, factor to the plotted unit, legend name.
    members: Vec<(usize, f64, String)>,
}

/// Groups series by their entity's parent: `plots/angle/lift/{true,ref,…}` → `plots/angle/lift`.
fn group_series(series: &[Option<Series>]) -> Vec<Group> {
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

/// Builds and sends the recording's chunks, on the worker thread of a [`RerunSink`].
struct Streamer {
    rec: RecordingStream,
    scenery: Scenery,
    columns: Vec<String>,
    groups: Vec<Group>,
    sensor_groups: Vec<Group>,
    traced_pieces: usize,
    last_tip: Option<[f32; 3]>,
    t_col: usize,
}

/// What the simulation thread hands the worker.
enum Msg {
    Begin(Vec<String>),
    BeginSensors(Vec<String>),
    Rows(Vec<Vec<f64>>, Vec<Vec<f64>>),
    Error(f64, String),
}

impl Streamer {
    /// The default layout: the 3D view beside the main plots, more plots in tabs, the time
    /// panel on `sim_time`.
    fn blueprint(&self) -> Blueprint {
        let plot = |name: &str, path: &str| -> ContainerLike {
            TimeSeriesView::new(name)
                .with_origin(path)
                .with_contents([format!("+ {path}/**")])
                .into()
        };
        // The second main plot is what the run is about: e_c on a path, the drive's
        // positions on the linear stand, the wire loop's on the draw-wire scenes.
        let has = |c: &str| self.columns.iter().any(|x| x == c);
        let second = if has("drive_y_model") {
            plot("linear drive positions (m)", "/plots/drive/position")
        } else if has("wire_reading") {
            plot("draw-wire loop (m)", "/plots/wire/position")
        } else {
            plot("tracking error e_c (m)", "/plots/e_c")
        };
        let main = Vertical::new([
            plot("joint positions (rad, m)", "/plots/angle"),
            second,
            plot("valve command and spool", "/plots/valve"),
            plot("chamber pressures (MPa)", "/plots/pressure"),
        ]);
        let more = Tabs::new([
            plot("joint rates (rad/s, m/s)", "/plots/rate"),
            plot("joint accelerations (rad/s², m/s²)", "/plots/accel"),
            plot("cylinder forces (kN)", "/plots/force"),
            plot("cylinder length and rate (m, m/s)", "/plots/cylinder"),
            plot("tip (m)", "/plots/tip"),
            plot("raw sensor channels (m/s², rad/s)", "/sensors"),
            plot("linear drive (m, m/s, m/s²)", "/plots/drive"),
            plot("draw-wire loop (m, command)", "/plots/wire"),
            TextLogView::new("events").with_origin("/events").into(),
        ]);
        let right = Vertical::new([main.into(), more.into()]).with_row_shares([3.0, 1.0]);
        let root = Horizontal::new([
            Spatial3DView::new("machine").with_origin("/world").into(),
            right.into(),
        ])
        .with_column_shares([1.0, 1.0]);
        // Following: a live run shows the newest tick, a finished one opens at its end (the
        // whole traced path); the side panels start collapsed to leave room for the views.
        Blueprint::new(root)
            .with_time_panel(
                TimePanel::new()
                    .with_timeline(TIMELINE)
                    .with_play_state(PlayState::Following),
            )
            .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
            .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
    }

    /// Static content: coordinates, URDF visuals, cylinders, sensors, desired path, series names.
    fn log_static(&self) -> Result<()> {
        let rec = &self.rec;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(rr_err)?;
        let sc = &self.scenery;
        for (b, body) in sc.model.bodies.iter().enumerate() {
            let ent = &sc.body_entities[b];
            if b == 0 {
                rec.log_static(ent.as_str(), &rerun::Transform3D::IDENTITY)
                    .map_err(rr_err)?;
            }
            for (k, v) in body.visuals.iter().enumerate() {
                let path = format!("{ent}/visual_{k}");
                rec.log_static(path.as_str(), &transform(&v.x_bs))
                    .map_err(rr_err)?;
                let col = color(v.rgba, [170, 170, 170, 255]);
                match &v.kind {
                    ShapeKind::Box { half_extents_m } => rec.log_static(
                        path.as_str(),
                        &rerun::Boxes3D::from_half_sizes([v3(half_extents_m)])
                            .with_colors([col])
                            .with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Cylinder { radius_m, length_m } => rec.log_static(
                        path.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [*length_m as f32],
                            [*radius_m as f32],
                        )
                        .with_colors([col])
                        .with_fill_mode(rerun::FillMode::Solid),
                    ),
                    ShapeKind::Capsule { radius_m, length_m } => rec.log_static(
                        path.as_str(),
                        &rerun::Capsules3D::from_lengths_and_radii(
                            [*length_m as f32],
                            [*radius_m as f32],
                        )
                        .with_translations([[0.0, 0.0, -0.5 * *length_m as f32]])
                        .with_colors([col]),
                    ),
                    ShapeKind::Sphere { radius_m } => rec.log_static(
                        path.as_str(),
                        &rerun::Ellipsoids3D::from_radii([*radius_m as f32])
                            .with_colors([col])
                            .with_fill_mode(rerun::FillMode::Solid),
                    ),
                    // Meshes would need the importers feature (≈8 min more build): not drawn.
                    ShapeKind::Mesh { .. } => Ok(()),
                }
                .map_err(rr_err)?;
            }
        }
        for (_, s) in &sc.sensors {
            rec.log_static(s.entity.as_str(), &transform(&s.x_bs))
                .map_err(rr_err)?;
            rec.log_static(
                s.entity.as_str(),
                &rerun::Arrows3D::from_vectors([
                    [0.12, 0.0, 0.0],
                    [0.0, 0.12, 0.0],
                    [0.0, 0.0, 0.12],
                ])
                .with_colors([
                    rerun::Color::from_rgb(230, 40, 40),
                    rerun::Color::from_rgb(40, 200, 40),
                    rerun::Color::from_rgb(40, 80, 230),
                ])
                .with_radii([0.006])
                .with_labels([s.name.clone(), String::new(), String::new()]),
            )
            .map_err(rr_err)?;
        }
        // A cylinder part along z from its frame's origin.
        let tube = |len: f64, radius: f64, color: rerun::Color| {
            rerun::Cylinders3D::from_lengths_and_radii([len as f32], [radius as f32])
                .with_centers([[0.0, 0.0, 0.5 * len as f32]])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid)
        };
        for c in &sc.cylinders {
            let barrel = tube(
                c.barrel_len_m,
                c.barrel_radius_m,
                rerun::Color::from_rgb(60, 60, 70),
            );
            let rod = tube(
                c.rod_len_m,
                c.rod_radius_m,
                rerun::Color::from_rgb(215, 215, 225),
            );
            rec.log_static(format!("{}/barrel", c.entity), &barrel)
                .map_err(rr_err)?;
            rec.log_static(format!("{}/rod", c.entity), &rod)
                .map_err(rr_err)?;
        }
        if let Some(path) = &sc.path_w {
            rec.log_static(
                "world/path/desired",
                &rerun::LineStrips3D::new([path.clone()])
                    .with_colors([rerun::Color::from_rgb(40, 160, 255)])
                    .with_radii([0.008]),
            )
            .map_err(rr_err)?;
        }
        self.log_series_names(&self.groups)
    }

    fn log_series_names(&self, groups: &[Group]) -> Result<()> {
        for g in groups {
            self.rec
                .log_static(
                    g.entity.as_str(),
                    &rerun::SeriesLines::new().with_names(g.members.iter().map(|m| m.2.clone())),
                )
                .map_err(rr_err)?;
        }
        Ok(())
    }

    fn send_groups(&self, groups: &[Group], rows: &[Vec<f64>], t: &[f64]) -> Result<()> {
        for g in groups {
            let n = g.members.len();
            let mut vals = Vec::with_capacity(rows.len() * n);
            for r in rows {
                vals.extend(g.members.iter().map(|&(i, scale, _)| r[i] * scale));
            }
            self.rec
                .send_columns(
                    g.entity.as_str(),
                    [TimeColumn::new_duration_secs(TIMELINE, t.iter().copied())],
                    rerun::Scalars::new(vals)
                        .columns(std::iter::repeat_n(n, rows.len()))
                        .map_err(rr_err)?,
                )
                .map_err(rr_err)?;
        }
        Ok(())
    }

    /// Sends a block of telemetry rows and the sensor rows of the same ticks.
    fn send_block(&mut self, rows: &[Vec<f64>], sensor_rows: &[Vec<f64>]) -> Result<()> {
        if !rows.is_empty() {
            let t: Vec<f64> = rows.iter().map(|r| r[self.t_col]).collect();
            self.send_groups(&self.groups, rows, &t)?;
            if let Some(last) = self.flush_geometry(rows, &t)? {
                self.last_tip = Some(last);
                self.traced_pieces += 1;
            }
        }
        if !sensor_rows.is_empty() {
            let ts: Vec<f64> = sensor_rows.iter().map(|r| r[0]).collect();
            self.send_groups(&self.sensor_groups, sensor_rows, &ts)?;
        }
        Ok(())
    }

    /// Link poses, cylinders and the tip for a block of rows.
    /// Returns the last tip position sent, if the run has joint columns.
    fn flush_geometry(&self, rows: &[Vec<f64>], t: &[f64]) -> Result<Option<[f32; 3]>> {
        let sc = &self.scenery;
        let q_idx: Option<Vec<usize>> = sc
            .q_columns
            .iter()
            .map(|c| self.columns.iter().position(|x| x == c))
            .collect();
        let Some(q_idx) = q_idx else {
            return Ok(None);
        };
        let nb = sc.model.bodies.len();
        let mut body_tr = vec![Vec::with_capacity(rows.len()); nb];
        let mut body_rot = vec![Vec::with_capacity(rows.len()); nb];
        let nc = sc.cylinders.len();
        let mut cyl_tr = vec![Vec::with_capacity(rows.len()); nc];
        let mut cyl_rot = vec![Vec::with_capacity(rows.len()); nc];
        let mut rod_tr = vec![Vec::with_capacity(rows.len()); nc];
        let mut tip = Vec::with_capacity(rows.len() + 1);
        let mut q = vec![0.0; q_idx.len()];
        for r in rows {
            for (qi, &i) in q.iter_mut().zip(&q_idx) {
                *qi = r[i];
            }
            let x_wb = sc.model.body_poses(&q);
            for b in 1..nb {
                body_tr[b].push(v3(&x_wb[b].translation.vector));
                body_rot[b].push(quat(&x_wb[b].rotation));
            }
            let at = |p: &BodyPoint| (x_wb[p.body] * Point3::from(p.p_b)).coords;
            for (k, c) in sc.cylinders.iter().enumerate() {
                let (a, b) = (at(&c.base), at(&c.rod));
                let (o, rot) = frame_along(&a, &b);
                cyl_tr[k].push(v3(&o));
                cyl_rot[k].push(quat(&rot));
                rod_tr[k].push([0.0, 0.0, ((b - a).norm() - c.rod_len_m) as f32]);
            }
            tip.push(v3(&at(&sc.tip)));
        }
        let time = || TimeColumn::new_duration_secs(TIMELINE, t.iter().copied());
        let send_tr = |ent: &str, tr: &[[f32; 3]], rot: Option<&[rerun::Quaternion]>| {
            let mut a = rerun::Transform3D::update_fields().with_many_translation(tr.to_vec());
            if let Some(rot) = rot {
                a = a.with_many_quaternion(rot.to_vec());
            }
            self.rec
                .send_columns(ent, [time()], a.columns_of_unit_batches().map_err(rr_err)?)
                .map_err(rr_err)
        };
        for b in 1..nb {
            send_tr(&sc.body_entities[b], &body_tr[b], Some(&body_rot[b]))?;
        }
        for (k, c) in sc.cylinders.iter().enumerate() {
            send_tr(&c.entity, &cyl_tr[k], Some(&cyl_rot[k]))?;
            send_tr(&format!("{}/rod", c.entity), &rod_tr[k], None)?;
        }
        self.rec
            .send_columns(
                "world/path/tip",
                [time()],
                rerun::Points3D::update_fields()
                    .with_positions(tip.clone())
                    .columns_of_unit_batches()
                    .map_err(rr_err)?,
            )
            .map_err(rr_err)?;
        // The traced path: this chunk's piece, joined to the last one, shown from its end on.
        let mut piece: Vec<[f32; 3]> = self.last_tip.into_iter().collect();
        piece.extend_from_slice(&tip);
        self.rec.set_duration_secs(TIMELINE, *t.last().unwrap());
        self.rec
            .log(
                format!("world/path/traced/{:04}", self.traced_pieces),
                &rerun::LineStrips3D::new([piece])
                    .with_colors([rerun::Color::from_rgb(255, 140, 0)])
                    .with_radii([0.006]),
            )
            .map_err(rr_err)?;
        Ok(tip.last().copied())
    }

    /// Logs a message on the `events` entity at simulated time `t_s` (the error that stopped a
    /// run, so that the recording says why it ends).
    fn note_error(&mut self, t_s: f64, msg: &str) -> Result<()> {
        self.rec.set_duration_secs(TIMELINE, t_s);
        self.rec
            .log(
                "events",
                &rerun::TextLog::new(msg.to_string()).with_level(rerun::TextLogLevel::ERROR),
            )
            .map_err(rr_err)
    }

    fn begin(&mut self, columns: Vec<String>) -> Result<()> {
        let joints: Vec<String> = self
            .scenery
            .model
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect();
        let series: Vec<_> = columns
            .iter()
            .map(|c| telemetry_series(c, &joints))
            .collect();
        self.groups = group_series(&series);
        self.t_col = columns.iter().position(|c| c == "t").unwrap_or(0);
        self.columns = columns;
        self.blueprint()
            .send(&self.rec, BlueprintActivation::default())
            .map_err(rr_err)?;
        self.log_static()
    }

    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        let series: Vec<_> = columns.iter().map(|c| sensor_series(c)).collect();
        self.sensor_groups = group_series(&series);
        self.log_series_names(&self.sensor_groups)
    }

    fn handle(&mut self, msg: Msg) -> Result<()> {
        match msg {
            Msg::Begin(c) => self.begin(c),
            Msg::BeginSensors(c) => self.begin_sensors(&c),
            Msg::Rows(r, s) => self.send_block(&r, &s),
            Msg::Error(t, m) => self.note_error(t, &m),
        }
    }
}

/// Streams a run to Rerun and keeps its rows (for the CSV files). The chunks are built and
/// sent on a worker thread, so that on a machine with a second core the simulation does not
/// wait for them; the rows reach the worker in blocks of simulated time.
pub struct RerunSink {
    /// The rows, as a plain [`Recording`] keeps them.
    pub recording: Recording,
    tx: Option<std::sync::mpsc::Sender<Msg>>,
    worker: Option<std::thread::JoinHandle<(RecordingStream, Result<()>)>>,
    flushed: usize,
    sensors_flushed: usize,
    chunk_rows: usize,
}

impl RerunSink {
    /// Simulated time per block of rows sent to a file (s): Rerun's cost per chunk is high
    /// (≈0.1 ms), so blocks are long when nobody watches live.
    pub const CHUNK_S: f64 = 4.0;
    /// The same for a live viewer (`--spawn`, `--connect`): its latency.
    pub const LIVE_CHUNK_S: f64 = 0.25;

    /// A sink whose rows go out every [`Self::CHUNK_S`], or every [`Self::LIVE_CHUNK_S`] if
    /// `live`.
    pub fn new(rec: RecordingStream, scenery: Scenery, control_hz: f64, live: bool) -> RerunSink {
        let chunk_s = if live {
            Self::LIVE_CHUNK_S
        } else {
            Self::CHUNK_S
        };
        let (tx, rx) = std::sync::mpsc::channel::<Msg>();
        let mut streamer = Streamer {
            rec,
            scenery,
            columns: Vec::new(),
            groups: Vec::new(),
            sensor_groups: Vec::new(),
            traced_pieces: 0,
            last_tip: None,
            t_col: 0,
        };
        let worker = std::thread::Builder::new()
            .name("boomlab-rerun".into())
            .spawn(move || {
                let mut result = Ok(());
                for msg in rx {
                    // After a failure, drain the channel without sending more.
                    if result.is_ok() {
                        result = streamer.handle(msg);
                    }
                }
                (streamer.rec, result)
            })
            .expect("spawn the recording thread");
        RerunSink {
            recording: Recording::default(),
            tx: Some(tx),
            worker: Some(worker),
            flushed: 0,
            sensors_flushed: 0,
            chunk_rows: ((chunk_s * control_hz).round() as usize).max(1),
        }
    }

    fn send(&self, msg: Msg) {
        if let Some(tx) = &self.tx {
            // A closed channel means the worker has stopped; `finish` reports why.
            let _ = tx.send(msg);
        }
    }

    /// Hands the rows not sent yet to the worker.
    pub fn flush(&mut self) {
        // (The rows may have been taken out of `recording` after a flush: nothing is left.)
        let rows = self
            .recording
            .rows
            .get(self.flushed..)
            .unwrap_or(&[])
            .to_vec();
        self.flushed = self.recording.rows.len();
        let sensor_rows = match &self.recording.sensors {
            Some(s) => {
                let r = s.rows.get(self.sensors_flushed..).unwrap_or(&[]).to_vec();
                self.sensors_flushed = s.rows.len();
                r
            }
            None => Vec::new(),
        };
        if !rows.is_empty() || !sensor_rows.is_empty() {
            self.send(Msg::Rows(rows, sensor_rows));
        }
    }

    /// Logs a message on the `events` entity at simulated time `t_s` (the error that stopped a
    /// run, so that the recording says why it ends).
    pub fn note_error(&mut self, t_s: f64, msg: &str) {
        self.flush();
        self.send(Msg::Error(t_s, msg.to_string()));
    }

    /// Sends what is left and waits until the sinks have it (the file is then complete).
    pub fn finish(&mut self) -> Result<()> {
        self.flush();
        self.tx = None;
        let Some(worker) = self.worker.take() else {
            return Ok(());
        };
        let (rec, result) = worker
            .join()
            .map_err(|_| Error::Input("rerun: the recording thread panicked".into()))?;
        rec.flush_blocking()
            .map_err(|e| Error::Input(format!("rerun: {e}")))?;
        result
    }
}

impl Drop for RerunSink {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

impl Sink for RerunSink {
    fn begin(&mut self, columns: &[String]) -> Result<()> {
        self.recording.begin(columns)?;
        self.send(Msg::Begin(columns.to_vec()));
        Ok(())
    }
    fn row(&mut self, values: &[f64]) -> Result<()> {
        self.recording.row(values)?;
        if self.recording.rows.len() - self.flushed >= self.chunk_rows {
            self.flush();
        }
        Ok(())
    }
    fn begin_sensors(&mut self, columns: &[String]) -> Result<()> {
        self.recording.begin_sensors(columns)?;
        self.send(Msg::BeginSensors(columns.to_vec()));
        Ok(())
    }
    fn sensor_row(&mut self, values: &[f64]) -> Result<()> {
        self.recording.sensor_row(values)
    }
}

/// Where `boomlab run` saves its recording unless told otherwise.
pub fn default_rrd_path(out_dir: &Path) -> PathBuf {
    out_dir.join("recording.rrd")
}
