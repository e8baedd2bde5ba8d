"""The HIAB paper's P controller (Sect. III, eq. 20) in Python, through the package.

u_j = Kp_j (q_ref_j − q_fb_j) on the fed-back estimate, saturated at ±1 by the valve (the
simulation clamps every command, as the built-in controller does), valves closed while the sensors
calibrate. With the scene's gains this is the built-in `p` controller, so its telemetry.csv is
byte for byte the built-in run's (`boomlab run scenes/hiab_path_p_encoder.toml`).

    python examples/python/p_controller.py [SCENE] [OUT]
"""

import sys

import numpy as np

import boomlab


def p_controller(sim: boomlab.Sim):
    kp = sim.control.kp  # the scene's gains, per joint

    def control(obs: boomlab.Observation) -> np.ndarray:
        if obs.t < sim.engage_s:  # the gyro biases are measured at rest
            return np.zeros(len(kp))
        return kp * (obs.reference.q - obs.feedback.q)  # the valves saturate it at ±1

    return control


if __name__ == "__main__":
    scene = sys.argv[1] if len(sys.argv) > 1 else "hiab_path_p_encoder.toml"
    out = sys.argv[2] if len(sys.argv) > 2 else "runs/python_p"
    sim = boomlab.Sim.from_scene(scene, out=out)
    s = sim.run(p_controller(sim))
    print(f"{s['scene']}: e_c max {s['e_c_max_m']:.4f} m, RMS {s['e_c_rms_m']:.4f} m; wrote {out}/")
