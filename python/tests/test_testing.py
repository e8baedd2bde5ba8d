"""boomlab.testing: the criteria as functions (checked against hand computations and against
`boomlab test` on the same runs), and test files run with a Python callable as the controller."""

import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import boomlab
from boomlab import testing

from conftest import REPO, short, write_test


def first_order(tau=0.2, t_step=1.0, dt=1e-3, end=5.0):
    t = np.round(np.arange(0.0, end + dt / 2, dt), 9)
    y = np.where(t >= t_step, 1.0 - np.exp(-(t - t_step) / tau), 0.0)
    return t, y


def test_step_figures_match_the_first_order_closed_form():
    """Step figures: a first-order lag's rise time is τ·ln 9 and its 2 % settling time τ·ln 50,
    to within the linear interpolation between 1 ms samples (< 1e-5 s here)."""
    t, y = first_order()
    run = testing.Run({}, {"t": t, "y": y})
    s = testing.step_info(t, y, 1.0, 5.0)
    assert abs(s.rise_time_s - 0.2 * math.log(9)) < 1e-5
    assert abs(s.settling_time_s - 0.2 * math.log(50)) < 1e-5
    assert s.overshoot == 0.0 and math.isnan(s.steady_state_error)
    ok = testing.step(run, "y", "rise_time_s", t0_s=1.0, t1_s=5.0, le=0.44)
    bad = testing.step(run, "y", "rise_time_s", t0_s=1.0, t1_s=5.0, le=0.43)
    assert ok and not bad
    assert bad.value == pytest.approx(0.2 * math.log(9), abs=1e-5)
    assert "rise_time_s" in repr(bad) and "<= 0.43" in repr(bad)


def test_temporal_violations_name_the_first_offending_sample():
    """Temporal assessments: the violation is the first sample that breaks the bound (found by
    hand with NumPy), with its time and value; eventually's value is the first sample within."""
    t, y = first_order()
    run = testing.Run({}, {"t": t, "y": y})
    k = int(np.argmax(y > 0.5))
    a = testing.always(run, "y", le=0.5)
    assert not a and a.violation == (t[k], y[k])
    assert testing.always(run, "y", le=0.5, until_s=t[k - 1])
    e = testing.eventually(run, "y", ge=0.5)
    assert e and e.value == t[k]
    never = testing.eventually(run, "y", ge=1.5, after_s=2.0)
    assert not never and "never reached" in never.actual
    j = int(np.argmax(np.abs(y - 1.0) <= 0.02))
    st = testing.stays(run, "y", within=[0.98, 1.02], hold_s=1.0)
    assert st and st.value == t[j]
    assert not testing.stays(run, "y", within=[0.98, 1.02], hold_s=4.0)


def test_trigger_and_tube_against_hand_computation():
    """Trigger–response and tube: a reference step answered within 0.3 s passes and within
    0.05 s fails at the trigger's time; a baseline offset by 0.001 passes a 0.002 tube and one
    offset by 0.01 fails by 0.008 at the first sample."""
    t, y = first_order()
    ref = np.where(t >= 1.0, 1.0, 0.0)
    run = testing.Run({}, {"t": t, "y": y, "ref": ref, "err": ref - y})
    assert testing.trigger(run, "ref", "err", moved=0.5, within_s=0.9, le=0.02)
    late = testing.trigger(run, "ref", "err", moved=0.5, within_s=0.05, le=0.02)
    assert not late and late.violation.t_s == 1.0
    assert testing.tube(run, {"t": t, "y": y + 0.001}, ["y"], atol=0.002)
    out = testing.tube(run, {"t": t, "y": y + 0.01}, ["y"], atol=0.002)
    assert not out and "beyond the tube by 0.008" in out.actual


