"""The pytest plugin (entry point ``boomlab``): test files (``.toml`` files with a ``[test]``
table) are collected as pytest items, one per criterion, so that ``pytest tests/scenarios``
runs them with pytest's reporting, ``-k`` filtering and JUnit output. A file's runs are made
once, when its first selected criterion runs (with :func:`boomlab.testing.run_test`, so a
``controller = { python = "module:function" }`` runs too); a failing required criterion fails
its item with what was asked, what the runs gave, the failing seeds and how to reproduce one;
a failing optional one passes with a :class:`BoomlabWarning`.

Options: ``--boomlab-out DIR`` (where the runs go; default a folder under pytest's temporary
directory), ``--boomlab-jobs N``, ``--boomlab-seeds N``, ``--boomlab-update-baselines``.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, Iterator, Optional

import pytest

from . import _core, testing
from ._core import BoomlabError


class BoomlabWarning(UserWarning):
    """An optional criterion failed."""


def pytest_addoption(parser: Any) -> None:
    g = parser.getgroup("boomlab", "boomlab tracking-error tests (test files)")
    g.addoption("--boomlab-out", metavar="DIR", default=None,
                help="where the test files' runs go, each test in DIR/<test name>/ (default: under pytest's basetemp)")
    g.addoption("--boomlab-jobs", metavar="N", type=int, default=None,
                help="worker threads for each test's runs (default: every core)")
    g.addoption("--boomlab-seeds", metavar="N", type=int, default=None,
                help="run every test file with N seeds instead of its own")
    g.addoption("--boomlab-update-baselines", action="store_true", default=False,
                help="rewrite the baseline of every failing tube criterion")


def pytest_collect_file(file_path: Any, parent: Any) -> Optional["TestFile"]:
    if file_path.suffix == ".toml" and _core.is_test_file(str(file_path)):
        return TestFile.from_parent(parent, path=file_path)
    return None


class CriterionFailed(Exception):
    """A required criterion did not hold."""


class TestFile(pytest.File):
    """A boomlab test file: its criteria are its items."""

    __test__ = False
    _report: Optional[testing.TestReport] = None
    _error: Optional[BaseException] = None

    def collect(self) -> Iterator["Criterion"]:
        import json

        try:
            info = json.loads(_core.read_test(str(self.path)))
        except BoomlabError as e:
            raise self.CollectError(str(e)) from None
        self.test_name = info["name"]
        for c in info["criteria"]:
            yield Criterion.from_parent(self, name=c["name"], required=c["required"], label=c["label"])

    def report(self) -> testing.TestReport:
        """The file's runs, judged (made once)."""
        if self._error is not None:
            raise self._error
        if self._report is None:
            cfg = self.config
            out = cfg.getoption("boomlab_out")
            if out is None:
                tmp = getattr(cfg, "_tmp_path_factory", None)  # pytest's basetemp, as tmp_path uses
                out = os.path.join(str(tmp.getbasetemp()) if tmp else str(cfg.rootpath), "boomlab-test-runs")
            try:
                self._report = testing.run_test(
                    self.path, out=out, jobs=cfg.getoption("boomlab_jobs"), seeds=cfg.getoption("boomlab_seeds"),
                    update_baselines=cfg.getoption("boomlab_update_baselines"),
                )
            except BoomlabError as e:
                self._error = e
                raise
        return self._report


class Criterion(pytest.Item):
    """One criterion of a test file, judged over the file's seeds."""

    def __init__(self, *, required: bool, label: str, **kw: Any) -> None:
        super().__init__(**kw)
        self.required = required
        self.label = label
        self.add_marker("boomlab")

    def runtest(self) -> None:
        rep = self.parent.report()  # type: ignore[attr-defined]
        if rep.skipped:
            pytest.skip(rep.skipped)
        v = rep.verdict(self.name)
        if v.passed:
            return
        text = [f"{v.actual}", f"expected: {v.expected}"]
        for seed, what in v.failing_seeds[:5]:
            text.append(f"seed {seed}: {what}")
        if len(v.failing_seeds) > 5:
            text.append(f"… and {len(v.failing_seeds) - 5} more failing seeds")
        if v.failing_seeds:
            seed = v.failing_seeds[0][0]
            run = next((r for r in rep.runs if r["seed"] == seed), None)
            if rep.reproduce:
                text.append("reproduce: " + rep.reproduce_seed(seed, f"runs/{rep.name}_{seed}"))
            if run is not None:
                text.append(f"its telemetry: {os.path.join(run['dir'], 'telemetry.csv')}")
            rrd = next((r["rrd"] for r in rep.recordings if r["seed"] == seed), None)
            if rrd is not None:
                text.append(f"its recording, the violation marked on `events`: rerun {rrd}")
        if self.required:
            raise CriterionFailed("\n".join(text))
        warnings.warn(BoomlabWarning(f"{rep.name}: {self.name} (optional): " + "; ".join(text[:2])))

    def repr_failure(self, excinfo: Any, style: Any = None) -> str:
        if isinstance(excinfo.value, (CriterionFailed, BoomlabError)):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self) -> Any:
        return self.path, None, f"{self.parent.test_name}: {self.name} ({self.label})"  # type: ignore[attr-defined]


def pytest_configure(config: Any) -> None:
    config.addinivalue_line("markers", "boomlab: a criterion of a boomlab test file")
