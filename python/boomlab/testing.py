"""Tracking-error tests from Python: ``boomlab test``'s criteria as functions over a finished
run's outputs, and whole test files run with a Python callable as the controller.

    from boomlab import testing
    run = testing.Run.load("runs/mine")                  # summary.json and telemetry.csv
    assert testing.summary(run, "e_c_max_m", le=0.16)
    assert testing.always(run, "e_c", le=0.2, after_s=1.0)
    assert testing.step(run, "wire_q", "settling_time_s", t0_s=1, t1_s=3, le=1.0)

Every criterion is judged by the same code as ``boomlab test`` (the numbers and the words of
its table are the same); each returns an :class:`Outcome`, true when the run meets it, whose
``repr`` says what the run did and what was asked. :func:`run_test` runs a test file as
``boomlab test`` does; its ``controller = { python = "module:function" }`` runs here, the
callable driving the package's :class:`boomlab.Sim`. The pytest plugin
(:mod:`boomlab.pytest_plugin`) collects test files as pytest items.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import math
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import BoomlabError

__all__ = [
    "Run",
    "Outcome",
    "Violation",
    "Verdict",
    "StepInfo",
    "TestReport",
    "summary",
    "step",
    "always",
    "eventually",
    "stays",
    "trigger",
    "tube",
    "over_seeds",
    "step_info",
    "wilson_lower",
    "quantile",
    "run_test",
    "find_tests",
]

PathLike = Union[str, "os.PathLike[str]"]
STEP_FIGURES = ("rise_time_s", "settling_time_s", "overshoot", "undershoot", "steady_state_error")


class Run:
    """A finished run's outputs: ``summary`` (``summary.json`` as a dict) and ``telemetry``
    (each column by name, a NumPy array; ``t`` the time). Build it from a run folder
    (:meth:`load`), a finished :class:`boomlab.Sim` with ``out`` (:meth:`of`), or your own
    arrays."""

    def __init__(self, summary: Optional[Mapping[str, Any]] = None,
                 telemetry: Optional[Mapping[str, Sequence[float]]] = None,
                 folder: Optional[PathLike] = None) -> None:
        self.summary: Dict[str, Any] = dict(summary or {})
        self._telemetry = None if telemetry is None else {k: np.asarray(v, dtype=float) for k, v in telemetry.items()}
        self.folder = None if folder is None else os.fspath(folder)

    @classmethod
    def load(cls, folder: PathLike) -> "Run":
        """A run folder of ``boomlab run`` (or of the package with ``out``): its
        ``summary.json`` now, its ``telemetry.csv`` when a criterion first needs it."""
        folder = os.fspath(folder)
        path = os.path.join(folder, "summary.json")
        try:
            with open(path, encoding="utf-8") as f:
                summary = json.load(f)
        except OSError as e:
            raise BoomlabError(f"{path}: {e.strerror}") from None
        except ValueError as e:
            raise BoomlabError(f"{path}: not JSON: {e}") from None
        return cls(summary, None, folder)

    @classmethod
    def of(cls, sim: Any) -> "Run":
        """A finished :class:`boomlab.Sim`'s outputs (it needs ``out``)."""
        if sim.out is None or sim.summary is None:
            raise BoomlabError("Run.of: the Sim has no outputs yet (give it out=DIR and run it to its end)")
        return cls.load(sim.out)

    @staticmethod
    def read_csv(path: PathLike) -> Dict[str, np.ndarray]:
        """A CSV of numbers by column (a telemetry file, a baseline), read as ``boomlab test``
        reads it: booleans and empty cells as NaN."""
        path = os.fspath(path)
        columns = _core.read_csv(path)
        if not columns:
            raise BoomlabError(f"{path}: empty, no header")
        return {n: np.frombuffer(b, dtype="<f8").copy() for n, b in columns}

    @property
    def telemetry(self) -> Dict[str, np.ndarray]:
        if self._telemetry is None:
            if self.folder is None:
                raise BoomlabError("the run has no telemetry")
            self._telemetry = self.read_csv(os.path.join(self.folder, "telemetry.csv"))
        return self._telemetry

    def columns(self, names: Sequence[str]) -> Dict[str, List[float]]:
        """``t`` and the named columns as lists (those the run has)."""
        tel = self.telemetry
        return {n: tel[n].tolist() for n in ("t", *names) if n in tel}

    def __repr__(self) -> str:
        return f"boomlab.testing.Run({self.folder or 'in memory'!r}, {len(self.summary)} summary fields)"


