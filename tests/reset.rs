//! Rule: `Sim::reset` returns to the scene's initial equilibrium with every random stream
//! restarted, so a run after a reset (even after a run whose reference and gains were changed)
//! is bit-identical to a new `Sim`'s; `reset_with_seed(s)` is a new `Sim` with seed s; and the
//! typed setters act as the scene does: `set_gains` gives the run the scene's gains give; a
//! setter refuses a joint the machine does not have or a non-finite reference, and `tick` a
//! wrong number of valve inputs.

mod common;

use boomlab::control::presets::Gains;
use boomlab::sim::Sim;
use boomlab::telemetry::{NullSink, Recording};

fn run(sim: &mut Sim) -> Recording {
    let mut rec = Recording::default();
    sim.run(&mut rec).unwrap();
    rec
}

#[test]
fn reset_restores_the_initial_state_and_its_random_streams() {
    // The MEMS scene: noise, biases and misalignments from the seeded streams enter every row.
    let (scene, model) = common::load(
        "hiab_path_sfc_mems.toml",
        &["duration_s=2.5", "path.segment_s=0.3"],
    );
    let mut sim = Sim::new(&scene, model.clone()).unwrap();
    let first = run(&mut sim);
    assert!(first.rows.len() == 1250 && sim.time_s() > 2.4);
    // Disturb the state: another reference and gains for a second run, then reset.
    sim.reset().unwrap();
    sim.set_reference(0, 0.5).unwrap();
    assert!(sim.set_reference(5, 0.5).is_err() && sim.set_reference(0, f64::NAN).is_err());
    assert!(sim.set_gains(2, Gains::default()).is_err());
    sim.set_gains(1, Gains::default()).unwrap();
    sim.tick(&[0.0, 0.0], &mut NullSink).unwrap();
    sim.reset().unwrap();
    assert_eq!(sim.time_s(), 0.0);
    let again = run(&mut sim);
    assert_eq!(first.columns, again.columns);
    assert!(
        first.rows == again.rows,
        "a reset run differs from the first"
    );
    // Another seed: a new Sim of the scene with that seed, and different noise.
    sim.reset_with_seed(7).unwrap();
    let seeded = run(&mut sim);
    let (scene7, _) = common::load(
        "hiab_path_sfc_mems.toml",
        &["duration_s=2.5", "path.segment_s=0.3", "seed=7"],
    );
    let fresh7 = run(&mut Sim::new(&scene7, model).unwrap());
    assert!(
        seeded.rows == fresh7.rows,
        "reset_with_seed differs from a new Sim"
    );
    assert!(seeded.rows != first.rows, "seed 7 gave seed 1's noise");
}

#[test]
fn set_gains_acts_as_the_scenes_gains() {
    let sets = [
        "duration_s=3",
        "path.segment_s=0.4",
        "control.gains=\"custom\"",
    ];
    let (want, _) = common::run(
        "hiab_path_p_encoder.toml",
        &[
            sets[0],
            sets[1],
            sets[2],
            "control.kp={lift = 1.5, tilt = 1.25}",
        ],
    );
    let (scene, model) = common::load(
        "hiab_path_p_encoder.toml",
        &[
            sets[0],
            sets[1],
            sets[2],
            "control.kp={lift = 3.0, tilt = 3.0}",
        ],
    );
    let mut sim = Sim::new(&scene, model).unwrap();
    for (j, kp) in [(0, 1.5), (1, 1.25)] {
        sim.set_gains(
            j,
            Gains {
                kp,
                ..Default::default()
            },
        )
        .unwrap();
    }
    assert!(run(&mut sim).rows == want.rows);
    // The wrong number of valve inputs is an error naming the actuators, not a panic.
    let e = sim.tick(&[0.0], &mut NullSink).unwrap_err().to_string();
    assert!(
        e.contains("1 valve inputs for 2 actuators (lift, tilt)"),
        "{e}"
    );
    // A scene without joint controllers has no gains to set.
    let (open, model) = common::load("hiab_valve_steps.toml", &[]);
    let mut sim = Sim::new(&open, model).unwrap();
    assert!(sim.set_gains(0, Gains::default()).is_err());
}
