//! The recording's blueprint: what the viewer opens on.
//!
//! The 3D view frames the machine and the desired path from the side of the boom plane, Z up;
//! the plots are per joint, a tab per figure of the HIAB paper (or the linear-drive papers'
//! own), with each plot's legend in the corner its data leave free. Rerun 0.36's Rust SDK keeps
//! a view's property setters crate-private, but a blueprint is data: the SDK's blueprint is
//! captured as messages and the properties (`EyeControls3D`, `PlotLegend`) are logged into
//! the same blueprint store, at each view's property path, before it is activated.

use std::collections::BTreeMap;

use rerun::blueprint::components::{PanelState, PlayState};
use rerun::blueprint::{
    Blueprint, BlueprintActivation, BlueprintPanel, ContainerLike, Horizontal, SelectionPanel,
    Spatial3DView, Tabs, TextLogView, TimePanel, TimeSeriesView, Vertical, VisualizableArchetype,
};
use rerun::external::re_log_types::LogMsg;
use rerun::external::re_sdk_types::blueprint::archetypes::{EyeControls3D, PlotLegend};
use rerun::external::re_sdk_types::blueprint::components::Corner2D;
use rerun::{AsComponents, RecordingStream, RecordingStreamBuilder, SerializedComponentBatch};

use super::convert::{rr_err, TIMELINE};
use super::extra::ExtraPlots;
use super::scenery::Scenery;
use super::series::Group;
use crate::error::Result;

/// Time bins of a plot's data extent, for placing its legend.
pub(super) const BINS: usize = 24;

/// The share of a plot's width a legend is taken to cover (names of about 20 characters in a
/// plot half the right column wide, on a 1920-point-wide screen).
const LEGEND_WIDTH: f64 = 0.4;

/// The share of a plot's height a legend of `n` entries is taken to cover: about a tenth per
/// entry in a plot a third of a 1080-point screen high, hidden entries included (they are
/// listed, greyed).
fn legend_height(n: usize) -> f64 {
    (0.08 + 0.1 * n as f64).clamp(0.2, 0.9)
}

/// Per plotted entity and member, the least and greatest value in each time bin.
#[derive(Clone, Debug, Default)]
pub(super) struct Extents {
    duration_s: f64,
    by_entity: BTreeMap<String, Vec<[[f64; 2]; BINS]>>,
}

impl Extents {
    pub(super) fn new(duration_s: f64) -> Extents {
        Extents {
            duration_s,
            by_entity: BTreeMap::new(),
        }
    }

    /// Takes in the value `v` of member `m` (of `n`) of `entity` at time `t`.
    pub(super) fn add(&mut self, entity: &str, n: usize, m: usize, t: f64, v: f64) {
        let b = self.bin(t);
        if let Some(member) = self.slot(entity, n).get_mut(m) {
            widen(&mut member[b], v);
        }
    }

    /// The time bin of `t`.
    pub(super) fn bin(&self, t: f64) -> usize {
        let b = ((t / self.duration_s.max(1e-9)) * BINS as f64).floor();
        (b.max(0.0) as usize).min(BINS - 1)
    }

    /// The bins of `entity`'s `n` members (made empty the first time).
    pub(super) fn slot(&mut self, entity: &str, n: usize) -> &mut Vec<[[f64; 2]; BINS]> {
        if !self.by_entity.contains_key(entity) {
            let empty = [[f64::INFINITY, f64::NEG_INFINITY]; BINS];
            self.by_entity.insert(entity.to_string(), vec![empty; n]);
        }
        self.by_entity.get_mut(entity).expect("inserted")
    }

    /// The corner whose legend would cover the fewest time bins' data of the members of
    /// `parts` (entities, and which of their members show: all where the list is shorter);
    /// every member is listed in the legend, shown or not. The top right on a tie or with no
    /// data.
    pub(super) fn free_corner(&self, parts: &[(&str, &[bool])]) -> Corner2D {
        let mut bins = [[f64::INFINITY, f64::NEG_INFINITY]; BINS];
        let mut entries = 0;
        for (entity, shown) in parts {
            let Some(members) = self.by_entity.get(*entity) else {
                continue;
            };
            entries += members.len();
            for (k, m) in members.iter().enumerate() {
                if !shown.get(k).copied().unwrap_or(true) {
                    continue;
                }
                for (b, mb) in bins.iter_mut().zip(m) {
                    widen(b, mb[0]);
                    widen(b, mb[1]);
                }
            }
        }
        choose_corner(&bins, entries)
    }
}

