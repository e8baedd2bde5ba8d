"""The FMI 2.0 co-simulation FMU (`boomlab fmu`), checked with FMPy: its description validates,
it simulates open loop, FMPy's FMU2Slave closes the P loop on it and reproduces `boomlab run`'s
telemetry byte for byte, instances are independent, errors and panics come back as fmi2Error
through the logger, and the library loads again after it is freed."""

import ctypes
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import boomlab
from conftest import REPO

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402

SCENE = REPO / "scenes" / "hiab_path_p_encoder.toml"
DT = 0.002


@pytest.fixture(scope="session")
def fmu(boomlab_bin, tmp_path_factory):
    """`boomlab fmu` of the P-encoder path scene, and it unpacked."""
    d = tmp_path_factory.mktemp("fmu")
    path = d / "hiab.fmu"
    p = subprocess.run([str(boomlab_bin), "fmu", str(SCENE), "--out", str(path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return path, pathlib.Path(extract(str(path), str(d / "unzipped")))


class Log:
    """A logger callback that keeps each message (formatted as FMI's printf-style format)."""

    def __init__(self):
        self.messages = []

        def log(env, name, status, category, message):
            self.messages.append((status, message.decode().replace("%%", "%")))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks.allocateMemory = fmpy.fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmpy.fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)


class Slave:
    """One instance through FMPy's step-by-step API."""

    def __init__(self, unzipped, name="boomlab", log=None, params=None):
        self.md = read_model_description(str(unzipped))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.valueReference for v in self.md.modelVariables if v.causality == "output"]
        self.names = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.log = log or Log()
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipped),
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate(callbacks=self.log.callbacks)
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        for k, v in (params or {}).items():
            if isinstance(v, str):
                self.s.setString([self.vr[k]], [v])
            elif isinstance(v, int):
                self.s.setInteger([self.vr[k]], [v])
            else:
                self.s.setReal([self.vr[k]], [float(v)])
        self.s.exitInitializationMode()
        self.t = 0.0

    def observe(self):
        return np.array(self.s.getReal(self.outputs))

    def step(self, u):
        self.s.setReal([self.vr["lift_u"], self.vr["tilt_u"]], list(map(float, u)))
        self.s.doStep(self.t, DT)
        self.t = round(self.t + DT, 9)

    def free(self):
        self.s.terminate()
        self.s.freeInstance()


def p_law(kp, engage_s, names):
    i = {n: k for k, n in enumerate(names)}

    def u(obs):
        if obs[i["t"]] < engage_s:  # the valves closed while the sensors calibrate
            return [0.0, 0.0]
        return [kp[0] * (obs[i["lift_q_ref"]] - obs[i["lift_q_fb"]]), kp[1] * (obs[i["tilt_q_ref"]] - obs[i["tilt_q_fb"]])]

    return u


def test_fmpy_validates_the_fmu(fmu):
    """FMI 2.0: FMPy's validation (the schema, names, start values, causality and variability,
    units, model structure) finds no problem; every observation value is an output with a unit."""
    path, unzipped = fmu
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "boomlab"
    assert (unzipped / "binaries" / "linux64" / "boomlab.so").exists()
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    names = boomlab.Sim(SCENE).observation_names
    assert [v.name for v in outputs] == list(names)
    assert all(v.unit for v in outputs)
    units = {v.name: v.unit for v in outputs}
    assert (units["lift_pa"], units["lift_cyl_force"], units["e_c"], units["lift_qd"]) == ("Pa", "N", "m", "rad/s")
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    assert inputs == ["lift_u", "tilt_u"]


