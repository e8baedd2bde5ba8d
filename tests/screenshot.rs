//! Rule: the viewer opens on the whole story. A screenshot of the native Rerun viewer (under
//! Xvfb with Mesa's software Vulkan, `viewer/screenshot.sh`) of the default scene's recording
//! and of `compare --out`'s shows the whole machine inside the 3D view, filling a good share of
//! it, the desired path beside it, and plots with data.
//!
//! Needs `xvfb-run` and the pinned viewer (`viewer/setup.sh`; or `BOOMLAB_VIEWER=path/to/rerun`).
//! Where they are missing, or the viewer cannot draw (no software Vulkan), the test says so and
//! passes, unless `BOOMLAB_REQUIRE_SCREENSHOT` is set and not `0` (as `.ci/run` sets once it has installed
//! them), where it fails.

mod common;

use boomlab::viz::palette;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A decoded screenshot, RGB.
struct Shot {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Shot {
    fn read(path: &Path) -> Shot {
        let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut dec = png::Decoder::new(std::io::BufReader::new(f));
        dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = dec.read_info().expect("a PNG");
        let mut buf = vec![0; reader.output_buffer_size().expect("size")];
        let info = reader.next_frame(&mut buf).expect("a frame");
        let channels = info.color_type.samples();
        let (w, h) = (info.width as usize, info.height as usize);
        let mut rgb = Vec::with_capacity(w * h * 3);
        for px in buf[..w * h * channels].chunks(channels) {
            match channels {
                1 | 2 => rgb.extend([px[0]; 3]),
                _ => rgb.extend(&px[..3]),
            }
        }
        Shot { w, h, rgb }
    }

    fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.w + x);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The pixels of region `(x0, y0, x1, y1)` that `pick` accepts: their count and bounding box.
    fn find(
        &self,
        (x0, y0, x1, y1): (usize, usize, usize, usize),
        pick: impl Fn([u8; 3]) -> bool,
    ) -> (usize, Option<(usize, usize, usize, usize)>) {
        let mut n = 0;
        let mut bb: Option<(usize, usize, usize, usize)> = None;
        for y in y0..y1 {
            for x in x0..x1 {
                if pick(self.px(x, y)) {
                    n += 1;
                    bb = Some(match bb {
                        None => (x, y, x, y),
                        Some((a, b, c, d)) => (a.min(x), b.min(y), c.max(x), d.max(y)),
                    });
                }
            }
        }
        (n, bb)
    }
}

/// The boom's paint (`hiab_red` in the URDF, 0.75 0.10 0.10) under the viewer's shading: red,
/// with green and blue well below it.
fn boom_red([r, g, b]: [u8; 3]) -> bool {
    r >= 70 && (r as u32) >= 3 * (g as u32).max(12) && (r as u32) >= 3 * (b as u32).max(12)
}

/// A pixel of a line drawn in `want` (a colour of `boomlab::viz::palette`) over the dark
/// background: `want` scaled by its coverage α (antialiasing blends thin lines with the
/// background), with α at least 0.45 and within 30 of it per channel.
fn tinted(c: [u8; 3], want: [u8; 3]) -> bool {
    let (c, w) = (c.map(f64::from), want.map(f64::from));
    let alpha =
        (c[0] * w[0] + c[1] * w[1] + c[2] * w[2]) / (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    alpha >= 0.45 && (0..3).all(|k| (c[k] - alpha * w[k]).abs() <= 30.0)
}

/// The viewer and Xvfb, or why not.
fn tools() -> Result<PathBuf, String> {
    let on_path = |cmd: &str| {
        Command::new("sh")
            .args(["-c", &format!("command -v {cmd}")])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if !on_path("xvfb-run") {
        return Err("no xvfb-run (apt-get install xvfb xauth mesa-vulkan-drivers)".into());
    }
    let viewer = std::env::var_os("BOOMLAB_VIEWER")
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| Path::new(&h).join(".cache/boomlab-viewer/bin/rerun"))
        })
        .filter(|p| p.exists());
    viewer.ok_or_else(|| "no viewer (viewer/setup.sh installs it)".into())
}

/// Whether the screenshot must be taken (`.ci/run` has installed what it needs).
fn required() -> bool {
    std::env::var("BOOMLAB_REQUIRE_SCREENSHOT").is_ok_and(|v| !v.is_empty() && v != "0")
}

