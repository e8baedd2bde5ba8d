//! Conversions to Rerun's types and entity names.

use nalgebra::{Isometry3, UnitQuaternion, Vector3};

use crate::error::Error;

/// The timeline every temporal value is logged on.
pub const TIMELINE: &str = "sim_time";

#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
pub fn rr_err(e: impl std::fmt::Display) -> Error {
    Error::Recording(e.to_string())
}

pub fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

#[cfg(feature = "rerun")]
pub fn quat(q: &UnitQuaternion<f64>) -> rerun::Quaternion {
    let c = q.coords; // x, y, z, w
    rerun::Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

#[cfg(feature = "rerun")]
pub fn transform(x: &Isometry3<f64>) -> rerun::Transform3D {
    rerun::Transform3D::from_translation_rotation(v3(&x.translation.vector), quat(&x.rotation))
}

#[cfg(feature = "rerun")]
pub fn color(rgba: Option<[f64; 4]>, fallback: [u8; 4]) -> rerun::Color {
    let c = rgba
        .map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
        .unwrap_or(fallback);
    rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])
}

/// An opaque colour of `viz::palette`.
#[cfg(feature = "rerun")]
pub fn rgb([r, g, b]: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(r, g, b)
}

/// Pose of the frame whose z axis runs from `a` to `b`, at `a`.
#[cfg_attr(not(feature = "rerun"), allow(dead_code))]
pub fn frame_along(a: &Vector3<f64>, b: &Vector3<f64>) -> (Vector3<f64>, UnitQuaternion<f64>) {
    let d = b - a;
    let rot = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
    });
    (*a, rot)
}

/// Entity names may not hold spaces or slashes.
pub fn entity_name(s: &str) -> String {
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
