//! `boomlab sweep plot`: a figure of a sweep's `points.csv` (SVG). Over one parameter, the
//! metric's mean per point with its 95 % interval as a band, one line per value of the other
//! parameters; over two, a heat map of the mean with the value in each cell.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

use crate::error::{Error, Result};

#[derive(Clone, Debug)]
pub struct PlotOptions {
    /// The parameter along x.
    pub x: String,
    /// The parameter along y (a heat map).
    pub y: Option<String>,
    /// The metric column (as in `results.csv`).
    pub metric: String,
    /// The file to write (`.svg`); default `DIR/<metric>.svg`.
    pub out: Option<PathBuf>,
}

/// The unit a key's suffix names and the factor into it: `_pa` in MPa, `_m` in m, …
pub fn unit(key: &str) -> (&'static str, f64) {
    const UNITS: &[(&str, &str, f64)] = &[
        ("_rad_s2", "rad/s²", 1.0),
        ("_rad_s", "rad/s", 1.0),
        ("_m_s", "m/s", 1.0),
        ("_pa", "MPa", 1e-6),
        ("_kg", "kg", 1.0),
        ("_hz", "Hz", 1.0),
        ("_rad", "rad", 1.0),
        ("_mm", "mm", 1.0),
        ("_m", "m", 1.0),
        ("_s", "s", 1.0),
        ("_n", "N", 1.0),
    ];
    let last = key.rsplit('.').next().unwrap_or(key);
    UNITS
        .iter()
        .find(|(s, _, _)| last.ends_with(s))
        .map_or(("", 1.0), |&(_, u, f)| (u, f))
}

fn label(key: &str) -> String {
    match unit(key).0 {
        "" => key.to_string(),
        u => format!("{key} ({u})"),
    }
}

fn err(dir: &Path, msg: String) -> Error {
    Error::Sweep {
        file: dir.to_path_buf(),
        msg,
    }
}

fn draw_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::io(path, std::io::Error::other(e.to_string()))
}