/// Takes the picture; `false` (with a message) where the viewer cannot draw here and the
/// test is not required.
fn screenshot(rrd: &Path, png: &Path, viewer: &Path) -> bool {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("viewer/screenshot.sh");
    let o = Command::new(&script)
        .arg(rrd)
        .arg(png)
        .env("BOOMLAB_VIEWER", viewer)
        .output()
        .expect("viewer/screenshot.sh runs");
    let why = format!(
        "viewer/screenshot.sh: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success() || !required(), "{why}");
    if !o.status.success() {
        let why = why.trim().replace('\n', " | ");
        eprintln!("skipped: the viewer could not draw here (no software Vulkan?): {why}");
    }
    o.status.success()
}

/// Checks a screenshot of a path run's recording; `what` names it in messages.
fn check(shot: &Shot, what: &str) {
    let (w, h) = (shot.w, shot.h);
    // The 3D view is the left column (column shares 1 : 1.1, so 47.6 % of the width), between
    // the top bar and the time panel (each well under 10 % of a 1080-pixel screen).
    let view = (0, h / 10, w * 45 / 100, h * 88 / 100);
    let (n, bb) = shot.find(view, boom_red);
    let (x0, y0, x1, y1) = bb.unwrap_or_else(|| panic!("{what}: no boom in the 3D view"));
    let (vw, vh) = ((view.2 - view.0) as f64, (view.3 - view.1) as f64);
    let (bw, bh) = ((x1 - x0) as f64 / vw, (y1 - y0) as f64 / vh);
    eprintln!(
        "{what}: boom {n} px, box {:.0} % x {:.0} % of the 3D view",
        100.0 * bw,
        100.0 * bh
    );
    // The whole boom is in frame: its paint keeps clear of the view's edges (2 % margin)...
    let margin =
        |a: usize, lo: usize, hi: usize| a >= lo + (hi - lo) / 50 && a + (hi - lo) / 50 <= hi;
    assert!(
        margin(x0, view.0, view.2) && margin(x1, view.0, view.2),
        "{what}: the boom reaches the 3D view's side ({x0}..{x1} of {}..{})",
        view.0,
        view.2
    );
    assert!(
        margin(y0, view.1, view.3) && margin(y1, view.1, view.3),
        "{what}: the boom reaches the 3D view's top or bottom ({y0}..{y1} of {}..{})",
        view.1,
        view.3
    );
    // ...and fills a good share of it. The eye frames the box of the machine and the path
    // with 15 % to spare; the links alone (not the column, the payload or the path) span
    // about half of that box's width on the default path: at least 35 % of the view.
    assert!(
        bw.max(bh) >= 0.35,
        "{what}: the boom fills only {bw:.2} x {bh:.2} of the view"
    );
    assert!(n >= 2000, "{what}: only {n} boom pixels");
    // The desired path (drawn in the reference colour) is in the 3D view.
    let (path_px, _) = shot.find(view, |c| tinted(c, palette::REFERENCE));
    eprintln!("{what}: {path_px} px of the desired path");
    assert!(path_px >= 300, "{what}: {path_px} px of the desired path");
    // The plots beside it have data: the fed-back angle (orange), e_c (pink) and the valve
    // commands (yellow) of the overview tab.
    let plots = (w / 2, h / 10, w, h * 88 / 100);
    // Each curve runs across its plot, a third of the screen or more: at least 300 px of it.
    for (name, colour) in [
        ("fed back", palette::FED_BACK),
        ("e_c", palette::ERROR),
        ("command", palette::COMMAND),
    ] {
        let (k, _) = shot.find(plots, |c| tinted(c, colour));
        eprintln!("{what}: {k} px of {name}");
        assert!(k >= 300, "{what}: the plots show {k} px of {name}");
    }
}

#[test]
fn the_viewer_opens_on_the_whole_machine_the_path_and_full_plots() {
    let viewer = match tools() {
        Ok(v) => v,
        Err(why) if !required() => {
            eprintln!("skipped: {why}");
            return;
        }
        Err(why) => panic!("BOOMLAB_REQUIRE_SCREENSHOT is set but {why}"),
    };
    let dir = std::env::temp_dir().join(format!("boomlab_screenshot_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The default scene, and the four runs of `compare --out`, one recording each (the viewer
    // opens one of them).
    for (what, command, file) in [
        ("default scene", "run", "recording.rrd"),
        ("compare", "compare", "compare.rrd"),
    ] {
        let out = dir.join(command);
        let o = common::boomlab(&[command, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let png = dir.join(format!("{command}.png"));
        if !screenshot(&out.join(file), &png, &viewer) {
            return;
        }
        check(&Shot::read(&png), what);
    }
    let _ = std::fs::remove_dir_all(&dir);
}
