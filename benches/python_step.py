"""The Python package's speed on the default scene (16 s simulated, 8000 ticks at 500 Hz):

* `builtin`: the scene's own SFC in the loop, stepped from Python with a constant command —
  the simulation plus the boundary (one `step` call and its observation per tick);
* `python`: the paper's SFC written in Python (examples/python/sfc_controller.py) — what a user
  gets;
* `views`: `python` plus reading every group of the observation each tick.

Prints the median of N repeats of each (wall time, real-time factor, µs per tick). The
simulation alone is `boomlab bench` / `boomlab run --no-record`; the per-step overhead of the
boundary is `builtin`'s µs per tick minus that.

    python benches/python_step.py [N]
"""

import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "examples" / "python"))
import boomlab  # noqa: E402
from sfc_controller import sfc_controller  # noqa: E402


def timed(make, law_of):
    sim = make()
    law = law_of(sim)
    obs = sim.observation()
    t0 = time.perf_counter()
    while not sim.done:
        obs = sim.step(law(obs))
    return time.perf_counter() - t0, sim.ticks, sim.duration_s


def main(n: int) -> None:
    cases = {
        "builtin": (lambda: boomlab.Sim(controller="builtin"), lambda sim: (lambda obs, u=[0.0, 0.0]: u)),
        "python": (lambda: boomlab.Sim(), sfc_controller),
        "views": (lambda: boomlab.Sim(), lambda sim: (lambda obs, f=sfc_controller(sim): (obs.sensors, obs.truth, obs.estimates, f(obs))[-1])),
    }
    for name, (make, law_of) in cases.items():
        runs = [timed(make, law_of) for _ in range(n)]
        wall = statistics.median(r[0] for r in runs)
        ticks, dur = runs[0][1], runs[0][2]
        print(f"{name:8s} wall {wall * 1e3:7.1f} ms  {dur / wall:6.1f}x real time  {wall / ticks * 1e6:6.2f} us/tick  (median of {n})")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
