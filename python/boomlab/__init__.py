"""boomlab from Python: the simulated hydraulic manipulator stepped by your own controller.

    import boomlab, numpy as np
    sim = boomlab.Sim.from_scene("hiab_path_p_encoder.toml", out="runs/mine")
    kp = sim.control.kp                      # the scene's gains, per joint
    obs = sim.observation()
    while not sim.done:
        u = np.zeros(2) if obs.t < sim.engage_s else np.clip(kp * (obs.reference.q - obs.feedback.q), -1, 1)
        obs = sim.step(u)

The observation holds what a real controller has (``sensors``, the built-in ``estimates``,
the ``feedback`` the built-in controllers receive, the ``reference``) and, apart,
``truth`` for scoring. ``out=DIR`` writes ``telemetry.csv``, ``sensors.csv``,
``summary.json`` (and with ``record=True`` the Rerun recording) as ``boomlab run`` does.
Errors are :class:`BoomlabError` with boomlab's one-line message.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import BoomlabError

__all__ = [
    "BoomlabError",
    "Sim",
    "Observation",
    "Joints",
    "Reference",
    "Sensors",
    "Truth",
    "Control",
    "Gains",
    "Estimator",
    "FeedbackFilter",
    "JointController",
]
__version__ = _core.__version__

AXES = ("ax", "ay", "az", "gx")
# The observation's element type (a dtype object, not a string to parse on every step).
_F64 = np.dtype("<f8")


class Joints(NamedTuple):
    """A per-joint state: angle (rad, or m for a prismatic joint), rate and acceleration."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


class Reference(NamedTuple):
    """The path's references: per joint (inverse kinematics; the initial pose held without a
    path) and the tip's (x, y) in the boom plane (m)."""

    q: np.ndarray
    tip: np.ndarray


@dataclass(frozen=True)
class Sensors:
    """What the sensors read this tick: ``chips`` (one row per chip, columns ax, ay, az in
    m/s² and gx in rad/s, 0 where a chip lacks the axis), ``encoders`` per joint (rad or m),
    ``positions`` by name (linear position sensors, m), and every reading by name in
    ``values`` (``link1_p_ax``, ``lift_enc``, …)."""

    chips: np.ndarray
    encoders: np.ndarray
    positions: Dict[str, float]
    values: Dict[str, float]


@dataclass(frozen=True)
class Truth:
    """The ground truth, for scoring only: every coordinate's q, qd, qdd (machine joints
    first, then compliant joints), the tip (x, y) in the boom plane (m), e_c (m, path runs;
    else nan) and per cylinder (by joint) spool, pa, pb (Pa), cyl_len (m), cyl_vel (m/s),
    cyl_force (N)."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tip: np.ndarray
    e_c: float
    cylinders: Dict[str, Dict[str, float]]


class _Layout:
    """The flat observation vector's layout, with the index arrays the views use."""

    def __init__(self, core: "_core.Sim") -> None:
        names, groups = core.layout()
        self.names: Tuple[str, ...] = tuple(names)
        self.index: Dict[str, int] = {n: i for i, n in enumerate(names)}
        self.groups: Dict[str, Tuple[int, int]] = {g: (a, a + n) for g, a, n in groups}
        self.joints: Tuple[str, ...] = tuple(core.joint_names)
        self.estimators: Tuple[str, ...] = tuple(core.estimator_names)
        nj = len(self.joints)
        a, _ = self.groups["reference"]
        self.ref_q = slice(a, a + nj)
        self.ref_tip = slice(a + nj, a + nj + 2)
        a, b = self.groups["feedback"]
        self.fb = slice(a, b)
        a, _ = self.groups["estimates"]
        self.est = {e: slice(a + 3 * nj * k, a + 3 * nj * (k + 1)) for k, e in enumerate(self.estimators)}
        chips = core.chips()
        self.chip_names = tuple(c for c, _ in chips)
        idx = np.zeros((len(chips), 4), dtype=np.intp)
        mask = np.zeros((len(chips), 4), dtype=bool)
        for k, (chip, axes) in enumerate(chips):
            for axis in axes:
                idx[k, AXES.index(axis)] = self.index[f"{chip}_{axis}"]
                mask[k, AXES.index(axis)] = True
        self.chip_idx, self.chip_mask = idx, mask
        self.enc = np.array([self.index[f"{j}_enc"] for j in self.joints if f"{j}_enc" in self.index], dtype=np.intp)
        s, e = self.groups["sensors"]
        self.sensor_names = self.names[s:e]
        self.positions = [n for n in self.sensor_names if n.endswith("_wire") or n.endswith("_position")]
        a, b = self.groups["truth"]
        truth = self.names[a:b]
        ncoord = sum(1 for n in truth if n.endswith("_qdd"))
        self.truth_coords = slice(a, a + 3 * ncoord)
        self.tip = slice(self.index["tip_x"], self.index["tip_x"] + 2)
        self.e_c = self.index.get("e_c")
        suffixes = ("spool", "pa", "pb", "cyl_len", "cyl_vel", "cyl_force")
        self.cylinders = {
            j: {s: self.index[f"{j}_{s}"] for s in suffixes} for j in self.joints if f"{j}_spool" in self.index
        }