/// Widens a bin's range to hold `v` (a value that is not finite, as an empty bin's bounds are,
/// is left out).
pub(super) fn widen(bin: &mut [f64; 2], v: f64) {
    if v.is_finite() {
        bin[0] = bin[0].min(v);
        bin[1] = bin[1].max(v);
    }
}

/// The corner of a plot of `bins` (each time bin's least and greatest value) whose legend box
/// of `entries` names ([`LEGEND_WIDTH`] of the width, [`legend_height`] of the y range)
/// overlaps the fewest bins' data.
pub(super) fn choose_corner(bins: &[[f64; 2]], entries: usize) -> Corner2D {
    let lo = bins.iter().map(|b| b[0]).fold(f64::INFINITY, f64::min);
    let hi = bins.iter().map(|b| b[1]).fold(f64::NEG_INFINITY, f64::max);
    if !(lo.is_finite() && hi.is_finite()) {
        return Corner2D::RightTop;
    }
    // The viewer pads the data's range a little; a flat series is drawn mid-plot.
    let pad = 0.05 * (hi - lo).max(1e-12);
    let (lo, hi) = (lo - pad, hi + pad);
    let band = legend_height(entries) * (hi - lo);
    let n = bins.len();
    let width = ((LEGEND_WIDTH * n as f64).ceil() as usize).clamp(1, n);
    let covered = |left: bool, top: bool| {
        let (ylo, yhi) = if top {
            (hi - band, hi)
        } else {
            (lo, lo + band)
        };
        let span = if left { 0..width } else { n - width..n };
        bins[span]
            .iter()
            .filter(|b| b[0] <= b[1] && b[1] >= ylo && b[0] <= yhi)
            .count()
    };
    // Tie order: top right first (where the viewer's own default is nearest), then top left.
    let corners = [
        (Corner2D::RightTop, false, true),
        (Corner2D::LeftTop, true, true),
        (Corner2D::RightBottom, false, false),
        (Corner2D::LeftBottom, true, false),
    ];
    corners
        .iter()
        .min_by_key(|(_, left, top)| covered(*left, *top))
        .map(|c| c.0)
        .unwrap_or(Corner2D::RightTop)
}

/// One plot: a group entity (all its members in one time-series view), with the entities
/// under it if `recursive`, and which members of which entities it shows where that differs
/// from the recording's own visibility.
#[derive(Clone, Debug)]
pub(super) struct Plot {
    pub(super) name: String,
    pub(super) entity: String,
    pub(super) recursive: bool,
    pub(super) overrides: Vec<(String, Vec<bool>)>,
}

impl Plot {
    /// Whether the plot shows the group entity `e`.
    pub(super) fn covers(&self, e: &str) -> bool {
        e == self.entity
            || (self.recursive
                && e.strip_prefix(self.entity.as_str())
                    .is_some_and(|rest| rest.starts_with('/')))
    }
}

/// The blueprint's tree: plots in containers, a tab per figure.
#[derive(Clone, Debug)]
pub(super) enum Node {
    Plot(Plot),
    Events,
    Row(Vec<Node>),
    Column(Option<String>, Vec<Node>),
    Tabs(Vec<Node>),
}