/// Writes the figure; returns its path.
pub fn plot(dir: &Path, o: &PlotOptions) -> Result<PathBuf> {
    let points = dir.join("points.csv");
    let manifest = dir.join("sweep.json");
    let m: serde_json::Value = std::fs::read_to_string(&manifest)
        .map_err(|e| Error::io(&manifest, e))
        .and_then(|t| {
            serde_json::from_str(&t)
                .map_err(|e| err(&manifest, format!("not a sweep manifest: {e}")))
        })?;
    let params: Vec<String> = m["parameters"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|p| p["name"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let mut rd = csv::Reader::from_path(&points).map_err(|e| draw_err(&points, e))?;
    let head: Vec<String> = rd
        .headers()
        .map_err(|e| draw_err(&points, e))?
        .iter()
        .map(String::from)
        .collect();
    let col = |name: &str| head.iter().position(|h| h == name);
    for p in std::iter::once(&o.x).chain(o.y.iter()) {
        if !params.contains(p) {
            return Err(err(
                dir,
                format!(
                    "plot: `{p}` is not a parameter of the sweep ({})",
                    params.join(", ")
                ),
            ));
        }
    }
    let mean_col = col(&format!("{}.mean", o.metric)).ok_or_else(|| {
        let metrics: Vec<&str> = head
            .iter()
            .filter_map(|h| h.strip_suffix(".mean"))
            .collect();
        err(
            dir,
            format!(
                "plot: `{}` is not a numeric metric of points.csv ({})",
                o.metric,
                metrics.join(", ")
            ),
        )
    })?;
    let lo_col = col(&format!("{}.ci95_lo", o.metric)).expect("written together");
    let hi_col = col(&format!("{}.ci95_hi", o.metric)).expect("written together");
    let rows: Vec<Vec<String>> = rd
        .records()
        .map(|r| r.map(|r| r.iter().map(String::from).collect()))
        .collect::<std::result::Result<_, _>>()
        .map_err(|e| draw_err(&points, e))?;
    let number = |s: &str| s.parse::<f64>().ok();
    let xi = col(&o.x).expect("a parameter column");
    let out = o
        .out
        .clone()
        .unwrap_or_else(|| dir.join(format!("{}.svg", o.metric.replace(['*', '/'], "_"))));
    if out.extension().is_none_or(|e| e != "svg") {
        return Err(Error::Flag {
            flag: "--out".into(),
            msg: format!(
                "{}: the figure is written as SVG (name it .svg)",
                out.display()
            ),
        });
    }
    let (xu, xf) = unit(&o.x);
    let (mu, mf) = unit(&o.metric);
    let _ = (xu, mu);
    match &o.y {
        None => {
            // One series per combination of the other parameters.
            let others: Vec<(usize, &String)> = params
                .iter()
                .filter(|p| **p != o.x)
                .map(|p| (col(p).expect("parameter column"), p))
                .collect();
            let mut series: BTreeMap<String, Vec<(f64, f64, Option<(f64, f64)>)>> = BTreeMap::new();
            for r in &rows {
                let (Some(x), Some(y)) = (number(&r[xi]), number(&r[mean_col])) else {
                    continue;
                };
                let band = number(&r[lo_col]).zip(number(&r[hi_col]));
                let key = others
                    .iter()
                    .map(|(c, p)| format!("{p} = {}", r[*c]))
                    .collect::<Vec<_>>()
                    .join(", ");
                series.entry(key).or_default().push((
                    x * xf,
                    y * mf,
                    band.map(|(a, b)| (a * mf, b * mf)),
                ));
            }
            if series.is_empty() {
                return Err(err(
                    dir,
                    format!("plot: no point has a numeric `{}` and `{}`", o.x, o.metric),
                ));
            }
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for s in series.values_mut() {
                s.sort_by(|a, b| a.0.total_cmp(&b.0));
                for &(x, y, b) in s.iter() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    let (l, h) = b.unwrap_or((y, y));
                    y0 = y0.min(l.min(y));
                    y1 = y1.max(h.max(y));
                }
            }
            let pad = |a: f64, b: f64| {
                if b > a {
                    0.05 * (b - a)
                } else {
                    a.abs().max(1.0) * 0.05
                }
            };
            let (px, py) = (pad(x0, x1), pad(y0, y1));
            let root = SVGBackend::new(&out, (900, 600)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| draw_err(&out, e))?;
            let title = format!(
                "{}: {} over {}",
                m["name"].as_str().unwrap_or("sweep"),
                o.metric,
                o.x
            );
            let mut chart = ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(50)
                .y_label_area_size(80)
                .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
                .map_err(|e| draw_err(&out, e))?;
            chart
                .configure_mesh()
                .x_desc(label(&o.x))
                .y_desc(format!("{} (mean, 95 % interval)", label(&o.metric)))
                .draw()
                .map_err(|e| draw_err(&out, e))?;
            for (i, (name, s)) in series.iter().enumerate() {
                let color = Palette99::pick(i).to_rgba();
                let band: Vec<(f64, f64)> = s
                    .iter()
                    .filter_map(|&(x, _, b)| b.map(|(l, _)| (x, l)))
                    .chain(
                        s.iter()
                            .rev()
                            .filter_map(|&(x, _, b)| b.map(|(_, h)| (x, h))),
                    )
                    .collect();
                if band.len() >= 4 {
                    chart
                        .draw_series(std::iter::once(Polygon::new(band, color.mix(0.2).filled())))
                        .map_err(|e| draw_err(&out, e))?;
                }
                let line = chart
                    .draw_series(LineSeries::new(
                        s.iter().map(|&(x, y, _)| (x, y)),
                        color.stroke_width(2),
                    ))
                    .map_err(|e| draw_err(&out, e))?;
                if !name.is_empty() {
                    line.label(name.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                }
                chart
                    .draw_series(
                        s.iter()
                            .map(|&(x, y, _)| Circle::new((x, y), 3, color.filled())),
                    )
                    .map_err(|e| draw_err(&out, e))?;
            }
            if series.len() > 1 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(|e| draw_err(&out, e))?;
            }
            root.present().map_err(|e| draw_err(&out, e))?;
        }
        Some(ykey) => {
            let yi = col(ykey).expect("a parameter column");
            let others: Vec<&String> = params.iter().filter(|p| *p != &o.x && *p != ykey).collect();
            for p in &others {
                let c = col(p).expect("parameter column");
                let first = rows.first().map(|r| r[c].clone());
                if rows.iter().any(|r| Some(&r[c]) != first.as_ref()) {
                    return Err(err(
                        dir,
                        format!("plot: the heat map over `{}` and `{ykey}` has several values of `{p}`; plot a sweep that fixes it", o.x),
                    ));
                }
            }
            let mut xs: Vec<f64> = Vec::new();
            let mut ys: Vec<f64> = Vec::new();
            let mut cells = Vec::new();
            for r in &rows {
                let (Some(x), Some(y)) = (number(&r[xi]), number(&r[yi])) else {
                    continue;
                };
                for (v, list) in [(x, &mut xs), (y, &mut ys)] {
                    if !list.contains(&v) {
                        list.push(v);
                    }
                }
                cells.push((x, y, number(&r[mean_col]).map(|v| v * mf)));
            }
            if cells.is_empty() {
                return Err(err(
                    dir,
                    format!("plot: no point has numeric `{}` and `{ykey}`", o.x),
                ));
            }
            xs.sort_by(f64::total_cmp);
            ys.sort_by(f64::total_cmp);
            let finite: Vec<f64> = cells.iter().filter_map(|c| c.2).collect();
            let vmin = finite.iter().copied().fold(f64::INFINITY, f64::min);
            let vmax = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (yu, yf) = unit(ykey);
            let _ = yu;
            let root = SVGBackend::new(&out, (1000, 650)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| draw_err(&out, e))?;
            let (main, bar) = root.split_horizontally(880);
            let title = format!(
                "{}: {} (mean)",
                m["name"].as_str().unwrap_or("sweep"),
                label(&o.metric)
            );
            let (nx, ny) = (xs.len(), ys.len());
            let fmt = |v: f64| {
                let s = format!("{v:.4}");
                let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
                if s.is_empty() || s == "-" {
                    "0".into()
                } else {
                    s
                }
            };
            let xlab: Vec<String> = xs.iter().map(|v| fmt(v * xf)).collect();
            let ylab: Vec<String> = ys.iter().map(|v| fmt(v * yf)).collect();
            let mut chart = ChartBuilder::on(&main)
                .caption(title, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(50)
                .y_label_area_size(80)
                .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
                .map_err(|e| draw_err(&out, e))?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(nx.min(20) * 2 + 1)
                .y_labels(ny.min(20) * 2 + 1)
                .x_label_formatter(&|v| {
                    let i = (v - 0.5).round();
                    if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < nx {
                        xlab[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|v| {
                    let i = (v - 0.5).round();
                    if (v - 0.5 - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < ny {
                        ylab[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .x_desc(label(&o.x))
                .y_desc(label(ykey))
                .draw()
                .map_err(|e| draw_err(&out, e))?;
            let span = if vmax > vmin { vmax - vmin } else { 1.0 };
            for &(x, y, v) in &cells {
                let i = xs.iter().position(|a| *a == x).expect("listed") as f64;
                let j = ys.iter().position(|a| *a == y).expect("listed") as f64;
                let color = match v {
                    Some(v) => ViridisRGB
                        .get_color_normalized(((v - vmin) / span) as f32, 0.0, 1.0)
                        .to_rgba(),
                    None => RGBAColor(200, 200, 200, 1.0),
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(i, j), (i + 1.0, j + 1.0)],
                        color.filled(),
                    )))
                    .map_err(|e| draw_err(&out, e))?;
                let text = v.map_or("–".to_string(), |v| format!("{v:.3}"));
                let dark = v.is_some_and(|v| (v - vmin) / span < 0.6);
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (i + 0.5, j + 0.5),
                        ("sans-serif", 13)
                            .into_font()
                            .color(if dark { &WHITE } else { &BLACK })
                            .pos(plotters::style::text_anchor::Pos::new(
                                plotters::style::text_anchor::HPos::Center,
                                plotters::style::text_anchor::VPos::Center,
                            )),
                    )))
                    .map_err(|e| draw_err(&out, e))?;
            }
            // The colour bar.
            let mut cb = ChartBuilder::on(&bar)
                .margin_top(50)
                .margin_bottom(65)
                .margin_right(10)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..1.0, vmin..(vmin + span))
                .map_err(|e| draw_err(&out, e))?;
            cb.configure_mesh()
                .disable_mesh()
                .disable_x_axis()
                .y_labels(6)
                .draw()
                .map_err(|e| draw_err(&out, e))?;
            let steps = 60;
            cb.draw_series((0..steps).map(|k| {
                let a = vmin + span * k as f64 / steps as f64;
                let b = vmin + span * (k + 1) as f64 / steps as f64;
                let c = ViridisRGB.get_color_normalized((k as f32 + 0.5) / steps as f32, 0.0, 1.0);
                Rectangle::new([(0.0, a), (1.0, b)], c.filled())
            }))
            .map_err(|e| draw_err(&out, e))?;
            root.present().map_err(|e| draw_err(&out, e))?;
        }
    }
    Ok(out)
}