class Observation:
    """One tick's observation. ``values`` is the flat vector (read-only, in ``names`` order,
    the lockstep socket's observation frame); the groups are views of it."""

    __slots__ = ("values", "tick", "_l")

    def __init__(self, values: np.ndarray, tick: int, layout: _Layout) -> None:
        self.values = values
        self.tick = tick
        self._l = layout

    @property
    def t(self) -> float:
        """The tick's time (s)."""
        return float(self.values[0])

    @property
    def names(self) -> Tuple[str, ...]:
        return self._l.names

    def __getitem__(self, name: str) -> float:
        """A value by its name (``lift_q_fb``, ``link1_p_gx``, ``e_c``, …)."""
        try:
            return float(self.values[self._l.index[name]])
        except KeyError:
            raise KeyError(f"the observation has no value {name!r} (see Observation.names)") from None

    def as_dict(self) -> Dict[str, float]:
        return dict(zip(self._l.names, self.values.tolist()))

    @property
    def reference(self) -> Reference:
        return Reference(self.values[self._l.ref_q], self.values[self._l.ref_tip])

    @property
    def feedback(self) -> Joints:
        """What the built-in controllers receive: the ``estimation.feedback`` estimate with the
        GMA filter and dead zone on its acceleration."""
        v = self.values[self._l.fb]
        return Joints(v[0::3], v[1::3], v[2::3])

    @property
    def estimates(self) -> Dict[str, Joints]:
        """Each built-in estimator's raw estimate, by name."""
        out = {}
        for e, s in self._l.est.items():
            v = self.values[s]
            out[e] = Joints(v[0::3], v[1::3], v[2::3])
        return out

    @property
    def sensors(self) -> Sensors:
        l, v = self._l, self.values
        chips = np.where(l.chip_mask, v[l.chip_idx], 0.0)
        s, e = l.groups["sensors"]
        return Sensors(
            chips=chips,
            encoders=v[l.enc],
            positions={n: float(v[l.index[n]]) for n in l.positions},
            values=dict(zip(l.sensor_names, v[s:e].tolist())),
        )

    @property
    def truth(self) -> Truth:
        l, v = self._l, self.values
        c = v[l.truth_coords]
        return Truth(
            q=c[0::3],
            qd=c[1::3],
            qdd=c[2::3],
            tip=v[l.tip],
            e_c=float(v[l.e_c]) if l.e_c is not None else math.nan,
            cylinders={j: {s: float(v[i]) for s, i in m.items()} for j, m in l.cylinders.items()},
        )

    def __repr__(self) -> str:
        return f"Observation(tick={self.tick}, t={self.t:.4f} s, {len(self.values)} values)"


@dataclass(frozen=True)
class Gains:
    kp: float
    kv: float
    ka: float
    ki: float
    kd: float


@dataclass(frozen=True)
class Control:
    """The scene's built-in joint controllers: their kind (``p``, ``sfc``, ``pid``), the gains
    per joint by name, and the same gains as arrays in joint order."""

    kind: str
    gains: Dict[str, Gains]
    kp: np.ndarray
    kv: np.ndarray
    ka: np.ndarray
    ki: np.ndarray
    kd: np.ndarray


