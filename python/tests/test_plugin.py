"""The pytest plugin: test files collected as items (one per criterion) with pytest's outcomes
and -k filtering; and `boomlab test`'s JUnit report against a published JUnit XML schema, read
by an independent parser."""

import pathlib
import subprocess

import pytest

from conftest import REPO, write_test

SFC = REPO / "examples" / "python" / "sfc_controller.py"
JUNIT_XSD = REPO / "tests" / "data" / "junit-10.xsd"
FAILING = ['name = "max e_c"\nsummary = "e_c_max_m"\nle = 0.01', 'name = "rms"\nsummary = "e_c_rms_m"\nle = 1.0']


def suite(folder):
    """A pass (3 criteria, one optional failing), a failure (2 criteria, one failing) and a
    Python controller's test (3 criteria)."""
    write_test(folder, "good", "")
    write_test(folder, "bad", "", seeds=1, criteria=FAILING)
    write_test(folder, "python_sfc", f'controller = {{ python = "{SFC}:sfc_controller" }}')


def test_plugin_collects_criteria_as_items_with_outcomes(pytester, tmp_path):
    """The plugin: 8 criteria collected as 8 items; the failing required one fails with what
    was asked, the runs' figure and the reproducing command; the optional ones warn."""
    suite(pytester.path)
    r = pytester.runpytest("-p", "no:cacheprovider", f"--boomlab-out={tmp_path / 'runs'}", "-rA")
    r.assert_outcomes(passed=7, failed=1, warnings=2)
    out = r.stdout.str()
    assert "bad.toml::max e_c FAILED" in out or "FAILED bad.toml::max e_c" in out
    assert "expected: e_c_max_m <= 0.01" in out
    assert "reproduce: boomlab run --seed" in out
    assert "BoomlabWarning" in out and "tight (optional)" in out
    assert r.ret == pytest.ExitCode.TESTS_FAILED


def test_plugin_k_filters_criteria_and_files(pytester, tmp_path):
    """-k: selecting by file name and by criterion name runs only those items (the rest
    deselected)."""
    suite(pytester.path)
    r = pytester.runpytest("-p", "no:cacheprovider", f"--boomlab-out={tmp_path / 'runs'}", "-k", "python_sfc")
    r.assert_outcomes(passed=3, deselected=5, warnings=1)
    r = pytester.runpytest("-p", "no:cacheprovider", f"--boomlab-out={tmp_path / 'runs'}", "-k", "rms")
    r.assert_outcomes(passed=1, deselected=7)
    assert r.ret == pytest.ExitCode.OK


def test_plugin_reports_a_bad_test_file_in_one_line(pytester):
    """Bad input: an unknown key in a test file is a collection error naming the file and the
    field; pytest exits as interrupted (2)."""
    (pytester.path / "broken.toml").write_text('[test]\nseeds = 1\n\n[[expect]]\nname = "x"\nsummary = "stable"\nge = 1\nlimit = 3\n')
    r = pytester.runpytest("-p", "no:cacheprovider")
    assert r.ret == pytest.ExitCode.INTERRUPTED
    assert "broken.toml" in r.stdout.str() and "field `expect[0].limit`: unknown field" in r.stdout.str()


def test_junit_validates_and_an_independent_parser_counts_it(tmp_path, boomlab_bin):
    """JUnit: `boomlab test --junit` validates against Jenkins xunit's published JUnit schema
    (junit-10.xsd), and junitparser reads 8 tests, 1 failure, 3 skips (the Python controller's
    test, which `boomlab test` skips) in 3 flat suites; exit 1 for the failure."""
    xmlschema = pytest.importorskip("xmlschema")
    junitparser = pytest.importorskip("junitparser")
    suite(tmp_path)
    xml = tmp_path / "junit.xml"
    p = subprocess.run([str(boomlab_bin), "test", str(tmp_path), "--junit", str(xml), "--out", str(tmp_path / "runs")],
                       capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    assert "SKIP" in p.stdout
    xmlschema.XMLSchema(str(JUNIT_XSD)).validate(str(xml))
    doc = junitparser.JUnitXml.fromfile(str(xml))
    suites = list(doc)
    assert len(suites) == 3
    counts = {s.name: (s.tests, s.failures, s.errors, s.skipped) for s in suites}
    assert counts == {"bad": (2, 1, 0, 0), "good": (3, 0, 0, 0), "python_sfc": (3, 0, 0, 3)}
    cases = [c for s in suites for c in s]
    assert len(cases) == 8
    failed = [c for c in cases if any(isinstance(r, junitparser.Failure) for r in c.result)]
    assert [c.name for c in failed] == ["max e_c"]
    assert failed[0].result[0].message.startswith("e_c_max_m ") and "<= 0.01" in failed[0].result[0].message
    skipped = [c for c in cases if any(isinstance(r, junitparser.Skipped) for r in c.result)]
    assert len(skipped) == 3 and all(pathlib.Path(c.classname).name == "python_sfc.toml" for c in skipped)
