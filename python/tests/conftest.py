"""Shared fixtures: the repository, the boomlab binary the package's results are compared
with (BOOMLAB_BIN, else the build in CARGO_TARGET_DIR, debug before release), and the example
controllers."""

import os
import pathlib
import subprocess
import sys

import pytest

pytest_plugins = ["pytester"]

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples" / "python"))


def _binary() -> pathlib.Path:
    if os.environ.get("BOOMLAB_BIN"):
        return pathlib.Path(os.environ["BOOMLAB_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    for profile in ("debug", "release"):
        p = target / profile / "boomlab"
        if p.exists():
            return p
    pytest.skip("no boomlab binary (set BOOMLAB_BIN or build it)")


@pytest.fixture(scope="session")
def repo() -> pathlib.Path:
    return REPO


@pytest.fixture(scope="session")
def boomlab_bin() -> pathlib.Path:
    return _binary()


@pytest.fixture(scope="session")
def builtin_run(boomlab_bin, tmp_path_factory):
    """`boomlab run SCENE` (no recording) into a folder, once per scene and overrides."""
    cache = {}

    def run(scene: str, *sets: str) -> pathlib.Path:
        key = (scene, sets)
        if key not in cache:
            out = tmp_path_factory.mktemp("builtin")
            args = [str(boomlab_bin), "run", str(REPO / "scenes" / scene), "--no-record", "--out", str(out)]
            for s in sets:
                args += ["--set", s]
            subprocess.run(args, check=True, capture_output=True, cwd=REPO)
            cache[key] = out
        return cache[key]

    return run


def short(duration_s: float) -> dict:
    """Overrides for a shorter run of a path scene: the path (from t = 1 s, four segments)
    squeezed into the duration."""
    start = min(1.0, duration_s / 2)
    return {"duration_s": duration_s, "path.start_s": start, "path.segment_s": (duration_s - start) / 4}


def write_test(folder, name, controller, seeds=2, criteria=None):
    """A test file of the default scene shortened to 2 s: a passing bound, a passing
    assessment and a failing optional one (unless `criteria` are given)."""
    sets = ", ".join(f'"{k}={v}"' for k, v in short(2.0).items())
    text = f'[test]\nname = "{name}"\nseeds = {seeds}\nset = [{sets}]\n{controller}\n'
    for c in criteria or ['name = "max e_c"\nsummary = "e_c_max_m"\nle = 1.0',
                          'name = "e_c after the start"\nalways = "e_c"\nafter_s = 1.5\nle = 1.0',
                          'name = "tight"\nrequired = false\nalways = "e_c"\nafter_s = 1.5\nle = 0.3']:
        text += f"\n[[expect]]\n{c}\n"
    p = pathlib.Path(folder) / f"{name}.toml"
    p.write_text(text)
    return p
