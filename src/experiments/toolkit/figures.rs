//! The HIAB paper's figures regenerated from four path runs (P and SFC, encoder and MEMS
//! feedback): Fig. 5 (the fed-back α̂ after the GMA filter and dead zone, encoder and MEMS),
//! Fig. 7 (the tip's Cartesian velocities, desired and measured), Fig. 8 (e_c), Figs. 9–10
//! (the controllers' valve commands and the α̂ they were fed). Each is SVG, PNG and the CSV
//! of its plotted numbers ([`crate::viz::figure`]).

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::telemetry::{Channel, CylinderSignal, Quantity, Recording};
use plotters::style::RGBColor;

use crate::viz::figure::{Figure, Mark, Panel, Series, COLORS, GREY};
use crate::viz::{palette, ExtraPlots, ExtraSeries};

/// The true α behind the estimates.
const LIGHT: RGBColor = RGBColor(200, 200, 200);

/// One path run of the four: controller (`p` or `sfc`), feedback source (`encoder` or
/// `mems`) and its recording.
pub type FigureRun = (&'static str, &'static str, Recording);

/// Every `DECIMATE`-th control tick is plotted (500 Hz → 100 Hz: the GMA-filtered signals
/// have no content above 10 Hz, and the files stay small).
pub const DECIMATE: usize = 5;

fn every<T: Copy>(v: &[T]) -> Vec<T> {
    v.iter().step_by(DECIMATE).copied().collect()
}

/// The central-difference rate of a sampled series (one-sided at the ends).
fn rate(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if b > a {
                (x[b] - x[a]) / (t[b] - t[a])
            } else {
                0.0
            }
        })
        .collect()
}

fn source_color(feedback: &str) -> RGBColor {
    if feedback == "mems" {
        COLORS[0]
    } else {
        COLORS[1]
    }
}

fn source_mark(feedback: &str) -> Mark {
    if feedback == "mems" {
        Mark::Line
    } else {
        Mark::Dashed
    }
}

/// A feedback source's series (MEMS solid black, encoder dashed blue), decimated.
fn source_series(name: String, feedback: &str, t: &[f64], y: &[f64]) -> Series {
    Series::new(name, source_mark(feedback), source_color(feedback)).xy(every(t), every(y))
}

fn label(feedback: &str) -> &'static str {
    if feedback == "mems" {
        "MEMS"
    } else {
        "encoder"
    }
}

fn ctrl_label(controller: &str) -> &'static str {
    if controller == "p" {
        "P control"
    } else {
        "state feedback"
    }
}

/// Writes one figure of `panels` in `columns` columns as `dir/<stem>.{svg,png,csv}`.
fn write(
    dir: &Path,
    stem: &str,
    title: String,
    panels: Vec<Panel>,
    columns: usize,
    size: (u32, u32),
) -> Result<Vec<PathBuf>> {
    Figure {
        title,
        panels,
        columns,
        size,
    }
    .write(&dir.join(stem))
}