def test_simulate_fmu_open_loop_is_the_package_with_closed_valves(fmu):
    """Open loop: fmpy.simulate_fmu with the valves closed gives, at every 2 ms, the package's
    observation of the same scene stepped with zero commands, to the bit; the closed valves hold
    the boom (drift below 1e-4 rad in 2 s)."""
    path, _ = fmu
    r = fmpy.simulate_fmu(str(path), stop_time=2.0, output_interval=DT, output=["lift_q", "tilt_q", "e_c", "lift_pa"])
    sim = boomlab.Sim(SCENE)
    rows = [sim.observation()]
    while sim.time < 2.0 - 1e-9:
        rows.append(sim.step([0.0, 0.0]))
    assert len(r) == len(rows) == 1001
    for name in ["lift_q", "tilt_q", "e_c", "lift_pa"]:
        np.testing.assert_array_equal(r[name], [o[name] for o in rows])
    assert abs(r["lift_q"][-1] - r["lift_q"][0]) < 1e-4 and abs(r["tilt_q"][-1] - r["tilt_q"][0]) < 1e-4


def test_fmu2slave_with_the_p_law_reproduces_boomlab_run(fmu, boomlab_bin, tmp_path):
    """Equivalence: FMPy's FMU2Slave stepping the scene's P law at 2 ms (doubles passed as they
    are) writes, through the `out` parameter, the telemetry.csv of `boomlab run` of the scene,
    byte for byte, over the whole 16 s."""
    _, unzipped = fmu
    ref = tmp_path / "run"
    subprocess.run([str(boomlab_bin), "run", str(SCENE), "--no-record", "--out", str(ref)], check=True, capture_output=True)
    pkg = boomlab.Sim(SCENE)
    s = Slave(unzipped, params={"out": str(tmp_path / "fmu")})
    law = p_law(pkg.control.kp, pkg.engage_s, s.names)
    obs = s.observe()
    for _ in range(int(round(16.0 / DT))):
        s.step(law(obs))
        obs = s.observe()
    s.free()
    assert (tmp_path / "fmu" / "telemetry.csv").read_bytes() == (ref / "telemetry.csv").read_bytes()


def test_two_instances_stepped_alternately_are_each_alone(fmu):
    """Independence: two instances of one library (seeds 1 and 7) stepped alternately give the
    same outputs, to the bit, as each stepped alone."""
    _, unzipped = fmu
    pkg = boomlab.Sim(SCENE)

    def run(slaves, n=600):
        law = p_law(pkg.control.kp, pkg.engage_s, slaves[0].names)
        out = [[] for _ in slaves]
        for _ in range(n):
            for k, s in enumerate(slaves):
                o = s.observe()
                out[k].append(o)
                s.step(law(o))
        return [np.array(o) for o in out]

    a, b = Slave(unzipped, "a", params={"seed": 1}), Slave(unzipped, "b", params={"seed": 7})
    both = run([a, b])
    a.free(), b.free()
    alone = []
    for seed in (1, 7):
        s = Slave(unzipped, f"alone{seed}", params={"seed": seed})
        alone.append(run([s])[0])
        s.free()
    np.testing.assert_array_equal(both[0], alone[0])
    np.testing.assert_array_equal(both[1], alone[1])
    assert not np.array_equal(both[0], both[1])  # the seeds do change the sensors' noise


def test_a_bad_parameter_and_a_bad_step_are_fmi2error_through_the_logger(fmu):
    """Bad input: a negative supply pressure fails fmi2ExitInitializationMode with the CLI's
    one-line message; a step of 3 ms (not a multiple of 2 ms) and a step from the wrong time
    fail fmi2DoStep, each with its reason through the logger; nothing crashes."""
    _, unzipped = fmu
    log = Log()
    with pytest.raises(FMICallException) as e:
        Slave(unzipped, log=log, params={"hydraulics.supply_pressure_pa": -5.0})
    assert e.value.status == 3
    assert any(st == 3 and "fmi2ExitInitializationMode" in m and "hydraulics.supply_pressure_pa" in m
               for st, m in log.messages), log.messages
    for t, h, why in [(0.0, 0.003, "not a positive multiple of the control period"), (0.5, DT, "the FMU is at t = 0")]:
        log = Log()
        s = Slave(unzipped, log=log)
        with pytest.raises(FMICallException):
            s.s.doStep(t, h)
        assert any(st == 3 and why in m for st, m in log.messages), log.messages
        s.s.freeInstance()