def _as_run(run: Union[Run, PathLike]) -> Run:
    return run if isinstance(run, Run) else Run.load(run)


class Violation(NamedTuple):
    """The first sample that breaks a criterion: its time (s) and value."""

    t_s: float
    value: float


def _violation(v: Optional[Mapping[str, Any]]) -> Optional[Violation]:
    if v is None:
        return None
    nan = lambda x: math.nan if x is None else float(x)  # noqa: E731 (JSON writes NaN as null)
    return Violation(nan(v["t_s"]), nan(v["value"]))


@dataclass(frozen=True)
class Outcome:
    """One criterion on one run: whether it holds (the object is truthy then), its figure
    (``value``: a summary field, a step figure, when the channel entered the bound, a tube's
    largest deviation), the first ``violation`` and what the run did (``actual``) against what
    was asked (``expected``), in ``boomlab test``'s words."""

    criterion: str
    passed: bool
    value: Optional[float]
    violation: Optional[Violation]
    actual: str
    expected: str
    _expect: Dict[str, Any] = field(repr=False, compare=False, default_factory=dict)

    def __bool__(self) -> bool:
        return self.passed

    def __repr__(self) -> str:
        return f"{'PASS' if self.passed else 'FAIL'} {self.criterion}: {self.actual} (expected {self.expected})"


def _bound(le: Optional[float], ge: Optional[float], within: Optional[Sequence[float]]) -> Dict[str, Any]:
    b: Dict[str, Any] = {}
    if le is not None:
        b["le"] = float(le)
    if ge is not None:
        b["ge"] = float(ge)
    if within is not None:
        lo, hi = within
        b["within"] = [float(lo), float(hi)]
    return b


def _judge(run: Union[Run, PathLike], expect: Dict[str, Any], channels: Sequence[str],
           baseline: Optional[Dict[str, List[float]]] = None) -> Outcome:
    run = _as_run(run)
    expect.setdefault("name", "criterion")
    cols = run.columns(channels) if channels else {}
    r = json.loads(_core.judge(json.dumps(expect), json.dumps(run.summary), cols, baseline))
    return Outcome(r["label"], r["pass"], r["value"], _violation(r["violation"]), r["actual"], r["expected"], expect)


def summary(run: Union[Run, PathLike], field: str, *, le: Optional[float] = None, ge: Optional[float] = None,
            within: Optional[Sequence[float]] = None) -> Outcome:
    """A ``summary.json`` field by dotted path (``e_c_max_m``, ``joints.lift.q_err_rms_rad``;
    a boolean is 1 when true) held to the bound."""
    return _judge(run, {"summary": field, **_bound(le, ge, within)}, ())


def step(run: Union[Run, PathLike], channel: str, figure: str, *, t0_s: float, t1_s: float, band: float = 0.02,
         reference: Optional[str] = None, le: Optional[float] = None, ge: Optional[float] = None,
         within: Optional[Sequence[float]] = None) -> Outcome:
    """A step-response figure of a telemetry channel over [t0_s, t1_s] (MATLAB's
    ``stepinfo``): ``figure`` one of rise_time_s, settling_time_s, overshoot, undershoot,
    steady_state_error (against ``reference``'s value at t1_s)."""
    if figure not in STEP_FIGURES:
        raise BoomlabError(f"step: figure {figure!r} is not one of {', '.join(STEP_FIGURES)}")
    spec: Dict[str, Any] = {"channel": channel, "t0_s": float(t0_s), "t1_s": float(t1_s), "band": float(band),
                            "figure": figure}
    if reference is not None:
        spec["reference"] = reference
    return _judge(run, {"step": spec, **_bound(le, ge, within)}, [channel] + ([reference] if reference else []))


def _temporal(kind: str, run: Union[Run, PathLike], channel: str, after_s: float, until_s: Optional[float],
              bound: Dict[str, Any], hold_s: Optional[float] = None) -> Outcome:
    e: Dict[str, Any] = {kind: channel, "after_s": float(after_s), **bound}
    if until_s is not None:
        e["until_s"] = float(until_s)
    if hold_s is not None:
        e["hold_s"] = float(hold_s)
    return _judge(run, e, [channel])


