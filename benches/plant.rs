//! Criterion benchmark of the plant: the valve-step scene, headless, per simulated second.
//! The real-time factor is 1 s divided by the reported time.

use boomlab::scene::{self, SceneSource};
use boomlab::sim::Sim;
use boomlab::telemetry::NullSink;
use criterion::{criterion_group, criterion_main, Criterion};

fn plant(c: &mut Criterion) {
    let src = SceneSource::from_file(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/hiab_valve_steps.toml"
    )))
    .expect("scene");
    // One simulated second around the first valve step (0.5 s .. 1.5 s of the scene).
    let (scene, model) = scene::load(&src, &["duration_s=1.5".to_string()]).expect("scene loads");
    c.bench_function("hiab_valve_steps: 1.5 s simulated", |b| {
        b.iter(|| {
            let mut sim = Sim::new(&scene, model.clone()).expect("sim");
            sim.run(&mut NullSink).expect("run");
            sim.physics_steps()
        })
    });
}

criterion_group!(benches, plant);
criterion_main!(benches);
