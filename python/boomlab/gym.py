"""A Gymnasium-style environment: track the scene's Cartesian path with the valves.

``PathTracking`` is a :class:`gymnasium.Env` where Gymnasium is installed, and a plain class
with the same ``reset``/``step`` and spaces where it is not (importing ``boomlab`` never needs
Gymnasium).

* **Action**: one valve command per cylinder in [−1, 1] (``Sim.command_names`` order), held
  over one control tick (2 ms on the HIAB scenes).
* **Observation** (float64, in this order, per joint in joint order): the joint references
  ``q_ref``, the fed-back estimate ``q_fb``, ``qd_fb``, ``qdd_fb`` (what the built-in
  controllers receive: ``estimation.feedback`` with the GMA filter and dead zone), the joint
  error ``q_ref − q_fb``, then the tip's reference (x, y) (m). Only what a controller on the
  machine has; the truth is in ``info``.
* **Reward**: ``−e_c`` of the tick reached (m): the paper's tracking error eq. (22), the
  distance of the true tip from its reference. The return of an episode is thus
  −Σ e_c, i.e. −(mean e_c) × ticks.
* **Episode**: ``reset`` runs the sensors' standstill calibration with the valves closed (to
  ``Sim.engage_s``), so the first action acts on a calibrated machine; the episode is
  *truncated* at the scene's duration and *terminated* if the simulation leaves the physical
  region (a blow-up: then the reward is ``blowup_reward`` and ``info["error"]`` says why).
* **Seeds**: ``reset(seed=s)`` runs the scene with seed ``s`` (every noise stream); a reset
  without a seed draws the next seed from the environment's generator.
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Tuple, Union

import numpy as np

from . import BoomlabError, Observation, Sim

try:  # Gymnasium is optional.
    import gymnasium as _gym
    from gymnasium import spaces as _spaces

    _Base: Any = _gym.Env
except ImportError:  # pragma: no cover - exercised where Gymnasium is absent
    _gym = None
    _spaces = None
    _Base = object


class _Box:
    """A stand-in for ``gymnasium.spaces.Box`` where Gymnasium is absent."""

    def __init__(self, low: np.ndarray, high: np.ndarray, dtype: Any = np.float64) -> None:
        self.low = np.asarray(low, dtype=dtype)
        self.high = np.asarray(high, dtype=dtype)
        self.shape = self.low.shape
        self.dtype = np.dtype(dtype)
        self._rng = np.random.default_rng()

    def seed(self, seed: Optional[int] = None) -> None:
        self._rng = np.random.default_rng(seed)

    def sample(self) -> np.ndarray:
        lo = np.where(np.isfinite(self.low), self.low, -1.0)
        hi = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(lo, hi).astype(self.dtype)

    def contains(self, x: Any) -> bool:
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))


def _box(low: np.ndarray, high: np.ndarray) -> Any:
    if _spaces is not None:
        return _spaces.Box(low=low, high=high, dtype=np.float64)
    return _Box(low, high)


class PathTracking(_Base):  # type: ignore[misc]
    """Track the scene's path (default: the HIAB paper's rectangle, MEMS feedback)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scene: Union[None, str] = None,
        *,
        overrides: Optional[Mapping[str, Any]] = None,
        out: Optional[str] = None,
        record: bool = False,
        blowup_reward: float = -10.0,
        render_mode: Optional[str] = None,
    ) -> None:
        self.sim = Sim(scene, overrides=overrides, out=out, record=record)
        if not self.sim.has_path:
            raise BoomlabError(f"PathTracking: the scene `{self.sim.scene_name}` has no [path] to track")
        self.render_mode = render_mode
        self.blowup_reward = float(blowup_reward)
        n = len(self.sim.joint_names)
        self._nj = n
        self.action_space = _box(-np.ones(len(self.sim.command_names)), np.ones(len(self.sim.command_names)))
        dim = 5 * n + 2
        self.observation_space = _box(np.full(dim, -np.inf), np.full(dim, np.inf))
        self._seeds = np.random.default_rng()
        self._obs: Optional[Observation] = None

    def _vector(self, obs: Observation) -> np.ndarray:
        r, f = obs.reference, obs.feedback
        return np.concatenate([r.q, f.q, f.qd, f.qdd, r.q - f.q, r.tip]).astype(np.float64)

    def _info(self, obs: Observation) -> Dict[str, Any]:
        t = obs.truth
        return {"t": obs.t, "e_c": t.e_c, "q_true": t.q[: self._nj].copy(), "tip_true": t.tip.copy()}

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        if _gym is not None:
            super().reset(seed=seed)
        if seed is not None:
            self._seeds = np.random.default_rng(seed)
            sim_seed = int(seed)
        else:
            sim_seed = int(self._seeds.integers(0, 2**63 - 1))
        obs = self.sim.reset(seed=sim_seed)
        zeros = [0.0] * len(self.sim.command_names)
        while obs.t < self.sim.engage_s and not self.sim.done:
            obs = self.sim.step(zeros)
        self._obs = obs
        return self._vector(obs), self._info(obs)

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        if self._obs is None:
            raise BoomlabError("PathTracking: call reset() before step()")
        u = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
        try:
            obs = self.sim.step(u)
        except BoomlabError as e:
            if self.sim.error is None:  # refused without a step (a wrong action): not a blow-up
                raise
            info = self._info(self._obs)
            info["error"] = str(e)
            return self._vector(self._obs), self.blowup_reward, True, False, info
        self._obs = obs
        reward = -float(obs.truth.e_c)
        truncated = self.sim.done
        return self._vector(obs), reward, False, truncated, self._info(obs)

    def close(self) -> None:
        self.sim.close()
