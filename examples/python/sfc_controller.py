"""The HIAB paper's state-feedback controller (Fig. 4) in Python, through the package.

u_j = sat(Kp_j e_j − Kv_j ω_j − Ka_j α_j), e = q_ref − q_fb, on the fed-back rate and
acceleration, valves closed while the sensors calibrate. With the scene's gains this is the
built-in `sfc` controller: its telemetry.csv is byte for byte the default scene's
(`boomlab run`).

    python examples/python/sfc_controller.py [SCENE] [OUT]
"""

import sys

import numpy as np

import boomlab


def sfc_controller(sim: boomlab.Sim):
    g = sim.control  # the scene's gains, per joint

    def control(obs: boomlab.Observation) -> np.ndarray:
        if obs.t < sim.engage_s:  # the gyro biases are measured at rest
            return np.zeros(len(g.kp))
        f = obs.feedback
        return g.kp * (obs.reference.q - f.q) - g.kv * f.qd - g.ka * f.qdd  # saturated at ±1 by the valves

    return control


if __name__ == "__main__":
    scene = sys.argv[1] if len(sys.argv) > 1 else None  # None: the default scene
    out = sys.argv[2] if len(sys.argv) > 2 else "runs/python_sfc"
    sim = boomlab.Sim.from_scene(scene, out=out)
    s = sim.run(sfc_controller(sim))
    print(f"{s['scene']}: e_c max {s['e_c_max_m']:.4f} m, RMS {s['e_c_rms_m']:.4f} m; wrote {out}/")