def always(run: Union[Run, PathLike], channel: str, *, le: Optional[float] = None, ge: Optional[float] = None,
           within: Optional[Sequence[float]] = None, after_s: float = 0.0, until_s: Optional[float] = None) -> Outcome:
    """Every sample of the channel in [after_s, until_s] holds the bound; else the first that
    does not is the violation."""
    return _temporal("always", run, channel, after_s, until_s, _bound(le, ge, within))


def eventually(run: Union[Run, PathLike], channel: str, *, le: Optional[float] = None, ge: Optional[float] = None,
               within: Optional[Sequence[float]] = None, after_s: float = 0.0,
               until_s: Optional[float] = None) -> Outcome:
    """Some sample of the channel in [after_s, until_s] holds the bound (``value``: when)."""
    return _temporal("eventually", run, channel, after_s, until_s, _bound(le, ge, within))


def stays(run: Union[Run, PathLike], channel: str, *, hold_s: float, le: Optional[float] = None,
          ge: Optional[float] = None, within: Optional[Sequence[float]] = None, after_s: float = 0.0) -> Outcome:
    """After ``after_s`` the channel enters the bound and stays within it for at least
    ``hold_s`` (``value``: when it entered)."""
    return _temporal("stays", run, channel, after_s, None, _bound(le, ge, within), hold_s)


def trigger(run: Union[Run, PathLike], channel: str, response: str, *, moved: float, within_s: float,
            le: Optional[float] = None, ge: Optional[float] = None,
            within: Optional[Sequence[float]] = None) -> Outcome:
    """Whenever ``channel`` has moved by more than ``moved`` since it last fired, ``response``
    holds the bound within ``within_s``."""
    spec = {"channel": channel, "moved": float(moved), "response": response, "within_s": float(within_s)}
    return _judge(run, {"trigger": spec, **_bound(le, ge, within)}, [channel, response])


def tube(run: Union[Run, PathLike], baseline: Union[Run, PathLike, Mapping[str, Sequence[float]]],
         channels: Sequence[str], *, atol: float = 0.0, rtol: float = 0.0, time_tol_s: float = 0.0) -> Outcome:
    """Each channel within max(atol, rtol·|baseline|) of the baseline, matched anywhere within
    ±time_tol_s; ``baseline`` a baseline CSV, a run (folder or :class:`Run`) or columns by
    name (with ``t``). ``value``: the largest deviation."""
    channels = list(channels)
    if isinstance(baseline, Run):
        name, base = baseline.folder or "<run>", baseline.columns(channels)
    elif isinstance(baseline, Mapping):
        name, base = "<columns>", {k: np.asarray(v, dtype=float).tolist() for k, v in baseline.items()}
    elif os.path.isdir(os.fspath(baseline)):
        name, base = os.fspath(baseline), Run.load(baseline).columns(channels)
    else:
        name = os.fspath(baseline)
        base = {k: v.tolist() for k, v in Run.read_csv(name).items()}
    spec = {"channels": channels, "baseline": name, "atol": float(atol), "rtol": float(rtol),
            "time_tol_s": float(time_tol_s)}
    return _judge(run, {"tube": spec}, channels, base)


@dataclass(frozen=True)
class Verdict:
    """A criterion over seeds, as ``boomlab test`` gives it: whether it holds, what it asks,
    what the runs gave, the failing seeds with what each did, the first failing seed's
    violation."""

    criterion: str
    required: bool
    passed: bool
    expected: str
    actual: str
    failing_seeds: List[Tuple[int, str]]
    violation: Optional[Violation]

    def __bool__(self) -> bool:
        return self.passed

    @classmethod
    def _of(cls, v: Mapping[str, Any]) -> "Verdict":
        return cls(v["criterion"], v["required"], v["pass"], v["expected"], v["actual"],
                   [(int(s), str(w)) for s, w in v["failing_seeds"]], _violation(v["violation"]))

    def __repr__(self) -> str:
        word = "PASS" if self.passed else ("FAIL" if self.required else "WARN")
        return f"{word} {self.criterion}: {self.actual} (expected {self.expected})"