def _toml_value(v: Any) -> str:
    """A Python value as the TOML value of a ``--set`` line."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise BoomlabError(f"overrides: {type(v).__name__} {v!r} is not a TOML value (bool, number, string, list)")


def _scene_arg(scene: Union[None, str, "os.PathLike[str]"]) -> Tuple[Optional[str], bool]:
    if scene is None:
        return None, False
    if isinstance(scene, os.PathLike):
        return os.fspath(scene), False
    if not isinstance(scene, str):
        raise BoomlabError(f"scene: expected a path, TOML text or None, got {type(scene).__name__}")
    # TOML text has a line break or a key; a file name has neither.
    is_text = "\n" in scene or ("=" in scene and not os.path.exists(scene))
    return scene, is_text


class Sim:
    """A boomlab simulation stepped at its control rate.

    ``scene``: a scene file, TOML text, a shipped scene's file name (``"hiab_path_p_encoder.toml"``)
    or None for the default scene. ``overrides``: ``{"hydraulics.supply_pressure_pa": 15e6}``, as
    ``--set`` takes them. ``out``: a folder for ``telemetry.csv``, ``sensors.csv`` and
    ``summary.json``; ``record``: also ``recording.rrd`` there. ``controller``:
    ``"external"`` (default: the valves follow ``step``'s commands; the scene's ``[control]``
    only supplies :attr:`control`) or ``"builtin"`` (the scene's own controller runs, and
    ``step``'s commands drive only the valves it leaves alone). ``sets``: overrides as
    ``--set`` lines (``"hydraulics.supply_pressure_pa=15e6"``), applied before ``overrides``.
    """

    def __init__(
        self,
        scene: Union[None, str, "os.PathLike[str]"] = None,
        *,
        seed: Optional[int] = None,
        overrides: Optional[Mapping[str, Any]] = None,
        out: Union[None, str, "os.PathLike[str]"] = None,
        record: bool = False,
        controller: str = "external",
        sets: Sequence[str] = (),
    ) -> None:
        text, is_text = _scene_arg(scene)
        if isinstance(sets, str):
            raise BoomlabError(f"sets: expected a list of KEY=VALUE lines, got the string {sets!r} (write [{sets!r}])")
        sets = [str(s) for s in sets] + [f"{k}={_toml_value(v)}" for k, v in (overrides or {}).items()]
        if seed is not None and (not isinstance(seed, (int, np.integer)) or seed < 0 or seed >= 2**63):
            raise BoomlabError(f"seed: expected an integer in 0 … 2^63 − 1, got {seed!r}")
        self._core = _core.Sim(
            text,
            is_text,
            sets,
            None if seed is None else int(seed),
            None if out is None else os.fspath(out),
            bool(record),
            controller,
        )
        self._layout = _Layout(self._core)
        self._n = len(self._core.command_names)
        self._out = None if out is None else os.fspath(out)

    @classmethod
    def from_scene(
        cls,
        path_or_toml: Union[None, str, "os.PathLike[str]"] = None,
        *,
        seed: Optional[int] = None,
        overrides: Optional[Mapping[str, Any]] = None,
        out: Union[None, str, "os.PathLike[str]"] = None,
        record: bool = False,
        controller: str = "external",
    ) -> "Sim":
        """The same as ``Sim(...)``."""
        return cls(path_or_toml, seed=seed, overrides=overrides, out=out, record=record, controller=controller)

    # The episode.

    def observation(self) -> Observation:
        """The current tick's observation (before its command)."""
        return Observation(np.frombuffer(self._core.observation(), _F64), self._core.tick, self._layout)

    def step(self, u: Union[Sequence[float], np.ndarray]) -> Observation:
        """Holds ``u`` (one command per valve, ±1, in :attr:`command_names` order) over one
        control tick and returns the next tick's observation."""
        if isinstance(u, np.ndarray):
            u = u.tolist()
        return Observation(np.frombuffer(self._core.step(u), _F64), self._core.tick, self._layout)

    def reset(self, seed: Optional[int] = None) -> Observation:
        """Back to the initial state, with another seed if given; the outputs (if any) are
        finished for the old episode and written again for the new one."""
        self._core.reset(None if seed is None else int(seed))
        return self.observation()

    def run(self, controller: Callable[[Observation], Any]) -> Optional[Dict[str, Any]]:
        """Runs the episode to its end with ``controller(observation) -> u``; returns the
        summary (with ``out``)."""
        obs = self.observation()
        while not self.done:
            obs = self.step(controller(obs))
        return self.summary

    def close(self) -> None:
        """Ends the episode here: its outputs are finished (status "ok" up to now)."""
        self._core.close()

    def __enter__(self) -> "Sim":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    # What the episode is.

    @property
    def out(self) -> Optional[str]:
        """The folder the outputs go to (None without ``out``)."""
        return self._out

    @property
    def time(self) -> float:
        """Simulated time at the current tick (s)."""
        return self._core.time

    @property
    def tick(self) -> int:
        return self._core.tick

    @property
    def ticks(self) -> int:
        """The ticks in the scene's duration."""
        return self._core.ticks

    @property
    def done(self) -> bool:
        """The scene's duration is reached, or a step failed."""
        return self._core.done

    @property
    def error(self) -> Optional[str]:
        """The error that ended the episode, if one did."""
        return self._core.error

    @property
    def dt(self) -> float:
        return 1.0 / self._core.control_hz

    @property
    def control_hz(self) -> float:
        return self._core.control_hz

    @property
    def duration_s(self) -> float:
        return self._core.duration_s

    @property
    def engage_s(self) -> float:
        """When the sensors' standstill calibration ends (``estimation.bias_calibration_s``):
        the built-in controllers keep the valves closed until then, so that the gyro biases
        are measured at rest; a controller of your own should too."""
        return self._core.engage_s

    @property
    def scene_name(self) -> str:
        return self._core.scene_name

    @property
    def seed(self) -> int:
        return self._core.seed

    @property
    def has_path(self) -> bool:
        return self._core.has_path

    @property
    def command_names(self) -> List[str]:
        """The valve commands in ``step``'s order (``lift_u``, ``tilt_u``, as telemetry
        names them)."""
        return list(self._core.command_names)

    @property
    def joint_names(self) -> List[str]:
        return list(self._layout.joints)

    @property
    def estimator_names(self) -> List[str]:
        return list(self._layout.estimators)

    @property
    def feedback_name(self) -> str:
        """The estimator fed back (``estimation.feedback``)."""
        return self._core.feedback_name

    @property
    def observation_names(self) -> Tuple[str, ...]:
        return self._layout.names

    @property
    def control(self) -> Optional[Control]:
        """The scene's built-in joint controllers and their gains (None without ``[control]``)."""
        c = self._core.control()
        if c is None:
            return None
        kind, gains = c
        g = {j: Gains(*v) for j, v in gains}
        arr = np.array([v for _, v in gains], dtype=float).reshape(-1, 5)
        return Control(kind, g, arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].copy(), arr[:, 3].copy(), arr[:, 4].copy())

    @property
    def summary(self) -> Optional[Dict[str, Any]]:
        """The finished episode's ``summary.json`` (None before its end, or without ``out``)."""
        s = self._core.summary_json()
        return None if s is None else json.loads(s)

    @property
    def output_errors(self) -> List[str]:
        """Output files or the recording that could not be written, and the error that ended
        the episode."""
        return list(self._core.output_errors())

    def __repr__(self) -> str:
        return f"boomlab.Sim({self.scene_name!r}, seed={self.seed}, t={self.time:.4f} s, tick {self.tick}/{self.ticks})"