/// Plans the views of a run from its plotted groups (`groups`, then `sensor_groups`), with the
/// tabs of `extra` after the first.
pub(super) fn plan(groups: &[Group], sensor_groups: &[Group], extra: Option<&ExtraPlots>) -> Node {
    let has = |e: &str| groups.iter().any(|g| g.entity == e);
    let group = |e: &str| groups.iter().find(|g| g.entity == e);
    // The joints (and coordinates) that have a plot of a signal, in the telemetry's order.
    let of_signal = |signal: &str| -> Vec<String> {
        let prefix = format!("plots/{signal}/");
        groups
            .iter()
            .filter_map(|g| g.entity.strip_prefix(&prefix))
            .filter(|j| !j.contains('/'))
            .map(str::to_string)
            .collect()
    };
    let actuated = of_signal("valve");
    let coords = of_signal("angle");
    let plot = |name: String, entity: String| {
        Node::Plot(Plot {
            name,
            entity,
            recursive: false,
            overrides: Vec::new(),
        })
    };
    // A plot of `entity` showing only the members `keep` accepts.
    let only = |name: String, entity: String, keep: &dyn Fn(&str) -> bool| {
        let overrides = group(&entity)
            .map(|g| {
                (
                    entity.clone(),
                    g.members.iter().map(|m| keep(&m.key)).collect(),
                )
            })
            .into_iter()
            .collect();
        Node::Plot(Plot {
            name,
            entity,
            recursive: false,
            overrides,
        })
    };
    // A joint's signal with the estimators' estimates under it (`<entity>/estimates`),
    // hidden unless `all`.
    let with_estimates = |name: String, entity: String, all: bool| {
        let overrides = if all {
            groups
                .iter()
                .filter(|g| g.entity == entity || g.entity == format!("{entity}/estimates"))
                .map(|g| (g.entity.clone(), vec![true; g.members.len()]))
                .collect()
        } else {
            Vec::new()
        };
        Node::Plot(Plot {
            name,
            entity,
            recursive: true,
            overrides,
        })
    };
    // Every series under `entity`.
    let tree = |name: String, entity: String| {
        Node::Plot(Plot {
            name,
            entity,
            recursive: true,
            overrides: Vec::new(),
        })
    };
    // A row of one signal's plots, one per joint of `joints` that has it, each made by `make`
    // from the joint and its entity.
    let per_joint = |signal: &str, joints: &[String], make: &dyn Fn(&str, String) -> Node| {
        let plots: Vec<Node> = joints
            .iter()
            .map(|j| (j, format!("plots/{signal}/{j}")))
            .filter(|(_, e)| has(e))
            .map(|(j, e)| make(j, e))
            .collect();
        (!plots.is_empty()).then_some(Node::Row(plots))
    };
    let row = |signal: &str, what: &str, joints: &[String]| {
        per_joint(signal, joints, &|j, e| plot(format!("{j}: {what}"), e))
    };
    // A row of a signal's plots showing only the members `keep` accepts.
    let only_row = |signal: &str, what: &str, keep: &dyn Fn(&str) -> bool| {
        per_joint(signal, &actuated, &|j, e| {
            only(format!("{j}: {what}"), e, keep)
        })
    };
    // A row of a joint signal's plots with the estimators under them, hidden unless `all`.
    let estimates_row = |signal: &str, what: &str, joints: &[String], all: bool| {
        per_joint(signal, joints, &|j, e| {
            with_estimates(format!("{j}: {what}"), e, all)
        })
    };
    // The valve commands alone (the spool, which follows them closely and would hide them, is
    // in the hydraulics tab).
    let valve_commands = || only_row("valve", "valve command", &|k| k == "command");
    let column = |name: &str, nodes: Vec<Option<Node>>| -> Option<Node> {
        let nodes: Vec<Node> = nodes.into_iter().flatten().collect();
        (!nodes.is_empty()).then(|| Node::Column(Some(name.to_string()), nodes))
    };
    let single = |name: &str, entity: &str| has(entity).then(|| plot(name.into(), entity.into()));
    let hydraulics = column(
        "hydraulics",
        vec![
            row("valve", "valve command and spool", &actuated),
            row("pressure", "chamber pressures", &actuated),
            row("force", "cylinder force", &actuated),
            row("cylinder", "cylinder length and rate", &actuated),
        ],
    );
    let motion = column(
        "rates and accelerations",
        vec![
            estimates_row("angle", "angle and every estimate", &coords, false),
            estimates_row("rate", "rate and every estimate", &coords, false),
            estimates_row("accel", "acceleration and every estimate", &coords, false),
        ],
    );
    let tip = column(
        "tip and energy",
        vec![
            single("tip x: true and reference", "plots/tip/x"),
            single("tip y: true and reference", "plots/tip/y"),
            single("mechanical energy", "plots/energy"),
        ],
    );
    let health = groups
        .iter()
        .any(|g| g.entity.starts_with("plots/health/"))
        .then(|| {
            let plots = ["healthy", "data_age", "fallback", "alarms"]
                .iter()
                .map(|k| {
                    single(
                        &format!("estimator health: {k}"),
                        &format!("plots/health/{k}"),
                    )
                })
                .collect();
            column("health", plots)
        })
        .flatten();
    let sensors = (!sensor_groups.is_empty()).then(|| {
        Node::Column(
            Some("raw sensors".into()),
            vec![tree(
                "raw sensor channels, measured and true".into(),
                "sensors".into(),
            )],
        )
    });
    let mut tabs: Vec<Option<Node>> = Vec::new();
    if has("plots/e_c") {
        // The HIAB paper's path runs: an overview, then a tab per figure.
        tabs.push(column(
            "overview",
            vec![
                row("angle", "angle", &actuated),
                single("tracking error e_c", "plots/e_c"),
                valve_commands(),
            ],
        ));
        tabs.push(column(
            "Fig. 5: α",
            vec![estimates_row(
                "accel",
                "α, the truth, fed back (after GMA) and each estimator",
                &actuated,
                true,
            )],
        ));
        tabs.push(column(
            "Fig. 7: tip velocity",
            vec![
                single("tip dx/dt: desired and measured", "plots/tip_velocity/x"),
                single("tip dy/dt: desired and measured", "plots/tip_velocity/y"),
            ],
        ));
        tabs.push(column(
            "Fig. 8: e_c",
            vec![single("tracking error e_c", "plots/e_c")],
        ));
        tabs.push(column(
            "Figs. 9–10: controller outputs",
            vec![
                only_row("valve", "controller output u", &|k| k == "command"),
                only_row("accel", "α fed back", &|k| k == "fed_back"),
            ],
        ));
        tabs.extend([hydraulics, motion, tip, health, sensors]);
    } else if has("plots/drive/position") {
        // The linear drive of the accelerometer paper.
        tabs.push(column(
            "position",
            vec![
                single(
                    "drive position: model, set point, reference sensor",
                    "plots/drive/position",
                ),
                row("valve", "valve command and spool", &actuated),
            ],
        ));
        tabs.push(column(
            "h_a, h_b windows",
            vec![
                single("eq. (1)'s integrals h_a, h_b", "plots/drive/integrals"),
                single("controller phase", "plots/drive/phase"),
            ],
        ));
        tabs.push(column(
            "velocity and acceleration",
            vec![
                single("drive velocity (model)", "plots/drive/velocity"),
                single("rod accelerometer", "plots/drive/accel"),
            ],
        ));
        tabs.extend([hydraulics, motion, health, sensors]);
    } else if has("plots/wire/position") {
        // The draw-wire paper's loop.
        tabs.push(column(
            "draw-wire loop",
            vec![
                single(
                    "draw-wire: reading, sampled, reference",
                    "plots/wire/position",
                ),
                single("valve command", "plots/wire/command"),
                row("angle", "position", &coords),
            ],
        ));
        tabs.extend([hydraulics, motion, health, sensors]);
    } else {
        tabs.push(column(
            "overview",
            vec![
                row("angle", "angle", &coords),
                row("valve", "valve command and spool", &actuated),
                row("pressure", "chamber pressures", &actuated),
            ],
        ));
        tabs.extend([hydraulics, motion, tip, health, sensors]);
    }
    let mut tabs: Vec<Node> = tabs.into_iter().flatten().collect();
    let extra_tabs = extra.iter().flat_map(|x| &x.tabs).map(|(tab, plots)| {
        let plots = plots
            .iter()
            .map(|(name, entity)| tree(name.clone(), entity.clone()))
            .collect();
        Node::Column(Some(tab.clone()), plots)
    });
    let at = tabs.len().min(1);
    tabs.splice(at..at, extra_tabs);
    tabs.push(Node::Events);
    Node::Tabs(tabs)
}

