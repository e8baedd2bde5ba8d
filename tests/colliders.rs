//! Rule: the URDF's collision geometry becomes parry shapes of the same size, and inserting them
//! as colliders (density 0, contacts off) leaves the dynamics bit for bit unchanged.

mod common;

use boomlab::model::urdf::load_file;
use boomlab::physics::parry_shape;

#[test]
fn collision_shapes_have_the_urdf_volumes() {
    let m = load_file(&common::repo().join("urdf/hiab031.urdf")).unwrap();
    let volume = |b: usize| -> f64 {
        m.bodies[b]
            .collisions
            .iter()
            .map(|s| parry_shape(&s.kind).unwrap().mass_properties(1.0).mass())
            .sum()
    };
    assert!((volume(0) - 0.30 * 0.30 * 1.20).abs() < 1e-12);
    assert!((volume(1) - 0.20 * 1.60 * 0.25).abs() < 1e-12);
    // Body 2 = link 2 and the lumped payload cube.
    assert!((volume(2) - (0.16 * 1.65 * 0.20 + 0.392f64.powi(3))).abs() < 1e-12);
    // A URDF cylinder (along z) keeps its volume πr²l.
    let c = boomlab::model::ShapeKind::Cylinder {
        radius_m: 0.1,
        length_m: 0.5,
    };
    let v = parry_shape(&c).unwrap().mass_properties(1.0).mass();
    assert!(
        (v - std::f64::consts::PI * 0.01 * 0.5).abs() / v < 0.02,
        "{v}"
    ); // parry's polygonal cylinder
}

#[test]
fn colliders_do_not_change_the_dynamics() {
    let (plain, _) = common::run("hiab_valve_steps.toml", &["duration_s=3"]);
    let (with, sim) = common::run(
        "hiab_valve_steps.toml",
        &["duration_s=3", "physics.colliders=true"],
    );
    assert_eq!(sim.collider_count(), 4); // column, link 1, link 2, payload
    assert_eq!(plain.rows, with.rows);
}
