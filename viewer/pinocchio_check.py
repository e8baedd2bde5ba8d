#!/usr/bin/env python3
"""Cross-checks boomlab's multibody against Pinocchio, an independent URDF parser and
rigid-body dynamics library (pip install pin==4.1.0).

Loads the URDF with Pinocchio, starts from the first row of a boomlab telemetry.csv of a passive
scene (hydraulics off, limits off; e.g. scenes/hiab_passive_swing.toml), integrates Pinocchio's
forward dynamics (ABA) with RK4 at a fine step, and compares the joint angles and the mechanical
energy with boomlab's over the first --window seconds. Prints one JSON line; exits 1 when the
angles differ by more than --tol times the swing, 2 on bad input.

    python3 viewer/pinocchio_check.py --urdf urdf/hiab031.urdf --telemetry runs/hiab_passive_swing/telemetry.csv
"""
import argparse
import csv
import json
import sys

try:
    import numpy as np
    import pinocchio as pin
except ImportError as e:  # pragma: no cover
    print(f"error: {e}: install Pinocchio with `pip install pin==4.1.0`", file=sys.stderr)
    sys.exit(2)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--urdf", required=True)
    ap.add_argument("--telemetry", required=True)
    ap.add_argument("--window", type=float, default=2.0, help="seconds compared (default 2)")
    ap.add_argument("--step", type=float, default=1e-4, help="RK4 step of the reference (s)")
    ap.add_argument("--tol", type=float, default=0.01, help="allowed angle error / swing")
    ap.add_argument("--gravity", type=float, default=9.81)
    a = ap.parse_args()

    model = pin.buildModelFromUrdf(a.urdf)
    model.gravity.linear = np.array([0.0, 0.0, -a.gravity])
    data = model.createData()
    names = list(model.names)[1:]
    with open(a.telemetry, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print(f"error: {a.telemetry}: no rows", file=sys.stderr)
        return 2
    missing = [n for n in names if f"{n}_q" not in rows[0]]
    if missing:
        print(f"error: {a.telemetry}: no columns for joints {missing}", file=sys.stderr)
        return 2
    t = np.array([float(r["t"]) for r in rows])
    q_b = np.array([[float(r[f"{n}_q"]) for n in names] for r in rows])
    e_b = np.array([float(r["energy_j"]) for r in rows])
    keep = t <= a.window + 1e-12
    t, q_b, e_b = t[keep], q_b[keep], e_b[keep]

    q = q_b[0].copy()
    v = np.zeros(model.nv)
    tau = np.zeros(model.nv)

    def f(q, v):
        return v, pin.aba(model, data, q, v, tau)

    def energy(q, v):
        return pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q)

    h = a.step
    q_p = [q.copy()]
    e_p = [energy(q, v)]
    now = 0.0
    for tk in t[1:]:
        while now < tk - 1e-12:
            dt = min(h, tk - now)
            k1q, k1v = f(q, v)
            k2q, k2v = f(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v)
            k3q, k3v = f(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v)
            k4q, k4v = f(q + dt * k3q, v + dt * k3v)
            q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
            v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            now += dt
        q_p.append(q.copy())
        e_p.append(energy(q, v))
    q_p = np.array(q_p)
    e_p = np.array(e_p)
    err = float(np.max(np.abs(q_p - q_b)))
    swing = float(np.max(np.ptp(q_b, axis=0)))
    out = {
        "joints": names,
        "window_s": float(t[-1]),
        "max_angle_error_rad": err,
        "swing_rad": swing,
        "relative_error": err / swing if swing > 0 else float("inf"),
        "energy_start_boomlab_j": float(e_b[0]),
        "energy_start_pinocchio_j": float(e_p[0]),
        "max_energy_difference_j": float(np.max(np.abs(e_p - e_b))),
        "pinocchio_energy_drift_j": float(np.max(np.abs(e_p - e_p[0]))),
        "total_mass_kg": float(sum(i.mass for i in model.inertias)),
    }
    print(json.dumps(out))
    return 0 if err <= a.tol * swing else 1


if __name__ == "__main__":
    sys.exit(main())
