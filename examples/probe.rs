use boomlab::scene::{self, SceneSource};
use boomlab::sim::Sim;
use boomlab::telemetry::NullSink;
use std::time::Instant;
fn main() {
    let src = SceneSource::embedded_default();
    let extra: Vec<String> = std::env::args().skip(1).collect();
    for sets in [
        vec![],
        vec!["rates.hydraulic_substeps=2".to_string()],
        vec!["rates.hydraulic_substeps=1".to_string()],
        vec![
            "hydraulics.enabled=false".to_string(),
            "physics.joint_limits=false".into(),
        ],
    ] {
        let mut s = sets.clone();
        s.push("duration_s=40".into());
        s.extend(extra.iter().cloned());
        let (sc, m) = scene::load(&src, &s).unwrap();
        let mut best = f64::INFINITY;
        let mut steps = 0;
        let mut tt = 0.0;
        for _ in 0..3 {
            let mut sim = Sim::new(&sc, m.clone()).unwrap();
            let t = Instant::now();
            sim.run(&mut NullSink).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            steps = sim.physics_steps;
            tt = sim.t_s;
        }
        println!(
            "{:?}: {:.2} us/step, {:.0}x",
            sets,
            best / steps as f64 * 1e6,
            tt / best
        );
    }
}
