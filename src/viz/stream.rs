//! The worker side of a [`super::RerunSink`]: the blueprint, the static scene, and each block
//! of rows sent as columns.

use nalgebra::Point3;
use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, TimeColumn};

use super::convert::{color, frame_along, quat, rr_err, transform, v3, TIMELINE};
use super::scenery::Scenery;
use super::series::{group_series, telemetry_series, Group};
use crate::control::loops::{DriveSignal, LoopChannel, WireSignal};
use crate::error::Result;
use crate::model::ShapeKind;
use crate::sim::BodyPoint;
use crate::telemetry::{Channel, Columns};

/// Builds and sends the recording's chunks, on the worker thread of a [`RerunSink`].
pub(super) struct Streamer {
    pub(super) rec: RecordingStream,
    pub(super) scenery: Scenery,
    pub(super) columns: Columns,
    pub(super) groups: Vec<Group>,
    pub(super) sensor_groups: Vec<Group>,
    pub(super) traced_pieces: usize,
    pub(super) last_tip: Option<[f32; 3]>,
    pub(super) t_col: usize,
}

/// What the simulation thread hands the worker.
pub(super) enum Msg {
    Begin(Columns),
    /// The run has a sensor table (its plots come from the scenery's sensor channels).
    BeginSensors,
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
        let has = |c: LoopChannel| self.columns.index(Channel::Loop(c)).is_some();
        let second = if has(LoopChannel::Drive(DriveSignal::ModelPosition)) {
            plot("linear drive positions (m)", "/plots/drive/position")
        } else if has(LoopChannel::Wire(WireSignal::Reading)) {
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
            .q_channels
            .iter()
            .map(|&c| self.columns.index(c))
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

    fn begin(&mut self, columns: Columns) -> Result<()> {
        // Every coordinate's name: the compliant joints' deflections are plotted too.
        let joints = self.scenery.model.coord_names();
        let series: Vec<_> = columns
            .channels
            .iter()
            .map(|c| telemetry_series(c, &joints))
            .collect();
        self.groups = group_series(&series);
        self.t_col = columns.index(Channel::Time).unwrap_or(0);
        self.columns = columns;
        self.blueprint()
            .send(&self.rec, BlueprintActivation::default())
            .map_err(rr_err)?;
        self.log_static()
    }

    fn begin_sensors(&mut self) -> Result<()> {
        self.sensor_groups = group_series(&self.scenery.sensor_series);
        self.log_series_names(&self.sensor_groups)
    }

    pub(super) fn handle(&mut self, msg: Msg) -> Result<()> {
        match msg {
            Msg::Begin(c) => self.begin(c),
            Msg::BeginSensors => self.begin_sensors(),
            Msg::Rows(r, s) => self.send_block(&r, &s),
            Msg::Error(t, m) => self.note_error(t, &m),
        }
    }
}
