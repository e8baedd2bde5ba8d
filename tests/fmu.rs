//! `boomlab fmu` and the FMU instance's state machine (the library's side of the `fmi2…`
//! functions, without C): the file is the same for the same scene, bad input is refused in one
//! line, and each misuse the standard names (a step that is not a multiple of the control
//! period, a step from the wrong time, a parameter set after initialization, overrides that
//! change the variables, a foreign GUID) is an error naming why. FMPy's checks of the packed
//! library are python/tests/test_fmu.py.

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};

use boomlab::experiments::fmu::instance::StepEnd;
use boomlab::experiments::fmu::{Instance, Phase};
use common::cli::tmp;
use common::{assert_bad_input, boomlab};

/// `boomlab fmu` of a scene with a stand-in library (packing does not load it).
fn export(dir: &Path, name: &str, extra: &[&str]) -> (PathBuf, std::process::Output) {
    let lib = dir.join("libstand_in.so");
    std::fs::write(&lib, b"not a library: the tests do not load it").unwrap();
    let out = dir.join(format!("{name}.fmu"));
    let mut args = vec![
        "fmu",
        "scenes/hiab_path_p_encoder.toml",
        "--out",
        out.to_str().unwrap(),
        "--library",
        lib.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = boomlab(&args);
    (out, o)
}

/// The FMU unpacked into `dir/name/`: its resources folder and its description.
fn unpack(fmu: &Path, dir: &Path, name: &str) -> (PathBuf, String) {
    let root = dir.join(name);
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    z.extract(&root).unwrap();
    let mut xml = String::new();
    std::fs::File::open(root.join("modelDescription.xml"))
        .unwrap()
        .read_to_string(&mut xml)
        .unwrap();
    (root.join("resources"), xml)
}

fn guid(xml: &str) -> String {
    let a = xml.find("guid=\"").unwrap() + 6;
    xml[a..a + xml[a..].find('"').unwrap()].to_string()
}

fn vr(i: &Instance, name: &str) -> u32 {
    i.iface.vars.iter().find(|v| v.name == name).unwrap().vr
}

#[test]
fn the_same_scene_gives_the_same_fmu_and_another_override_another_guid() {
    // Rule: determinism: the FMU is a function of the scene and its overrides (fixed zip
    // dates, a GUID hashed from the description); an override that changes a start value
    // changes the GUID.
    let d = tmp("fmu_same");
    let (a, o) = export(&d, "a", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("70 outputs, 2 inputs"));
    let (b, _) = export(&d, "b", &[]);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    let (c, o) = export(&d, "c", &["--set", "hydraulics.supply_pressure_pa=1.5e7"]);
    assert!(o.status.success());
    let (_, xa) = unpack(&a, &d, "ua");
    let (_, xc) = unpack(&c, &d, "uc");
    assert_ne!(guid(&xa), guid(&xc));
    assert!(
        xc.contains("name=\"hydraulics.supply_pressure_pa\"")
            && xc.contains("start=\"15000000.0\"")
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_input_to_boomlab_fmu_is_refused_in_one_line() {
    // Rule: bad input (an unknown key, a missing scene, a missing library, an unwritable
    // output) is one line naming it, exit 2, no panic.
    let d = tmp("fmu_bad");
    let (_, o) = export(&d, "x", &["--set", "hydraulics.no_such_key=1"]);
    assert_bad_input(&o, &["no_such_key"]);
    let (_, o) = export(&d, "s", &["--set", "seed=3000000000"]);
    assert_bad_input(&o, &["fmi2Integer", "3000000000"]);
    let o = boomlab(&[
        "fmu",
        "scenes/nope.toml",
        "--out",
        d.join("y.fmu").to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["scenes/nope.toml"]);
    let o = boomlab(&[
        "fmu",
        "--out",
        d.join("z.fmu").to_str().unwrap(),
        "--library",
        "/no/such/libboomlab_fmu.so",
    ]);
    assert_bad_input(&o, &["/no/such/libboomlab_fmu.so"]);
    let lib = d.join("lib.so");
    std::fs::write(&lib, b"x").unwrap();
    let o = boomlab(&[
        "fmu",
        "--out",
        "/proc/boomlab/x.fmu",
        "--library",
        lib.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["/proc/boomlab"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_instance_follows_fmis_state_machine_and_names_each_misuse() {
    // Rule: FMI 2.0 co-simulation: a step is a positive multiple of the control period from
    // the instance's time; parameters are fixed after initialization; outputs need an
    // initialized instance; overrides may not change the variables; the GUID must match; a
    // stop time past the scene's end lengthens the episode, which then ends.
    let d = tmp("fmu_instance");
    let (fmu, o) = export(&d, "p", &[]);
    assert!(o.status.success());
    let (res, xml) = unpack(&fmu, &d, "u");
    let g = guid(&xml);
    assert!(
        Instance::new(&res, "{00000000-0000-0000-0000-000000000000}")
            .err()
            .unwrap()
            .contains("different exports")
    );
    let mut i = Instance::new(&res, &g).unwrap();
    assert!(i
        .get_real(vr(&i, "lift_q"))
        .unwrap_err()
        .contains("not allowed now"));
    i.setup_experiment(0.0, Some(20.0)).unwrap();
    i.enter_initialization().unwrap();
    let lift_q0 = i.get_real(vr(&i, "lift_q")).unwrap();
    assert!(
        (1.0..1.5).contains(&lift_q0),
        "the initial lift angle {lift_q0}"
    );
    i.exit_initialization().unwrap();
    assert_eq!(i.phase(), Phase::StepMode);
    let e = i
        .set_real(vr(&i, "hydraulics.supply_pressure_pa"), 1.5e7)
        .unwrap_err();
    assert!(e.contains("setting the parameter"), "{e}");
    assert!(i
        .do_step(0.0, 0.003)
        .unwrap_err()
        .contains("not a positive multiple"));
    assert!(i
        .do_step(0.0, -0.002)
        .unwrap_err()
        .contains("not a positive multiple"));
    assert!(i
        .do_step(0.5, 0.002)
        .unwrap_err()
        .contains("the FMU is at t = 0"));
    assert!(i
        .set_real(vr(&i, "lift_u"), f64::NAN)
        .unwrap_err()
        .contains("not a finite number"));
    // 20 s in two steps: the stop time lengthened the 16 s scene.
    assert_eq!(i.do_step(0.0, 10.0).unwrap(), StepEnd::Complete);
    assert_eq!(i.do_step(10.0, 10.0).unwrap(), StepEnd::Complete);
    assert!((i.time() - 20.0).abs() < 1e-9 && i.terminated());
    // Past the end: fmi2Discard, not an error, and the time stays.
    assert_eq!(i.do_step(20.0, 0.002).unwrap(), StepEnd::Ended);
    assert!((i.time() - 20.0).abs() < 1e-9);
    // Overrides that remove an estimator change the outputs: refused at initialization.
    i.reset();
    i.set_string(vr(&i, "sets"), "estimation.estimators=[\"encoder\"]")
        .unwrap();
    i.enter_initialization().unwrap();
    let e = i.exit_initialization().unwrap_err();
    assert!(e.contains("change the FMU's variables"), "{e}");
    // The seed parameter applies where it differs from its start; else `sets` may set it.
    let seed_of = |i: &mut Instance| {
        i.enter_initialization().unwrap();
        let v = i.get_real(vr(i, "link1_p_ax")).unwrap_or(f64::NAN);
        let _ = i.exit_initialization();
        let mut after = Vec::new();
        for k in 0..5 {
            i.do_step(0.002 * k as f64, 0.002).unwrap();
            after.push(i.get_real(vr(i, "lift_enc")).unwrap());
        }
        (v, after)
    };
    i.reset();
    i.set_string(vr(&i, "sets"), "seed=5").unwrap();
    let by_sets = seed_of(&mut i);
    i.reset();
    i.set_integer(vr(&i, "seed"), 5).unwrap();
    let by_param = seed_of(&mut i);
    i.reset();
    let by_scene = seed_of(&mut i);
    assert_eq!(by_sets.1, by_param.1);
    assert_ne!(by_sets.1, by_scene.1);
    // A bad value is the scene loader's own message, naming the key.
    i.reset();
    i.set_real(vr(&i, "hydraulics.supply_pressure_pa"), -1.0)
        .unwrap();
    i.enter_initialization().unwrap();
    let e = i.exit_initialization().unwrap_err();
    assert!(e.contains("hydraulics.supply_pressure_pa"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