def test_seed_pass_rate_is_the_closed_form_wilson_bound():
    """Over seeds: the pass rate's lower 95 % Wilson bound is (p + z²/2n − z√(p(1−p)/n + z²/4n²)) /
    (1 + z²/n) with z = 1.95996 (to 1e-12); a quantile is NumPy's linear one."""
    z = 1.959963984540054
    for k, n in [(5, 5), (7, 10), (0, 4), (19, 20)]:
        p = k / n
        lo = (p + z * z / (2 * n) - z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))) / (1 + z * z / n)
        assert abs(testing.wilson_lower(k, n) - lo) < 1e-12
    vals = [0.1, 0.6, 0.2, 0.35]
    assert testing.quantile(vals, 0.9) == pytest.approx(np.quantile(vals, 0.9), abs=1e-15)
    outcomes = [testing.summary(testing.Run({"x": v}), "x", le=0.5) for v in vals]
    assert not testing.over_seeds(outcomes)
    v = testing.over_seeds(outcomes, pass_rate=0.3)
    assert v and v.failing_seeds == [(1, "x 0.6")]
    assert testing.over_seeds(outcomes, quantile=0.5) and not testing.over_seeds(outcomes, quantile=0.9)


def test_bad_criteria_are_refused_in_one_line():
    """Bad input: a criterion without a bound, an unknown step figure and a missing channel are
    BoomlabErrors naming the field or the channel."""
    run = testing.Run({"x": 1.0}, {"t": [0.0, 1.0], "y": [0.0, 1.0]})
    with pytest.raises(boomlab.BoomlabError, match="give le, ge or within"):
        testing.summary(run, "x")
    with pytest.raises(boomlab.BoomlabError, match="figure 'rise'"):
        testing.step(run, "y", "rise", t0_s=0, t1_s=1, le=1)
    with pytest.raises(boomlab.BoomlabError, match="no telemetry column `z`"):
        testing.always(run, "z", le=1)
    with pytest.raises(boomlab.BoomlabError, match="no field `nope`"):
        testing.summary(run, "nope", le=1)


def test_a_python_callable_controller_is_judged_as_the_builtin_one(tmp_path):
    """The user's controller under test: the Python SFC as a callable (`file.py:function`) gives
    the built-in run's telemetry byte for byte on every seed, and the same verdicts."""
    ctl = REPO / "examples" / "python" / "sfc_controller.py"
    py = write_test(tmp_path, "python_sfc", f'controller = {{ python = "{ctl}:sfc_controller" }}')
    builtin = write_test(tmp_path, "builtin_sfc", "")
    rp = testing.run_test(py, out=tmp_path / "out", jobs=1)
    rb = testing.run_test(builtin, out=tmp_path / "out", jobs=2)
    assert rp.passed and rb.passed and rp.skipped is None
    assert [v.actual for v in rp.verdicts] == [v.actual for v in rb.verdicts]
    assert len(rp.runs) == 2
    for a, b in zip(rp.runs, rb.runs):
        assert a["seed"] == b["seed"] and a["status"] == "ok"
        assert (pathlib.Path(a["dir"]) / "telemetry.csv").read_bytes() == (pathlib.Path(b["dir"]) / "telemetry.csv").read_bytes()


def test_a_failing_python_controller_fails_its_runs_named(tmp_path):
    """Bad input: a callable that raises, or that leaves the run unfinished, fails the runs with
    its name and the exception; a module that does not import is named."""
    (tmp_path / "ctl.py").write_text(
        "def boom(sim):\n    raise ValueError('no gains')\n\ndef idle(sim):\n    sim.step([0.0, 0.0])\n"
    )
    r = testing.run_test(write_test(tmp_path, "boom", 'controller = { python = "ctl:boom" }', seeds=1),
                         out=tmp_path / "out")
    assert not r.passed and "ctl:boom raised ValueError: no gains" in r.verdicts[0].actual
    r = testing.run_test(write_test(tmp_path, "idle", 'controller = { python = "ctl:idle" }', seeds=1),
                         out=tmp_path / "out")
    assert not r.passed and "left the run at tick 1 of" in r.verdicts[0].actual
    r = testing.run_test(write_test(tmp_path, "gone", 'controller = { python = "nomodule:f" }', seeds=1),
                         out=tmp_path / "out")
    assert not r.passed and "cannot import 'nomodule'" in r.verdicts[0].actual


