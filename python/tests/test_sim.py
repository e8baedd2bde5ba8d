"""The Python package against `boomlab run`: the same scene and seed give the same bytes."""

import json
import math
import subprocess

import numpy as np
import pytest

import boomlab
from conftest import short
from p_controller import p_controller
from sfc_controller import sfc_controller


def same_file(a, b, name):
    return (a / name).read_bytes() == (b / name).read_bytes()


def test_python_sfc_reproduces_the_default_run_byte_for_byte(builtin_run, repo, tmp_path):
    """Rule: the paper's SFC written in Python, through the package, gives the default scene's
    telemetry.csv and sensors.csv byte for byte (same seed)."""
    ref = builtin_run("hiab_path_sfc_mems.toml")
    sim = boomlab.Sim.from_scene(repo / "scenes" / "hiab_path_sfc_mems.toml", out=tmp_path)
    summary = sim.run(sfc_controller(sim))
    assert summary["status"] == "ok"
    assert summary["control_ticks"] == 8000
    assert same_file(ref, tmp_path, "telemetry.csv")
    assert same_file(ref, tmp_path, "sensors.csv")
    built = json.loads((ref / "summary.json").read_text())
    for k in ("e_c_max_m", "e_c_rms_m", "stable", "physics_steps", "joints"):
        assert summary[k] == built[k], k


def test_python_p_reproduces_the_p_encoder_run_byte_for_byte(builtin_run, repo, tmp_path):
    """Rule: the paper's P controller in Python gives hiab_path_p_encoder's telemetry.csv byte
    for byte."""
    ref = builtin_run("hiab_path_p_encoder.toml")
    sim = boomlab.Sim.from_scene(repo / "scenes" / "hiab_path_p_encoder.toml", out=tmp_path)
    sim.run(p_controller(sim))
    assert same_file(ref, tmp_path, "telemetry.csv")


def test_the_builtin_controller_through_the_package_writes_as_boomlab_run(builtin_run, repo, tmp_path):
    """Rule: with controller="builtin" the package's outputs are `boomlab run`'s: once the
    scene's controller engages, it overrides the commands given."""
    ref = builtin_run("hiab_path_sfc_mems.toml", "duration_s=4", "path.start_s=1.0", "path.segment_s=0.75")
    sim = boomlab.Sim(repo / "scenes" / "hiab_path_sfc_mems.toml", overrides=short(4.0),
                      out=tmp_path, controller="builtin")
    while not sim.done:
        sim.step([0.0, 0.0] if sim.time < sim.engage_s else [0.7, -0.7])
    assert same_file(ref, tmp_path, "telemetry.csv")


def run_ticks(sim, n):
    law = p_controller(sim)
    obs = sim.observation()
    values = [obs.values.copy()]
    for _ in range(n):
        obs = sim.step(law(obs))
        values.append(obs.values.copy())
    return np.array(values)


def test_reset_gives_identical_episodes_for_the_same_seed():
    """Rule: reset() restarts the same episode bit for bit; another seed changes only the noise
    (the MEMS readings), and going back to the first seed gives the first episode again."""
    sim = boomlab.Sim("hiab_path_p_encoder.toml")
    a = run_ticks(sim, 1500)
    sim.reset()
    b = run_ticks(sim, 1500)
    assert a.tobytes() == b.tobytes()
    sim.reset(seed=7)
    c = run_ticks(sim, 1500)
    chips = [i for i, n in enumerate(sim.observation_names) if n.startswith("link1_p_")]
    assert not np.array_equal(a[:, chips], c[:, chips])
    sim.reset(seed=1)
    d = run_ticks(sim, 1500)
    assert a.tobytes() == d.tobytes()


def cli_error(boomlab_bin, repo, *args):
    p = subprocess.run([str(boomlab_bin), "run", "--no-record", *args], capture_output=True, text=True, cwd=repo)
    assert p.returncode == 2, p.stderr
    line = p.stderr.strip()
    assert line.startswith("error: ")
    return line[len("error: "):]


