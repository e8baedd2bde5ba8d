"""The FMU's speed through FMPy on the default scene (16 s simulated, 8000 ticks at 500 Hz),
beside the package's (benches/python_step.py):

* `fmu_const`: FMPy's FMU2Slave stepping the FMU of the default scene with a constant
  command: per tick one fmi2SetReal of the two inputs, one fmi2DoStep of 2 ms and one
  fmi2GetReal of every output (the boundary an importer pays);
* `fmu_sfc`: the same with the paper's SFC computed in Python from those outputs (the
  scene's gains), what a user closing the loop in FMPy gets.

Prints the median of N repeats of each (wall time, real-time factor, µs per tick).

    boomlab fmu --out /tmp/default.fmu        # a release build's boomlab and library
    python benches/fmu_step.py /tmp/default.fmu [N]
"""

import statistics
import sys
import tempfile
import time

import boomlab
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

DT = 0.002


def timed(unzipped, md, law_of):
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bench")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    law = law_of(names)
    stop = float(md.defaultExperiment.stopTime)
    ticks = int(round(stop / DT))
    obs = s.getReal(outputs)
    t = 0.0
    t0 = time.perf_counter()
    for k in range(ticks):
        s.setReal(inputs, law(obs))
        s.doStep(t, DT)
        t = (k + 1) * DT
        obs = s.getReal(outputs)
    wall = time.perf_counter() - t0
    s.terminate()
    s.freeInstance()
    return wall, ticks, stop


def sfc(names):
    sim = boomlab.Sim()
    g, engage = sim.control, sim.engage_s
    i = {n: k for k, n in enumerate(names)}
    joints = sim.joint_names
    idx = [(i[f"{j}_q_ref"], i[f"{j}_q_fb"], i[f"{j}_qd_fb"], i[f"{j}_qdd_fb"]) for j in joints]
    gains = list(zip(g.kp, g.kv, g.ka))
    it = i["t"]

    def law(obs):
        if obs[it] < engage:
            return [0.0] * len(idx)
        return [kp * (obs[r] - obs[q]) - kv * obs[qd] - ka * obs[qdd] for (r, q, qd, qdd), (kp, kv, ka) in zip(idx, gains)]

    return law


def main(fmu: str, n: int) -> None:
    unzipped = extract(fmu, tempfile.mkdtemp())
    md = read_model_description(unzipped)
    cases = {"fmu_const": lambda names: (lambda obs, u=[0.0, 0.0]: u), "fmu_sfc": sfc}
    for name, law_of in cases.items():
        runs = [timed(unzipped, md, law_of) for _ in range(n)]
        wall = statistics.median(r[0] for r in runs)
        ticks, dur = runs[0][1], runs[0][2]
        print(f"{name:9s} wall {wall * 1e3:7.1f} ms  {dur / wall:6.1f}x real time  {wall / ticks * 1e6:6.2f} us/tick  (median of {n})")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 7)