def over_seeds(outcomes: Sequence[Union[Outcome, Tuple[int, Outcome]]], *, pass_rate: Optional[float] = None,
               confidence: Optional[float] = None, quantile: Optional[float] = None, le: Optional[float] = None,
               ge: Optional[float] = None, within: Optional[Sequence[float]] = None) -> Verdict:
    """One criterion's outcomes on several runs (the same criterion, each optionally with its
    seed) combined as a test file's ``over_seeds`` does: every run passes (default), the pass
    rate's lower Wilson bound at ``confidence`` (default 0.95) is at least ``pass_rate``, or the
    ``quantile`` of the runs' values holds the bound (``le``/``ge``/``within``, default the
    criterion's own)."""
    pairs = [o if isinstance(o, tuple) else (k, o) for k, o in enumerate(outcomes)]
    if not pairs:
        raise BoomlabError("over_seeds: no outcomes")
    expect = dict(pairs[0][1]._expect)
    if any(o._expect != expect for _, o in pairs):
        raise BoomlabError("over_seeds: the outcomes are of different criteria")
    expect["name"] = pairs[0][1].criterion
    o: Dict[str, Any] = {}
    if pass_rate is not None:
        o["pass_rate"] = float(pass_rate)
    if confidence is not None:
        o["confidence"] = float(confidence)
    if quantile is not None:
        o["quantile"] = float(quantile)
    expect["over_seeds"] = o
    b = _bound(le, ge, within)
    if b:
        for k in ("le", "ge", "within"):
            expect.pop(k, None)
        expect.update(b)
    def finite(x: Optional[float]) -> Optional[float]:  # JSON has no NaN: null, read back as NaN
        return None if x is None or not math.isfinite(x) else float(x)

    results = [[int(s), {"pass": r.passed, "value": finite(r.value), "actual": r.actual,
                         "violation": None if r.violation is None else
                         {"t_s": finite(r.violation.t_s), "value": finite(r.violation.value)}}] for s, r in pairs]
    return Verdict._of(json.loads(_core.verdict(json.dumps(expect), json.dumps(results))))


class StepInfo(NamedTuple):
    """MATLAB ``stepinfo``'s figures (times in s from t0; overshoot and undershoot fractions
    of the step; NaN where undefined)."""

    rise_time_s: float
    settling_time_s: float
    overshoot: float
    undershoot: float
    peak: float
    peak_time_s: float
    steady_state_error: float
    initial: float
    final_value: float


def step_info(t: Sequence[float], y: Sequence[float], t0_s: float, t1_s: float, band: float = 0.02,
              reference: Optional[float] = None) -> Optional[StepInfo]:
    """The step-response figures of (t, y) over [t0_s, t1_s] (None without a step)."""
    s = _core.step_info(np.asarray(t, dtype=float).tolist(), np.asarray(y, dtype=float).tolist(), float(t0_s),
                        float(t1_s), float(band), None if reference is None else float(reference))
    if s is None:
        return None
    d = json.loads(s)
    return StepInfo(*(math.nan if d[f] is None else float(d[f]) for f in StepInfo._fields))


def wilson_lower(k: int, n: int, confidence: float = 0.95) -> float:
    """The lower end of the Wilson score interval of k passes in n runs."""
    return _core.wilson_lower(int(k), int(n), float(confidence))


def quantile(values: Sequence[float], q: float) -> float:
    """The q-quantile (linear between order statistics, as ``numpy.quantile``'s default)."""
    return _core.quantile([float(v) for v in values], float(q))


@dataclass(frozen=True)
class TestReport:
    """A test file's outcome, as ``boomlab test --json`` gives it."""

    __test__ = False  # not a pytest test class

    name: str
    file: str
    passed: bool
    skipped: Optional[str]
    verdicts: List[Verdict]
    runs: List[Dict[str, Any]]
    reproduce: str
    recordings: List[Dict[str, Any]]

    def verdict(self, criterion: str) -> Verdict:
        for v in self.verdicts:
            if v.criterion == criterion:
                return v
        raise KeyError(f"{self.name} has no criterion {criterion!r}")

    def reproduce_seed(self, seed: int, out: str) -> str:
        """The command that reruns one seed alone (built-in controllers)."""
        return self.reproduce.replace("{seed}", str(seed)).replace("{out}", out)