def test_bad_scenes_raise_with_the_commands_message(boomlab_bin, repo, tmp_path):
    """Rule: a bad scene or value raises BoomlabError with the same one-line message the
    command line gives."""
    with pytest.raises(boomlab.BoomlabError) as e:
        boomlab.Sim(overrides={"hydraulics.supply_pressure_pa": -1.0})
    assert str(e.value) == cli_error(boomlab_bin, repo, "--set", "hydraulics.supply_pressure_pa=-1.0")
    with pytest.raises(boomlab.BoomlabError) as e:
        boomlab.Sim(overrides={"control.no_such_key": 1})
    assert str(e.value) == cli_error(boomlab_bin, repo, "--set", "control.no_such_key=1")
    missing = tmp_path / "missing.toml"
    with pytest.raises(boomlab.BoomlabError) as e:
        boomlab.Sim(missing)
    assert str(e.value) == cli_error(boomlab_bin, repo, str(missing))
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = 1\nduration_s = [\n")
    with pytest.raises(boomlab.BoomlabError) as e:
        boomlab.Sim(bad)
    assert str(e.value) == cli_error(boomlab_bin, repo, str(bad))
    assert "\n" not in str(e.value)
    with pytest.raises(boomlab.BoomlabError, match="duration_s"):
        boomlab.Sim('seed = 1\nduration_s = "long"\n')
    with pytest.raises(boomlab.BoomlabError, match="seed"):
        boomlab.Sim(seed=-1)
    with pytest.raises(boomlab.BoomlabError, match="neither"):
        boomlab.Sim(controller="mine")


def test_bad_steps_raise_and_end_the_episode_with_valid_outputs(tmp_path):
    """Rule: a wrong command count is refused without a step; a non-finite command ends the
    episode with an error naming the time and the valve, the outputs written up to there."""
    sim = boomlab.Sim(overrides=short(1.0), out=tmp_path)
    with pytest.raises(boomlab.BoomlabError, match="3 valve inputs for 2 actuators"):
        sim.step([0.0, 0.0, 0.0])
    with pytest.raises(TypeError):
        sim.step(["open", "shut"])
    for _ in range(10):
        sim.step([0.0, 0.0])
    with pytest.raises(boomlab.BoomlabError, match=r"t = 0\.0200 s: .*actuator `lift` is not finite"):
        sim.step([math.nan, 0.0])
    assert sim.done
    with pytest.raises(boomlab.BoomlabError, match="ended with an error"):
        sim.step([0.0, 0.0])
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["status"] == "error" and s["control_ticks"] == 10
    assert len((tmp_path / "telemetry.csv").read_text().splitlines()) == 11
    # reset starts a fresh episode after the error.
    sim.reset()
    assert not sim.done and sim.tick == 0


def test_an_episode_ends_at_the_scene_duration(tmp_path):
    """Rule: the episode has duration × control rate ticks, then refuses to step."""
    sim = boomlab.Sim(overrides=short(0.1), out=tmp_path)
    n = 0
    while not sim.done:
        sim.step(np.zeros(2))
        n += 1
    assert n == sim.ticks == 50
    assert sim.summary["status"] == "ok"
    with pytest.raises(boomlab.BoomlabError, match="the episode is over"):
        sim.step([0.0, 0.0])


def test_the_observation_separates_the_truth_and_names_every_value():
    """Rule: the observation's groups are views of one vector whose names are the telemetry's;
    the truth is its own group."""
    sim = boomlab.Sim()
    obs = sim.step([0.0, 0.0])
    assert obs.t == pytest.approx(0.002)
    assert obs["lift_q_fb"] == obs.feedback.q[0]
    assert obs["tilt_q_ref"] == obs.reference.q[1]
    assert obs["link1_p_gx"] == obs.sensors.chips[0, 3]
    assert obs["lift_enc"] == obs.sensors.encoders[0]
    assert obs.truth.q[0] == obs["lift_q"]
    assert set(obs.estimates) == set(sim.estimator_names) and "mems" in obs.estimates
    assert obs.truth.e_c >= 0.0
    names = sim.observation_names
    truth = names[names.index("lift_q"):]
    assert "lift_q_fb" not in truth and "e_c" in truth
    with pytest.raises(KeyError, match="no value"):
        obs["lift_angle"]


def test_the_builtin_stages_as_objects_reproduce_the_simulations_own(repo):
    """Rule: an Estimator fed with the observation's sensor readings gives the simulation's own
    estimate bit for bit; the FeedbackFilter on the fed-back estimator gives obs.feedback; the
    JointController on obs.feedback gives the SFC law's command, saturated."""
    sim = boomlab.Sim(repo / "scenes" / "hiab_path_sfc_mems.toml", overrides=short(3.0))
    est = {n: boomlab.Estimator(sim, n) for n in sim.estimator_names}
    fb = boomlab.FeedbackFilter(sim)
    ctl = boomlab.JointController(sim)
    law = sfc_controller(sim)
    obs = sim.observation()
    while not sim.done:
        for name, e in est.items():
            mine, theirs = e.update(obs), obs.estimates[name]
            for a, b in ((mine.q, theirs.q), (mine.qd, theirs.qd), (mine.qdd, theirs.qdd)):
                assert a.tobytes() == b.tobytes(), (name, obs.t)
        filtered = fb.apply(obs.estimates[sim.feedback_name])
        assert filtered.qdd.tobytes() == obs.feedback.qdd.tobytes(), obs.t
        u = law(obs)
        if obs.t >= sim.engage_s:
            # (the built-in law saturates, the example leaves that to the valves)
            assert ctl.update(obs.reference.q, obs.feedback).tobytes() == np.clip(u, -1.0, 1.0).tobytes(), obs.t
        obs = sim.step(u)
    with pytest.raises(boomlab.BoomlabError, match="no estimator"):
        boomlab.Estimator(sim, "kalman")
    with pytest.raises(boomlab.BoomlabError, match="no joint controllers"):
        boomlab.JointController(boomlab.Sim("hiab_valve_steps.toml"))


def test_a_recording_is_written_as_boomlab_run_writes_it(tmp_path):
    """Rule: record=True writes recording.rrd beside the CSVs (rerun rrd verify checks it in
    .ci/run)."""
    sim = boomlab.Sim(overrides=short(2.0), out=tmp_path, record=True)
    sim.run(sfc_controller(sim))
    assert (tmp_path / "recording.rrd").stat().st_size > 10_000
    assert sim.output_errors == []


def test_close_ends_the_episode_and_a_dropped_sim_finishes_its_outputs(tmp_path):
    """Rule: close() ends the episode (a step then raises, done is true); a Sim dropped
    mid-episode still finishes its outputs (summary.json with the ticks run)."""
    sim = boomlab.Sim(overrides=short(1.0), out=tmp_path / "a")
    for _ in range(5):
        sim.step([0.0, 0.0])
    sim.close()
    assert sim.done
    with pytest.raises(boomlab.BoomlabError, match="closed"):
        sim.step([0.0, 0.0])
    assert json.loads((tmp_path / "a" / "summary.json").read_text())["control_ticks"] == 5
    sim = boomlab.Sim(overrides=short(1.0), out=tmp_path / "b")
    for _ in range(7):
        sim.step([0.0, 0.0])
    del sim
    import gc

    gc.collect()
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["control_ticks"] == 7