def test_a_planted_panic_comes_back_as_fmi2error(fmu, monkeypatch):
    """Panic safety: with BOOMLAB_FMU_TEST_PANIC=fmi2DoStep the step panics inside the library;
    the importer gets fmi2Error and the panic's message through the logger, and the process and
    the instance's reset and free go on."""
    _, unzipped = fmu
    monkeypatch.setenv("BOOMLAB_FMU_TEST_PANIC", "fmi2DoStep")
    log = Log()
    s = Slave(unzipped, log=log)
    with pytest.raises(FMICallException) as e:
        s.step([0.0, 0.0])
    assert e.value.status == 3
    assert any("boomlab panicked" in m and "planted panic in fmi2DoStep" in m for _, m in log.messages)
    s.s.reset()
    s.s.freeInstance()


def test_reset_returns_to_the_initial_equilibrium_and_the_library_loads_again(fmu):
    """Reset and reload: after fmi2Reset the instance starts again from the same outputs and
    repeats the same steps to the bit; a library freed (dlclose) and loaded again in the
    process runs the same."""
    _, unzipped = fmu

    def steps(s, n=300):
        rows = [s.observe()]
        for _ in range(n):
            s.step([0.1, -0.1])
            rows.append(s.observe())
        return np.array(rows)

    s = Slave(unzipped)
    first = steps(s)
    s.s.reset()
    s.s.setupExperiment(startTime=0.0)
    s.s.enterInitializationMode()
    s.s.exitInitializationMode()
    s.t = 0.0
    again = steps(s)
    s.free()  # FMPy's freeInstance also unloads the library
    s2 = Slave(unzipped)
    third = steps(s2)
    s2.free()
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, third)


def test_the_guides_fmpy_example_gives_boomlab_runs_telemetry(fmu, boomlab_bin, tmp_path, monkeypatch):
    """Docs: the FMPy example of the guide's FMU chapter runs as written (on hiab.fmu in the
    working folder) and its telemetry.csv is `boomlab run`'s of the scene, byte for byte, as
    the chapter says."""
    import re

    path, _ = fmu
    text = (REPO / "docs" / "src" / "fmu.md").read_text()
    (code,) = re.findall(r"```python\n(.*?)```", text, re.S)
    monkeypatch.chdir(tmp_path)
    shutil.copy(path, tmp_path / "hiab.fmu")
    exec(compile(code, "fmu.md", "exec"), {})
    subprocess.run([str(boomlab_bin), "run", str(SCENE), "--no-record", "--out", str(tmp_path / "ref")], check=True,
                   capture_output=True)
    assert (tmp_path / "runs" / "fmu" / "telemetry.csv").read_bytes() == (tmp_path / "ref" / "telemetry.csv").read_bytes()