/// The eye of the 3D view: on the normal of the boom plane through the middle of `bounds`,
/// far enough that the whole box fits a 55° field of view (Rerun's default) with a margin,
/// raised a little so that the ground reads as a floor; Z (the plane's up) up.
pub(super) fn eye(scenery: &Scenery) -> EyeControls3D {
    let (lo, hi) = scenery.bounds;
    let [_, h, up] = scenery.plane;
    let v = |a: [f64; 3]| nalgebra::Vector3::from(a);
    let (h, up) = (v(h), v(up));
    let normal = h
        .cross(&up)
        .try_normalize(1e-9)
        .unwrap_or(nalgebra::Vector3::x());
    let centre = 0.5 * (v(lo) + v(hi));
    let size = v(hi) - v(lo);
    // The box's extent across the view (along the plane's horizontal and up) and in depth.
    let across = size.dot(&h.abs()).max(size.dot(&up.abs()));
    let depth = size.dot(&normal.abs());
    let half_fov = 0.5 * 55f64.to_radians();
    let distance = 1.15 * 0.5 * across / half_fov.tan() + 0.5 * depth;
    // Looking from the side where the plane's horizontal runs to the right of the screen.
    let dir = (-normal + 0.18 * up).normalize();
    let eye = centre - distance * dir;
    let f = |x: nalgebra::Vector3<f64>| [x.x as f32, x.y as f32, x.z as f32];
    EyeControls3D::new()
        .with_position(f(eye))
        .with_look_target(f(centre))
        .with_eye_up(f(up))
}

