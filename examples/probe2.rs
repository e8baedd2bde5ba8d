use boomlab::physics::{Physics, PhysicsOptions};
use std::time::Instant;
fn main() {
    let m = boomlab::model::urdf::load_file(std::path::Path::new("urdf/hiab031.urdf")).unwrap();
    for (cols, it) in [(false, 1), (true, 1)] {
        let mut p = Physics::new(
            &m,
            &PhysicsOptions {
                dt_s: 1e-3,
                gravity_m_s2: nalgebra::Vector3::new(0., 0., -9.81),
                joint_limits: cols,
                solver_iterations: it,
                colliders: cols,
            },
            &[1.13, -1.53],
        );
        let n = 40000;
        let t = Instant::now();
        for _ in 0..n {
            p.clear_forces();
            p.step();
        }
        println!(
            "colliders {cols} iters {it}: {:.2} us/step",
            t.elapsed().as_secs_f64() / n as f64 * 1e6
        );
    }
}