def test_the_c_functions_take_odd_and_null_arguments(fmu, tmp_path):
    """Robustness at the C boundary (ctypes, no FMPy wrapper): every fmi2 function is exported;
    a null component, a null GUID, a model-exchange request and null arrays with a count above 0
    are refused (fmi2Error or NULL) without a crash; null arrays with a count of 0 are fine; the
    unsupported functions say fmi2Error and the statuses answer; a step past the episode's end is
    fmi2Discard with fmi2Terminated true; a resource folder whose path has a space
    (percent-encoded in its URI) is found."""
    _, unzipped = fmu
    spaced = tmp_path / "with space"
    shutil.copytree(unzipped, spaced)
    lib = ctypes.CDLL(str(spaced / "binaries" / "linux64" / "boomlab.so"))
    names = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
    EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean
    GetString SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate
    SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative
    SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus
    GetIntegerStatus GetBooleanStatus GetStringStatus""".split()
    assert len(names) == 34 and all(hasattr(lib, "fmi2" + n) for n in names)
    lib.fmi2GetVersion.restype = lib.fmi2GetTypesPlatform.restype = ctypes.c_char_p
    assert (lib.fmi2GetVersion(), lib.fmi2GetTypesPlatform()) == (b"2.0", b"default")
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p,
                                    ctypes.c_int, ctypes.c_int]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    for f in ("GetReal", "GetInteger", "GetString", "GetFMUstate", "Terminate", "Reset", "GetBooleanStatus",
              "GetRealStatus", "GetDirectionalDerivative", "CancelStep", "SetupExperiment",
              "EnterInitializationMode", "ExitInitializationMode"):
        getattr(lib, "fmi2" + f).argtypes = None
    md = read_model_description(str(spaced))
    uri = spaced.joinpath("resources").as_uri().encode()
    assert b"%20" in uri
    assert lib.fmi2DoStep(None, 0.0, DT, 1) == 3
    lib.fmi2FreeInstance(None)
    assert lib.fmi2Instantiate(b"x", 1, None, uri, None, 0, 0) is None
    assert lib.fmi2Instantiate(b"x", 0, md.guid.encode(), uri, None, 0, 0) is None  # model exchange
    c = lib.fmi2Instantiate(None, 1, md.guid.encode(), uri, None, 0, 0)  # no name, no callbacks
    assert c is not None
    c = ctypes.c_void_p(c)
    assert lib.fmi2SetupExperiment(c, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
    assert lib.fmi2EnterInitializationMode(c) == 0 and lib.fmi2ExitInitializationMode(c) == 0
    assert lib.fmi2GetReal(c, None, ctypes.c_size_t(0), None) == 0
    assert lib.fmi2GetReal(c, None, ctypes.c_size_t(1), None) == 3
    lib.fmi2Reset(c)
    assert lib.fmi2SetupExperiment(c, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
    assert lib.fmi2EnterInitializationMode(c) == 0 and lib.fmi2ExitInitializationMode(c) == 0
    state = ctypes.c_void_p()
    assert lib.fmi2GetFMUstate(c, ctypes.byref(state)) == 3
    lib.fmi2Reset(c)
    assert lib.fmi2SetupExperiment(c, 0, ctypes.c_double(0.0), ctypes.c_double(0.0), 0, ctypes.c_double(0.0)) == 0
    assert lib.fmi2EnterInitializationMode(c) == 0 and lib.fmi2ExitInitializationMode(c) == 0
    assert lib.fmi2DoStep(c, 0.0, 0.01, 1) == 0
    t, done = ctypes.c_double(), ctypes.c_int(7)
    assert lib.fmi2GetRealStatus(c, 2, ctypes.byref(t)) == 0 and abs(t.value - 0.01) < 1e-12
    assert lib.fmi2GetBooleanStatus(c, 3, ctypes.byref(done)) == 0 and done.value == 0
    # Past the episode's end: fmi2Discard (2), fmi2Terminated true, the last time kept.
    assert lib.fmi2DoStep(c, 0.01, 15.99, 1) == 0
    assert lib.fmi2DoStep(c, 16.0, DT, 1) == 2
    assert lib.fmi2GetBooleanStatus(c, 3, ctypes.byref(done)) == 0 and done.value == 1
    assert lib.fmi2GetRealStatus(c, 2, ctypes.byref(t)) == 0 and abs(t.value - 16.0) < 1e-9
    vr = (ctypes.c_uint * 2)(*[v.valueReference for v in md.modelVariables if v.name in ("sets", "out")])
    out = (ctypes.c_char_p * 2)()
    assert lib.fmi2GetString(c, vr, ctypes.c_size_t(2), out) == 0 and list(out) == [b"", b""]
    assert lib.fmi2Terminate(c) == 0
    lib.fmi2FreeInstance(c)