/// The four figures' files in `dir` (`fig5_alpha`, `fig7_path_velocity`,
/// `fig8_tracking_error`, `fig9_p_outputs`, `fig10_sfc_outputs`, each `.svg`, `.png`,
/// `.csv`); `machine` names the machine in the titles. `joints` are the actuated joints'
/// (index, name).
pub fn paper_figures(
    runs: &[FigureRun],
    joints: &[(usize, String)],
    dir: &Path,
    machine: &str,
) -> Result<Vec<PathBuf>> {
    let find = |c: &str, f: &str| runs.iter().find(|r| r.0 == c && r.1 == f).map(|r| &r.2);
    let t_of = |r: &Recording| r.series(Channel::Time);
    let mut files = Vec::new();
    // Fig. 5: the fed-back α̂ of the SFC runs, per joint, with the true α of the MEMS run.
    let mut panels = Vec::new();
    for (j, name) in joints {
        let mut p = Panel {
            title: format!("{name}: the estimated α fed back (state feedback runs)"),
            x_label: "time (s)".into(),
            y_label: "α (rad/s²)".into(),
            ..Default::default()
        };
        if let Some(r) = find("sfc", "mems") {
            let t = t_of(r);
            p.series
                .push(Series::new("true α (MEMS run)", Mark::Line, LIGHT).xy(
                    every(&t),
                    every(&r.series(Channel::Joint(*j, Quantity::Qdd))),
                ));
        }
        for fb in ["encoder", "mems"] {
            if let Some(r) = find("sfc", fb) {
                let t = t_of(r);
                p.series.push(source_series(
                    format!("{}: estimated α after GMA and dead zone", label(fb)),
                    fb,
                    &t,
                    &r.series(Channel::FedBack(*j, Quantity::Qdd)),
                ));
            }
        }
        panels.push(p);
    }
    files.extend(write(
        dir,
        "fig5_alpha",
        format!("Fig. 5: estimated angular acceleration, {machine}"),
        panels,
        1,
        (1000, 700),
    )?);
    // Fig. 7: the tip's velocities, desired and measured, P (left) and SFC (right).
    let mut panels = Vec::new();
    for (axis, ch, ch_ref) in [
        ("x", Channel::TipX, Channel::TipXRef),
        ("y", Channel::TipY, Channel::TipYRef),
    ] {
        for c in ["p", "sfc"] {
            let mut p = Panel {
                title: format!("{}: tip {axis} velocity", ctrl_label(c)),
                x_label: "time (s)".into(),
                y_label: format!("d{axis}/dt (m/s)"),
                ..Default::default()
            };
            if let Some(r) = find(c, "encoder").or_else(|| find(c, "mems")) {
                let t = t_of(r);
                p.series.push(
                    Series::new("desired", Mark::Dashed, GREY)
                        .xy(every(&t), every(&rate(&t, &r.series(ch_ref)))),
                );
            }
            for fb in ["encoder", "mems"] {
                if let Some(r) = find(c, fb) {
                    let t = t_of(r);
                    p.series.push(
                        Series::new(
                            format!("{} feedback", label(fb)),
                            Mark::Line,
                            source_color(fb),
                        )
                        .xy(every(&t), every(&rate(&t, &r.series(ch)))),
                    );
                }
            }
            panels.push(p);
        }
    }
    files.extend(write(
        dir,
        "fig7_path_velocity",
        format!("Fig. 7: Cartesian path velocities, {machine}"),
        panels,
        2,
        (1200, 800),
    )?);
    // Fig. 8: e_c.
    let mut panels = Vec::new();
    for c in ["p", "sfc"] {
        let mut p = Panel {
            title: format!("{}: tracking error e_c", ctrl_label(c)),
            x_label: "time (s)".into(),
            y_label: "e_c (m)".into(),
            ..Default::default()
        };
        for fb in ["encoder", "mems"] {
            if let Some(r) = find(c, fb) {
                let t = t_of(r);
                p.series.push(source_series(
                    format!("{} feedback", label(fb)),
                    fb,
                    &t,
                    &r.series(Channel::TrackingError),
                ));
            }
        }
        panels.push(p);
    }
    files.extend(write(
        dir,
        "fig8_tracking_error",
        format!("Fig. 8: path tracking error, {machine}"),
        panels,
        1,
        (1000, 700),
    )?);
    // Figs. 9 and 10: valve commands (top) and fed-back α̂ (bottom), encoder left, MEMS right.
    for (c, stem, n) in [("p", "fig9_p_outputs", 9), ("sfc", "fig10_sfc_outputs", 10)] {
        let mut top = Vec::new();
        let mut bottom = Vec::new();
        for fb in ["encoder", "mems"] {
            let Some(r) = find(c, fb) else { continue };
            let t = t_of(r);
            let mut pu = Panel {
                title: format!("{} feedback: controller outputs", label(fb)),
                x_label: "time (s)".into(),
                y_label: "valve command u (±1)".into(),
                ..Default::default()
            };
            let mut pa = Panel {
                title: format!("{} feedback: estimated α fed back", label(fb)),
                x_label: "time (s)".into(),
                y_label: "estimated α (rad/s²)".into(),
                ..Default::default()
            };
            for (k, (j, name)) in joints.iter().enumerate() {
                let color = COLORS[(k + 1) % COLORS.len()];
                pu.series
                    .push(Series::new(format!("u {name}"), Mark::Line, color).xy(
                        every(&t),
                        every(&r.series(Channel::Cylinder(*j, CylinderSignal::Command))),
                    ));
                pa.series
                    .push(Series::new(format!("α {name}"), Mark::Line, color).xy(
                        every(&t),
                        every(&r.series(Channel::FedBack(*j, Quantity::Qdd))),
                    ));
            }
            top.push(pu);
            bottom.push(pa);
        }
        let columns = top.len().max(1);
        top.extend(bottom);
        let title = format!(
            "Fig. {n}: {} outputs and the estimated α fed back, {machine}",
            ctrl_label(c)
        );
        files.extend(write(dir, stem, title, top, columns, (1200, 800))?);
    }
    Ok(files)
}

/// The colour of each of the four runs in the overlays: encoder feedback warm (P red, SFC
/// orange), MEMS cool (P green, SFC violet).
fn run_color(controller: &str, feedback: &str) -> [u8; 3] {
    match (controller, feedback) {
        ("p", "encoder") => [235, 70, 70],
        ("p", _) => [80, 205, 110],
        (_, "encoder") => [255, 170, 60],
        _ => [190, 125, 255],
    }
}

