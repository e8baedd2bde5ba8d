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
