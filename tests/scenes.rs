//! Rule: every shipped scene and URDF is valid: it parses with deny_unknown_fields, passes the
//! checks against its machine and builds a simulation in equilibrium.

mod common;

#[test]
fn every_scene_in_scenes_loads_and_builds() {
    let mut n = 0;
    for entry in std::fs::read_dir(common::repo().join("scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let src = boomlab::scene::SceneSource::from_file(&path).unwrap();
            let (scene, model) = boomlab::scene::load(&src, &[]).unwrap_or_else(|e| panic!("{e}"));
            boomlab::sim::Sim::new(&scene, model)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 2, "found {n} scenes");
}

#[test]
fn every_urdf_in_urdf_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(common::repo().join("urdf")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "urdf") {
            let m = boomlab::model::urdf::load_file(&path).unwrap_or_else(|e| panic!("{e}"));
            assert!(!m.joints.is_empty());
            n += 1;
        }
    }
    assert!(n >= 2);
}

#[test]
fn the_embedded_default_scene_is_the_shipped_file() {
    let shipped =
        std::fs::read_to_string(common::scene_path(boomlab::scene::DEFAULT_SCENE_NAME)).unwrap();
    assert_eq!(shipped, boomlab::scene::DEFAULT_SCENE_TEXT);
}

// Rule: `links.<link>.mass_kg` replaces a link's mass: the lift joint's gravity torque changes
// by exactly Δm g times the payload's horizontal lever arm from the lift axis (the payload
// frame's), and the tilt joint's by Δm g times its lever from the tilt axis; an unknown link is
// refused naming it.
#[test]
fn a_link_mass_override_moves_the_gravity_torques_by_the_mass_change() {
    let (_, heavy) = common::load("hiab_path_p_encoder.toml", &[]);
    let (_, light) = common::load("hiab_path_p_encoder.toml", &["links.payload.mass_kg=100"]);
    let g = nalgebra::Vector3::new(0.0, 0.0, -9.81);
    let q = [1.0, -1.5];
    let (th, tl) = (heavy.gravity_torques(&q, &g), light.gravity_torques(&q, &g));
    let poses = heavy.body_poses(&q);
    let p = heavy
        .frame_pose(heavy.frame("payload").unwrap(), &poses)
        .translation
        .vector;
    for (k, joint) in heavy.joints.iter().enumerate() {
        // The torque of a weight w at p about the joint's axis through its origin.
        let (o, axis) = heavy.joint_axis_world(k, &poses);
        let w = nalgebra::Vector3::new(0.0, 0.0, -9.81 * (475.0 - 100.0));
        let want = (p - o).cross(&w).dot(&axis);
        let got = th[k] - tl[k];
        assert!(
            (got - want).abs() < 1e-9 * want.abs().max(1.0),
            "{}: {got} vs {want}",
            joint.name
        );
    }
    let src = boomlab::scene::SceneSource::builtin("hiab_path_p_encoder.toml").unwrap();
    let e = boomlab::scene::load(&src, &["links.paylod.mass_kg=1".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("link `paylod`"), "{e}");
    let e = boomlab::scene::load(&src, &["links.payload.mass_kg=-1".into()])
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("links.payload.mass_kg"), "{e}");
}

// Rule: the `p_limit` preset gives Kp = the tuned preset's P limit (Kv = Ka = 0) and
// `control.kp_scale` multiplies it; a listed Ka stays.
#[test]
fn the_p_limit_preset_and_kp_scale_set_kp_as_a_multiple_of_the_p_limit() {
    use boomlab::estimation::EstimatorKind;
    let (sc, model) = common::load(
        "hiab_path_sfc_mems.toml",
        &[
            "control.gains=\"p_limit\"",
            "control.kp_scale=1.5",
            "control.ka.lift=0.01",
        ],
    );
    let tuned = boomlab::control::presets::tuned_gains().unwrap();
    let g = sc
        .control
        .as_ref()
        .unwrap()
        .gains_for(&model, EstimatorKind::Mems);
    for (k, j) in model.joints.iter().enumerate() {
        let lim = tuned["mems"][&j.name].p_kp_limit;
        assert!((g[k].kp - 1.5 * lim).abs() < 1e-12, "{}", j.name);
        assert_eq!(g[k].kv, 0.0);
    }
    assert_eq!((g[0].ka, g[1].ka), (0.01, 0.0));
}