def _load_file(path: str) -> Any:
    """A controller's file as a module of its own (a name unique to its path, registered in
    sys.modules so that what it defines pickles), its folder on sys.path for its own imports."""
    import hashlib

    if not os.path.isfile(path):
        raise BoomlabError(f"controller.python: no file {path}")
    name = "boomlab_controller_" + hashlib.sha1(path.encode()).hexdigest()[:12]
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise BoomlabError(f"controller.python: {path} is not a Python file")
    mod = importlib.util.module_from_spec(spec)
    folder = os.path.dirname(path)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    sys.modules[name] = mod
    try:
        spec.loader.exec_module(mod)
    except BaseException:
        del sys.modules[name]
        raise
    return mod


def _load_callable(spec: str, test_dir: str) -> Callable[..., Any]:
    """`file.py:function` (relative to the test file) or `module:function`: a module beside the
    test file is loaded from there (two test folders with a `ctl.py` each get their own), any
    other is imported as Python imports it."""
    module, _, name = spec.rpartition(":")
    if module.endswith(".py"):
        mod = _load_file(os.path.normpath(os.path.join(test_dir, module)))
    elif "." not in module and os.path.isfile(os.path.join(test_dir, module + ".py")):
        mod = _load_file(os.path.normpath(os.path.join(test_dir, module + ".py")))
    else:
        try:
            mod = importlib.import_module(module)
        except ImportError as e:
            raise BoomlabError(f"controller.python: cannot import {module!r} (from {test_dir}): {e}") from None
    fn = getattr(mod, name, None)
    if not callable(fn):
        raise BoomlabError(f"controller.python: {module} has no callable {name!r}")
    return fn


def _driver() -> Callable[..., Tuple[Optional[str], Optional[str]]]:
    """Runs one case of a test whose controller is a Python callable (called by the core)."""
    from . import Sim

    loaded: Dict[Tuple[str, str], Callable[..., Any]] = {}

    def drive(scene: Optional[str], sets: List[str], seed: int, out: str, python: str,
              test_dir: str) -> Tuple[Optional[str], Optional[str]]:
        try:
            key = (python, test_dir)
            if key not in loaded:
                loaded[key] = _load_callable(python, test_dir)
            sim = Sim(scene, seed=seed, out=out, sets=sets)
        except BoomlabError as e:
            return None, str(e)
        try:
            per_tick = loaded[key](sim)
            if per_tick is not None:
                if not callable(per_tick):
                    return None, f"{python} returned {type(per_tick).__name__}, not a controller (observation -> commands) or None"
                sim.run(per_tick)
            if not sim.done:
                left = f"{python} left the run at tick {sim.tick} of {sim.ticks}"
                sim.close()
                return (None if sim.summary is None else json.dumps(sim.summary)), left
        except Exception as e:  # the user's controller failed: the run fails, named
            sim.close()
            return (None if sim.summary is None else json.dumps(sim.summary)), f"{python} raised {type(e).__name__}: {e}"
        sim.close()
        s = sim.summary
        return (None if s is None else json.dumps(s)), sim.error

    return drive


def run_test(path: PathLike, *, out: Optional[PathLike] = None, jobs: Optional[int] = None,
             seeds: Optional[int] = None, update_baselines: bool = False) -> TestReport:
    """Runs a test file as ``boomlab test`` does (its runs in ``out/<test name>/``, default
    ``test-runs``; ``jobs`` worker threads, default every core; ``seeds`` instead of the
    file's), a ``controller = { python = "module:function" }`` here, and judges it."""
    r = json.loads(_core.run_test(os.fspath(path), os.fspath(out if out is not None else "test-runs"),
                                  int(jobs or os.cpu_count() or 1), None if seeds is None else int(seeds),
                                  bool(update_baselines), _driver()))
    return TestReport(r["name"], r["file"], r["passed"], r["skipped"], [Verdict._of(v) for v in r["verdicts"]],
                      r["runs"], r["reproduce"], r["recordings"])


def find_tests(*paths: PathLike) -> List[str]:
    """The test files under the paths (folders searched for ``.toml`` files with a ``[test]``
    table), sorted, as ``boomlab test`` finds them."""
    found = set()
    for p in paths:
        p = os.fspath(p)
        if os.path.isdir(p):
            for d, _, files in os.walk(p):
                found.update(os.path.join(d, f) for f in files if _core.is_test_file(os.path.join(d, f)))
        elif os.path.exists(p):
            found.add(p)
        else:
            raise BoomlabError(f"{p}: no such file or folder")
    return sorted(found)
