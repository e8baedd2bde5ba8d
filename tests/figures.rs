//! Rule: a figure is written as SVG, PNG and the CSV of its plotted numbers; the files are
//! non-empty, the PNG decodes at the figure's size, and the CSV holds exactly the plotted
//! values (to f32). `compare --figures` writes the paper's Figs. 5, 7, 8, 9 and 10 that way,
//! and Fig. 8's e_c columns peak where compare's max e_c does (within the 100 Hz plotting).

use std::path::Path;
use std::process::Command;

use boomlab::viz::figure::{Figure, Mark, Panel, Series, COLORS};

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap();
    let head = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    (head, rows)
}

fn png_size(p: &Path) -> (u32, u32) {
    let d = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
    let r = d.read_info().unwrap();
    let i = r.info();
    (i.width, i.height)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(1e-12)
}

#[test]
fn a_figure_is_svg_png_and_the_csv_of_its_points() {
    let dir = tempdir("fig_long");
    let x: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let y: Vec<f64> = x.iter().map(|t| (2.0 * t).sin() * 1e-3).collect();
    let mut bars =
        Series::new("share", Mark::Bars, COLORS[1]).xy(vec![0.0, 1.0, 2.0], vec![0.2, 0.5, 0.9]);
    bars.interval = Some(vec![(0.1, 0.3), (0.4, 0.6), (0.8, 0.95)]);
    let fig = Figure {
        title: "test".into(),
        panels: vec![
            Panel {
                title: "a sine".into(),
                x_label: "time (s)".into(),
                y_label: "y (m)".into(),
                series: vec![Series::new("sine", Mark::Line, COLORS[0]).xy(x.clone(), y.clone())],
                ..Default::default()
            },
            Panel {
                title: "bars".into(),
                categories: Some(vec!["A".into(), "B".into(), "C".into()]),
                series: vec![bars],
                hlines: vec![("half".into(), 0.5)],
                ..Default::default()
            },
        ],
        columns: 2,
        size: (800, 400),
    };
    let files = fig.write(&dir.join("f")).unwrap();
    assert_eq!(files.len(), 3);
    for f in &files {
        assert!(std::fs::metadata(f).unwrap().len() > 100, "{}", f.display());
    }
    assert!(std::fs::read_to_string(dir.join("f.svg"))
        .unwrap()
        .contains("<svg"));
    assert_eq!(png_size(&dir.join("f.png")), (800, 400));
    let (head, rows) = read_csv(&dir.join("f.csv"));
    assert_eq!(
        head,
        [
            "panel",
            "series",
            "mark",
            "x",
            "x_category",
            "y",
            "lo",
            "hi",
            "value"
        ]
    );
    assert_eq!(rows.len(), 50 + 3);
    for (r, (&xi, &yi)) in rows.iter().zip(x.iter().zip(&y)) {
        assert_eq!(
            (r[0].as_str(), r[1].as_str(), r[2].as_str()),
            ("a sine", "sine", "line")
        );
        assert!(
            close(r[3].parse().unwrap(), xi) && close(r[5].parse().unwrap(), yi),
            "{r:?}"
        );
    }
    let b = &rows[50..];
    assert_eq!(b[1][4], "B");
    assert!(close(b[1][5].parse().unwrap(), 0.5));
    assert!(close(b[2][6].parse().unwrap(), 0.8) && close(b[2][7].parse().unwrap(), 0.95));
}

#[test]
fn time_series_sharing_one_axis_are_written_one_row_per_time() {
    let dir = tempdir("fig_wide");
    let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.01).collect();
    let panel = |k: f64| Panel {
        title: format!("p{k}"),
        x_label: "time (s)".into(),
        series: vec![
            Series::new("u", Mark::Line, COLORS[0])
                .xy(t.clone(), t.iter().map(|v| k * v).collect()),
            Series::new("w", Mark::Dashed, COLORS[1])
                .xy(t.clone(), t.iter().map(|v| -k * v).collect()),
        ],
        ..Default::default()
    };
    let fig = Figure {
        title: "w".into(),
        panels: vec![panel(1.0), panel(2.0)],
        columns: 1,
        size: (400, 300),
    };
    fig.write(&dir.join("w")).unwrap();
    let (head, rows) = read_csv(&dir.join("w.csv"));
    assert_eq!(head, ["time (s)", "p1 | u", "p1 | w", "p2 | u", "p2 | w"]);
    assert_eq!(rows.len(), 20);
    for (r, &ti) in rows.iter().zip(&t) {
        let v: Vec<f64> = r.iter().map(|c| c.parse().unwrap()).collect();
        assert!(
            close(v[0], ti) && close(v[3], 2.0 * ti) && close(v[4], -2.0 * ti),
            "{r:?}"
        );
    }
}

fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("boomlab_test_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn compare_writes_the_papers_figures_and_fig8_peaks_at_compares_max_e_c() {
    let dir = tempdir("compare_figs");
    let out = Command::new(env!("CARGO_BIN_EXE_boomlab"))
        .args(["compare", "--json", "--figures"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for stem in [
        "fig5_alpha",
        "fig7_path_velocity",
        "fig8_tracking_error",
        "fig9_p_outputs",
        "fig10_sfc_outputs",
    ] {
        for ext in ["svg", "png", "csv"] {
            let p = dir.join(format!("{stem}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }
    let (head, rows) = read_csv(&dir.join("fig8_tracking_error.csv"));
    assert_eq!(head.len(), 5, "{head:?}");
    for row in json["rows"].as_array().unwrap() {
        let (c, f) = (
            row["controller"].as_str().unwrap(),
            row["feedback"].as_str().unwrap(),
        );
        let panel = if c == "p" {
            "P control"
        } else {
            "state feedback"
        };
        let series = if f == "mems" {
            "MEMS feedback"
        } else {
            "encoder feedback"
        };
        let col = head
            .iter()
            .position(|h| h.starts_with(panel) && h.ends_with(series))
            .unwrap_or_else(|| panic!("no column for {c} {f} in {head:?}"));
        let peak = rows
            .iter()
            .map(|r| r[col].parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let want = row["e_c_max_m"].as_f64().unwrap();
        // Every fifth control tick is plotted: the plotted peak is at most the true one and,
        // e_c changing little in 10 ms, within 3 % of it.
        assert!(
            peak <= want * (1.0 + 1e-6) && peak >= 0.97 * want,
            "{c} {f}: {peak} vs {want}"
        );
    }
}