/// Builds the blueprint of `tree` beside the 3D view, with each plot's legend where
/// `corner` places it; returns it with the view properties to log beside it.
fn build(
    tree: &Node,
    eye: EyeControls3D,
    corner: &dyn Fn(&Plot) -> Corner2D,
) -> (Blueprint, Vec<Property>) {
    let mut props = Vec::new();
    let right = container(tree, corner, &mut props);
    let view: ContainerLike = Spatial3DView::new("machine").with_origin("/world").into();
    if let ContainerLike::View(v) = &view {
        props.push((
            format!("{}/EyeControls3D", v.blueprint_path()),
            eye.as_serialized_batches(),
        ));
    }
    let root = Horizontal::new([view, right]).with_column_shares([1.0, 1.1]);
    // Following: a live run shows the newest tick, a finished one opens at its end (the
    // whole traced path); the side panels start collapsed to leave room for the views.
    let bp = Blueprint::new(root)
        .with_time_panel(
            TimePanel::new()
                .with_state(PanelState::Collapsed)
                .with_timeline(TIMELINE)
                .with_play_state(PlayState::Following),
        )
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed));
    (bp, props)
}

/// A view property: its path (`view/<id>/<archetype>`) and its components.
type Property = (String, Vec<SerializedComponentBatch>);

fn container(
    node: &Node,
    corner: &dyn Fn(&Plot) -> Corner2D,
    props: &mut Vec<Property>,
) -> ContainerLike {
    match node {
        Node::Plot(p) => {
            let contents = if p.recursive {
                format!("+ /{}/**", p.entity)
            } else {
                format!("+ /{}", p.entity)
            };
            let mut view = TimeSeriesView::new(p.name.as_str())
                .with_origin(format!("/{}", p.entity))
                .with_contents([contents]);
            for (entity, shown) in &p.overrides {
                let lines = rerun::SeriesLines::new().with_visible_series(shown.iter().copied());
                view = view.with_override(format!("/{entity}"), lines.visualizer());
            }
            let view: ContainerLike = view.into();
            if let ContainerLike::View(v) = &view {
                props.push((
                    format!("{}/PlotLegend", v.blueprint_path()),
                    PlotLegend::new()
                        .with_corner(corner(p))
                        .as_serialized_batches(),
                ));
            }
            view
        }
        Node::Events => TextLogView::new("events").with_origin("/events").into(),
        Node::Row(nodes) => {
            Horizontal::new(nodes.iter().map(|n| container(n, corner, props))).into()
        }
        Node::Column(name, nodes) => {
            let c = Vertical::new(nodes.iter().map(|n| container(n, corner, props)));
            match name {
                Some(n) => c.with_name(n.as_str()).into(),
                None => c.into(),
            }
        }
        Node::Tabs(nodes) => Tabs::new(nodes.iter().map(|n| container(n, corner, props))).into(),
    }
}

