"""boomlab.gym.PathTracking: a Gymnasium environment whose reward is −e_c."""

import subprocess
import sys

import numpy as np
import pytest

from boomlab.gym import PathTracking
from conftest import short


def test_passes_gymnasiums_environment_checker():
    """Rule: Gymnasium's own checker accepts the environment (spaces, seeding, determinism,
    the reset/step API)."""
    env_checker = pytest.importorskip("gymnasium.utils.env_checker")
    env = PathTracking(overrides=short(2.5))
    env_checker.check_env(env, skip_render_check=True)


def test_the_reward_is_minus_e_c_and_the_episode_truncates_at_the_duration():
    """Rule: reward = −e_c of the tick reached (m); the first action comes after the sensors'
    calibration; the episode is truncated at the scene's duration, not terminated."""
    env = PathTracking(overrides=short(2.0))
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs)
    assert info["t"] >= env.sim.engage_s
    steps, done = 0, False
    while not done:
        obs, r, terminated, truncated, info = env.step(np.zeros(2))
        assert r == -info["e_c"] and r <= 0.0
        assert not terminated
        done = truncated
        steps += 1
    assert steps == round((2.0 - env.sim.engage_s) * 500)


def test_same_seed_same_episode():
    """Rule: reset(seed=s) reproduces the episode bit for bit."""
    env = PathTracking(overrides=short(1.5))
    def episode(seed):
        o, _ = env.reset(seed=seed)
        out = [o]
        for k in range(200):
            o, *_ = env.step(np.array([0.2 * np.sin(k / 20), 0.1]))
            out.append(o)
        return np.array(out)
    assert episode(5).tobytes() == episode(5).tobytes()
    assert episode(5).tobytes() != episode(6).tobytes()


def test_a_blowup_terminates_with_the_error_in_info():
    """Rule: a simulation that leaves the physical region terminates the episode with
    blowup_reward and the error's message."""
    env = PathTracking(overrides=short(2.0))
    env.reset(seed=1)
    _, r, terminated, truncated, info = env.step(np.array([np.nan, 0.0]))
    assert terminated and not truncated and r == env.blowup_reward
    assert "not finite" in info["error"]


def test_the_package_and_the_environment_import_without_gymnasium():
    """Rule: no Gymnasium dependency is needed to import boomlab or boomlab.gym."""
    code = (
        "import sys; sys.modules['gymnasium'] = None\n"
        "import boomlab, boomlab.gym\n"
        "env = boomlab.gym.PathTracking(overrides={'duration_s': 1.2, 'path.segment_s': 0.05})\n"
        "o, _ = env.reset(seed=1)\n"
        "o, r, term, trunc, info = env.step(env.action_space.sample())\n"
        "assert env.observation_space.shape == o.shape and r <= 0\n"
        "print('ok')\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr


def test_a_refused_action_raises_instead_of_ending_the_episode():
    """Rule: an action of the wrong size is refused without a step, not reported as a blow-up."""
    import boomlab

    env = PathTracking(overrides=short(2.0))
    env.reset(seed=1)
    with pytest.raises(boomlab.BoomlabError, match="valve inputs"):
        env.step(np.zeros(3))
    _, _, terminated, _, _ = env.step(np.zeros(2))
    assert not terminated