class Estimator:
    """One of boomlab's built-in estimators (``mems``, ``mems_kf``, ``encoder``, ``truth``),
    built as ``sim`` builds its own and fed by you: swap the controller or the filter and keep
    the estimator, or the reverse. ``update(obs)`` takes an observation's sensors."""

    def __init__(self, sim: Sim, name: str) -> None:
        self._core = _core.Estimator(sim._core, name)
        self.name = name

    def update(self, obs: Observation) -> Joints:
        """One tick from the observation's sensor readings (and, for ``truth``, its truth)."""
        s, t = obs.sensors, obs.truth
        n = len(obs._l.joints)
        return self.update_raw(obs.t, s.chips, s.encoders, t.q[:n], t.qd[:n], t.qdd[:n])

    def update_raw(self, t: float, chips: np.ndarray, encoders: Sequence[float], q_true: Sequence[float],
                   qd_true: Sequence[float], qdd_true: Sequence[float]) -> Joints:
        """One tick from raw readings: ``chips`` (n_chips × [ax, ay, az, gx]), ``encoders`` per
        joint, the true q, qd, qdd per joint (read by ``truth`` only)."""
        q, qd, qdd = self._core.update(
            float(t), np.asarray(chips, dtype=float).tolist(), list(map(float, encoders)),
            list(map(float, q_true)), list(map(float, qd_true)), list(map(float, qdd_true)),
        )
        return Joints(np.array(q), np.array(qd), np.array(qdd))


class FeedbackFilter:
    """The paper's GMA filter (eq. 19) and dead zone on the acceleration, as the simulation
    applies them to the fed-back estimate."""

    def __init__(self, sim: Sim) -> None:
        self._core = _core.FeedbackFilter(sim._core)

    def apply(self, est: Joints) -> Joints:
        q, qd, qdd = self._core.apply(list(map(float, est.q)), list(map(float, est.qd)), list(map(float, est.qdd)))
        return Joints(np.array(q), np.array(qd), np.array(qdd))


class JointController:
    """The scene's built-in joint controllers (``[control]``: P, SFC or PID, its gains, valve
    signs and computation delay), fed by you."""

    def __init__(self, sim: Sim) -> None:
        self._core = _core.JointController(sim._core)

    def update(self, q_ref: Sequence[float], fb: Joints) -> np.ndarray:
        """The valve command per joint from the references and a fed-back estimate."""
        return np.array(self._core.update(
            list(map(float, q_ref)), list(map(float, fb.q)), list(map(float, fb.qd)), list(map(float, fb.qdd))
        ))