/// The paper's figures as plots of the four runs overlaid, for `compare --out`'s recording:
/// Fig. 5 (the true α and the SFC runs' fed-back α̂), Fig. 7 (the tip's velocities, desired
/// and each run's), Fig. 8 (each run's e_c), Figs. 9–10 (each run's valve commands). Entities
/// under `compare/`, every control tick.
pub fn overlay_plots(runs: &[FigureRun], joints: &[(usize, String)]) -> ExtraPlots {
    let one =
        |entity: String, label: String, color: [u8; 3], t: &[f64], values: Vec<f64>| ExtraSeries {
            entity,
            label,
            color,
            visible: true,
            t: t.to_vec(),
            values,
        };
    let name = |c: &str, f: &str| format!("{} {}", ctrl_label(c), label(f));
    let key = |c: &str, f: &str| format!("{c}_{f}");
    let times: Vec<Vec<f64>> = runs.iter().map(|r| r.2.series(Channel::Time)).collect();
    let find = |c: &str, f: &str| {
        runs.iter()
            .zip(&times)
            .find(|(r, _)| r.0 == c && r.1 == f)
            .map(|(r, t)| (&r.2, t.as_slice()))
    };
    // One series per run under `plot`, labelled `label(run's name)`, its values `values(run,
    // its times)`.
    let each_run = |plot: &str,
                    label: &dyn Fn(&str) -> String,
                    values: &dyn Fn(&Recording, &[f64]) -> Vec<f64>| {
        runs.iter()
            .zip(&times)
            .map(|((c, f, r), t)| {
                let (entity, color) = (format!("{plot}/{}", key(c, f)), run_color(c, f));
                one(entity, label(&name(c, f)), color, t, values(r, t))
            })
            .collect::<Vec<_>>()
    };
    // Fig. 8.
    let mut series = each_run("compare/e_c", &|n| format!("{n} e_c (m)"), &|r, _| {
        r.series(Channel::TrackingError)
    });
    // Fig. 7.
    for (axis, ch, ch_ref) in [
        ("x", Channel::TipX, Channel::TipXRef),
        ("y", Channel::TipY, Channel::TipYRef),
    ] {
        let plot = format!("compare/tip_velocity/{axis}");
        if let (Some((_, _, r)), Some(t)) = (runs.first(), times.first()) {
            series.push(one(
                format!("{plot}/desired"),
                format!("desired d{axis}/dt (m/s)"),
                palette::REFERENCE,
                t,
                rate(t, &r.series(ch_ref)),
            ));
        }
        series.extend(each_run(
            &plot,
            &|n| format!("{n} d{axis}/dt (m/s)"),
            &|r, t| rate(t, &r.series(ch)),
        ));
    }
    // Fig. 5 and Figs. 9–10, per joint.
    for (j, jn) in joints {
        if let Some((r, t)) = find("sfc", "mems") {
            series.push(one(
                format!("compare/alpha/{jn}/true"),
                format!("{jn} true α (rad/s²)"),
                palette::TRUTH,
                t,
                r.series(Channel::Joint(*j, Quantity::Qdd)),
            ));
        }
        for f in ["encoder", "mems"] {
            if let Some((r, t)) = find("sfc", f) {
                series.push(one(
                    format!("compare/alpha/{jn}/{}", key("sfc", f)),
                    format!("{jn} α̂ fed back, {} (rad/s²)", name("sfc", f)),
                    run_color("sfc", f),
                    t,
                    r.series(Channel::FedBack(*j, Quantity::Qdd)),
                ));
            }
        }
        series.extend(each_run(
            &format!("compare/u/{jn}"),
            &|n| format!("{jn} u, {n} (±1)"),
            &|r, _| r.series(Channel::Cylinder(*j, CylinderSignal::Command)),
        ));
    }
    let per_joint = |what: &str, dir: &str| -> Vec<(String, String)> {
        joints
            .iter()
            .map(|(_, jn)| (format!("{jn}: {what}"), format!("compare/{dir}/{jn}")))
            .collect()
    };
    let tabs = vec![
        (
            "four runs: Fig. 8, e_c".to_string(),
            vec![(
                "e_c of the four runs".to_string(),
                "compare/e_c".to_string(),
            )],
        ),
        (
            "four runs: Fig. 7, tip velocity".to_string(),
            vec![
                (
                    "tip dx/dt: desired and the four runs".to_string(),
                    "compare/tip_velocity/x".to_string(),
                ),
                (
                    "tip dy/dt: desired and the four runs".to_string(),
                    "compare/tip_velocity/y".to_string(),
                ),
            ],
        ),
        (
            "four runs: Fig. 5, α".to_string(),
            per_joint("the true α and the α̂ the SFC runs fed back", "alpha"),
        ),
        (
            "four runs: Figs. 9–10, outputs".to_string(),
            per_joint("the valve commands of the four runs", "u"),
        ),
    ];
    ExtraPlots { tabs, series }
}
