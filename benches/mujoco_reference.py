"""MuJoCo's bare physics on the same boom, for scale beside `boomlab bench`.

Loads urdf/hiab031.urdf directly (MuJoCo merges the fixed joints: base into the world, the
payload into link 2), steps it at boomlab's 2 ms (500 Hz) with contacts off, from the default
scene's start pose, and prints the real-time factor of each integrator (median of 7 runs of
200 s simulated, stepped inside MuJoCo with one call). Only the multibody: no hydraulics,
sensors, estimators or control.

    python3 -m pip install mujoco==4.0.1
    python3 benches/mujoco_reference.py
"""
import pathlib
import statistics
import time

import mujoco

URDF = pathlib.Path(__file__).resolve().parent.parent / "urdf" / "hiab031.urdf"
START = [1.2087, -1.9354]  # the default scene's initial joint angles (rad)
STEPS = 100_000


def main():
    print(f"mujoco {mujoco.__version__}, {URDF.name}, 2 ms step, contacts off")
    for name, integrator in [
        ("Euler", mujoco.mjtIntegrator.mjINT_EULER),
        ("implicitfast", mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
        ("RK4", mujoco.mjtIntegrator.mjINT_RK4),
    ]:
        m = mujoco.MjModel.from_xml_path(str(URDF))
        m.opt.timestep = 0.002
        m.opt.integrator = integrator
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        m.jnt_limited[:] = 0  # a free double pendulum: no limit constraints in the way
        d = mujoco.MjData(m)
        factors = []
        for _ in range(7):
            mujoco.mj_resetData(m, d)
            d.qpos[:] = START
            t0 = time.perf_counter()
            mujoco.mj_step(m, d, nstep=STEPS)
            factors.append(STEPS * m.opt.timestep / (time.perf_counter() - t0))
        rtf = statistics.median(factors)
        print(f"  {name:13s} {rtf:7.0f}x real time, {2e3 / rtf:5.2f} us per step")


if __name__ == "__main__":
    main()