def test_functions_agree_with_boomlab_test_on_its_runs(tmp_path, boomlab_bin):
    """Same criteria: the functions judged on `boomlab test`'s own run folders give its
    verdict's words and values (one code judges both)."""
    t = write_test(tmp_path, "cli", "", seeds=2)
    out = tmp_path / "cli-out"
    p = subprocess.run([str(boomlab_bin), "test", str(t), "--json", "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rep = json.loads(p.stdout)["tests"][0]
    runs = [testing.Run.load(r["dir"]) for r in rep["runs"]]
    e_c = [(r["seed"], testing.summary(run, "e_c_max_m", le=1.0)) for r, run in zip(rep["runs"], runs)]
    late = [(r["seed"], testing.always(run, "e_c", after_s=1.5, le=1.0)) for r, run in zip(rep["runs"], runs)]
    tight = [(r["seed"], testing.always(run, "e_c", after_s=1.5, le=0.3)) for r, run in zip(rep["runs"], runs)]
    verdicts = [testing.over_seeds(e_c), testing.over_seeds(late), testing.over_seeds(tight)]
    assert [v["pass"] for v in rep["verdicts"]] == [True, True, False]
    for got, want in zip(verdicts, rep["verdicts"]):
        assert (got.passed, got.expected, got.actual) == (want["pass"], want["expected"], want["actual"])
        assert got.failing_seeds == [tuple(f) for f in want["failing_seeds"]]
    assert e_c[0][1].value == runs[0].summary["e_c_max_m"]


def test_a_sim_with_out_is_judged_after_its_run(tmp_path):
    """Run.of: a package run with `out` is judged from its outputs; its e_c column's largest
    value is the summary's e_c_max_m."""
    sim = boomlab.Sim(None, out=tmp_path / "run", overrides=short(2.0), controller="builtin")
    sim.run(lambda obs: np.zeros(2))
    run = testing.Run.of(sim)
    e_max = float(np.nanmax(run.telemetry["e_c"]))
    assert testing.always(run, "e_c", le=e_max) and not testing.always(run, "e_c", le=e_max * (1 - 1e-9))
    assert testing.summary(run, "e_c_max_m", within=[e_max, e_max])


def test_the_guides_python_example_runs(tmp_path, monkeypatch):
    """Docs: the Python example of the guide's chapter on tests runs, its assertions hold and
    it prints the verdict its last comment shows."""
    import contextlib
    import io
    import re

    text = (REPO / "docs" / "src" / "testing.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the chapter has a Python example"
    monkeypatch.chdir(tmp_path)
    for code in blocks:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, "testing.md", "exec"), {})
        shown = [line[2:] for line in code.splitlines() if line.startswith("# ")]
        assert out.getvalue().splitlines() == shown


def test_each_test_folder_gets_its_own_controller_module(tmp_path):
    """Python controllers: two test folders with a `ctl.py` each run their own (not the first
    one imported), and a controller that stops early still leaves its summary."""
    for name, body in [("a", "def make(sim):\n    return lambda obs: [0.0, 0.0]\n"),
                       ("b", "def make(sim):\n    raise RuntimeError('the b controller')\n")]:
        (tmp_path / name).mkdir()
        (tmp_path / name / "ctl.py").write_text(body)
    ra = testing.run_test(write_test(tmp_path / "a", "a", 'controller = { python = "ctl:make" }', seeds=1),
                          out=tmp_path / "out")
    rb = testing.run_test(write_test(tmp_path / "b", "b", 'controller = { python = "ctl:make" }', seeds=1),
                          out=tmp_path / "out")
    assert ra.runs[0]["status"] == "ok"
    assert "the b controller" in rb.verdicts[0].actual


def test_over_seeds_takes_a_violation_without_a_value(tmp_path):
    """Over seeds: an assessment whose window holds no sample (its violation's time and value are
    NaN) combines over seeds as a failure, not a crash; a string for `sets` is refused."""
    run = testing.Run({}, {"t": [0.0, 1.0], "y": [0.0, 1.0]})
    o = testing.eventually(run, "y", ge=0.5, after_s=2.0)
    assert not o and math.isnan(o.violation.value)
    v = testing.over_seeds([o, o])
    assert not v and len(v.failing_seeds) == 2
    with pytest.raises(boomlab.BoomlabError, match="a list of KEY=VALUE"):
        boomlab.Sim(None, sets="duration_s=2")