/// Sends the blueprint of `tree` to `rec`, activated and the application's default.
pub(super) fn send(
    rec: &RecordingStream,
    tree: &Node,
    eye: EyeControls3D,
    corner: &dyn Fn(&Plot) -> Corner2D,
) -> Result<()> {
    let (bp, props) = build(tree, eye, corner);
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .unwrap_or_else(|| "boomlab".into());
    // The SDK's blueprint, captured as messages.
    let (mem, storage) = RecordingStreamBuilder::new(app.clone())
        .memory()
        .map_err(rr_err)?;
    bp.send(&mem, BlueprintActivation::default())
        .map_err(rr_err)?;
    mem.flush_blocking().map_err(rr_err)?;
    let msgs = storage.take();
    let Some(cmd) = msgs.iter().find_map(|m| match m {
        LogMsg::BlueprintActivationCommand(c) => Some(c.clone()),
        _ => None,
    }) else {
        return Err(rr_err("the blueprint has no activation command"));
    };
    let mut blueprint: Vec<LogMsg> = msgs
        .into_iter()
        .filter(|m| {
            *m.store_id() == cmd.blueprint_id && !matches!(m, LogMsg::BlueprintActivationCommand(_))
        })
        .collect();
    // The view properties, logged into the same blueprint store.
    let (px, pstore) = RecordingStreamBuilder::new(app)
        .recording_id(cmd.blueprint_id.recording_id().clone())
        .blueprint()
        .memory()
        .map_err(rr_err)?;
    px.set_time_sequence("blueprint", 0);
    for (path, batches) in props {
        px.log_serialized_batches(path, false, batches)
            .map_err(rr_err)?;
    }
    px.flush_blocking().map_err(rr_err)?;
    blueprint.extend(
        pstore
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    rec.send_blueprint(blueprint, cmd);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bins_of(f: impl Fn(f64) -> f64) -> Vec<[f64; 2]> {
        (0..BINS)
            .map(|b| {
                let v = f((b as f64 + 0.5) / BINS as f64);
                [v, v]
            })
            .collect()
    }

    #[test]
    fn legend_goes_where_the_data_leave_room() {
        // Rule: the legend's corner is one its box (of its entries' height) leaves free.
        // A rising ramp fills the bottom left and top right: the top left is free.
        assert_eq!(choose_corner(&bins_of(|x| x), 2), Corner2D::LeftTop);
        // A falling ramp: the top right is free.
        assert_eq!(choose_corner(&bins_of(|x| 1.0 - x), 2), Corner2D::RightTop);
        // A step up early and high to the end fills the top: a bottom corner, the right one.
        let step = bins_of(|x| if x < 0.1 { 0.0 } else { 1.0 });
        assert_eq!(choose_corner(&step, 2), Corner2D::RightBottom);
        // A bump in the middle leaves every corner free: the tie goes to the top right.
        let bump = bins_of(|x| (-(x - 0.5) * (x - 0.5) * 60.0).exp());
        assert_eq!(choose_corner(&bump, 2), Corner2D::RightTop);
        // A tall legend (7 entries, 78 % of the height) over a low plateau that rises late
        // does not fit above the plateau's right end: the top left, above the low start.
        let late = bins_of(|x| if x < 0.7 { 0.0 } else { 1.0 });
        assert_eq!(choose_corner(&late, 7), Corner2D::LeftTop);
        // No data: the top right.
        let empty = vec![[f64::INFINITY, f64::NEG_INFINITY]; BINS];
        assert_eq!(choose_corner(&empty, 2), Corner2D::RightTop);
    }

    #[test]
    fn extents_keep_each_bins_range_of_the_shown_members() {
        // Rule: a hidden member's data do not move the legend; values bin by time.
        let mut e = Extents::new(10.0);
        for k in 0..100 {
            let t = k as f64 * 0.1;
            e.add("p", 2, 0, t, t); // rising: top left free
            e.add("p", 2, 1, t, 10.0 - t); // falling: top right free
        }
        assert_eq!(e.free_corner(&[("p", &[true, false])]), Corner2D::LeftTop);
        assert_eq!(e.free_corner(&[("p", &[false, true])]), Corner2D::RightTop);
        // Both, an X, cover every corner alike: the tie goes to the top right.
        assert_eq!(e.free_corner(&[("p", &[true, true])]), Corner2D::RightTop);
        assert_eq!(e.free_corner(&[("absent", &[])]), Corner2D::RightTop);
        // A second entity in the same plot counts too: a falling one beside the rising one.
        for k in 0..100 {
            let t = k as f64 * 0.1;
            e.add("q", 1, 0, t, 10.0 - t);
        }
        let parts: [(&str, &[bool]); 2] = [("p", &[true, false]), ("q", &[])];
        assert_eq!(e.free_corner(&parts), Corner2D::RightTop);
    }
}

#[cfg(test)]
mod framing {
    use super::*;
    use crate::scene::{self, SceneSource};
    use crate::sim::Sim;
    use nalgebra::Vector3;

    /// The 8 corners of `bounds` in the camera's normalised image coordinates (x right, y up;
    /// ±1 at the edge of a `fov`° field of view), with their depth along the view.
    fn project(e: &EyeControls3D, bounds: ([f64; 3], [f64; 3]), fov: f64) -> Vec<[f64; 3]> {
        let get = |b: &Option<rerun::SerializedComponentBatch>| -> Vector3<f64> {
            use rerun::external::arrow::array::AsArray;
            let arr = b.as_ref().expect("set").array.clone();
            let list = arr.as_fixed_size_list();
            let v = list.value(0);
            let f = v.as_primitive::<rerun::external::arrow::datatypes::Float32Type>();
            Vector3::new(f.value(0) as f64, f.value(1) as f64, f.value(2) as f64)
        };
        let (eye, target, up) = (get(&e.position), get(&e.look_target), get(&e.eye_up));
        let fwd = (target - eye).normalize();
        let right = fwd.cross(&up).normalize();
        let upv = right.cross(&fwd);
        let t = (0.5 * fov.to_radians()).tan();
        let (lo, hi) = bounds;
        let mut out = Vec::new();
        for k in 0..8 {
            let c = Vector3::new(
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            );
            let d = c - eye;
            let z = d.dot(&fwd);
            out.push([d.dot(&right) / (z * t), d.dot(&upv) / (z * t), z]);
        }
        out
    }

    #[test]
    fn the_eye_frames_the_whole_machine_and_path() {
        // Rule: from the side of the boom plane, every corner of the machine-and-path box is
        // in a 55° view (the viewer's default field of view) and the box fills most of it.
        for name in [
            "hiab_path_sfc_mems.toml",
            "hiab_valve_steps.toml",
            "linear_drive.toml",
        ] {
            let src = SceneSource::builtin(name).expect("built in");
            let (scene, model) = scene::load(&src, &[]).expect("loads");
            let sim = Sim::new(&scene, model).expect("builds");
            let sc = Scenery::of(&sim);
            let p = project(&eye(&sc), sc.bounds, 55.0);
            assert!(
                p.iter().all(|c| c[2] > 0.0),
                "{name}: behind the eye: {p:?}"
            );
            let (xs, ys): (Vec<f64>, Vec<f64>) = p.iter().map(|c| (c[0], c[1])).unzip();
            let span = |v: &[f64]| {
                let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                (lo, hi)
            };
            let ((x0, x1), (y0, y1)) = (span(&xs), span(&ys));
            assert!(
                x0 >= -1.0 && x1 <= 1.0 && y0 >= -1.0 && y1 <= 1.0,
                "{name}: {p:?}"
            );
            // Fills at least 60 % of the frame across its larger extent.
            assert!(
                (x1 - x0).max(y1 - y0) >= 1.2,
                "{name}: spans {:.2} x {:.2} of 2 x 2",
                x1 - x0,
                y1 - y0
            );
        }
    }
}
