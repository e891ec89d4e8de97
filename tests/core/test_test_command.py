"""`./test` itself (issue 23): pytest's own options, values and all, go to both runs (the
core's and the editor's, each in its own process, side by side or one after the other); a
test path runs just that; a failure in either run fails it."""

from __future__ import annotations

import os
import subprocess

import pytest

from tests.conftest import ROOT


def dot_test(*args, **env):
    return subprocess.run(["./test", *args], cwd=ROOT, capture_output=True, text=True, env=dict(os.environ, **env))


# two small parts in place of tests/core and tests/app, where the whole suite's collection
# would prove nothing more; and without the plugins they do not need (starting Xvfb and
# importing hypothesis are 1.8 of a bare pytest's 2.2 s)
SMALL_PARTS = "tests/core/test_match_cli.py tests/core/test_test_command.py"
LEAN = ("-p", "no:xvfb", "-p", "no:hypothesispytest")


def test_options_with_values_go_to_both_runs():
    r = dot_test("--collect-only", "-q", "-p", "no:cacheprovider", "-k", "help_lists_match", "-o", "addopts=")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    # two pytest runs: the core's (which has the test) and the editor's (nothing selected)
    assert r.stdout.count("test_help_lists_match") == 1
    assert "tests/core/test_match_cli.py::test_help_lists_match" in r.stdout
    assert r.stdout.count("deselected") == 2


def test_a_test_path_runs_just_that():
    r = dot_test("-q", "-p", "no:cacheprovider", *LEAN, "tests/core/test_match_cli.py::test_help_lists_match")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "1 passed" in r.stdout


def test_the_long_sweeps_are_left_out_unless_asked_for():
    env = {k: v for k, v in os.environ.items() if k != "SEAM_SLOW"}
    # a test of the codec over one LAFAN1 take is a sweep (marked slow), or it is not there
    # without the corpus; the CLI's help test is not
    args = (
        "--collect-only",
        "-q",
        "-p",
        "no:cacheprovider",
        *LEAN,
        "-o",
        "addopts=",
        "-k",
        "help_lists_match or slow_mark",
    )

    def run(*more, **extra):
        extra = dict(SEAM_TEST_PARTS=SMALL_PARTS, **extra)
        r = subprocess.run(["./test", *args, *more], cwd=ROOT, capture_output=True, text=True, env=dict(env, **extra))
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return r.stdout

    plain, every, asked = run(), run(SEAM_SLOW="1"), run("-m", "slow")
    assert "left out" in plain and "test_help_lists_match" in plain and "test_a_slow_mark" not in plain
    assert "left out" not in every and "test_help_lists_match" in every and "test_a_slow_mark" in every
    assert "test_a_slow_mark" in asked and "test_help_lists_match" not in asked


@pytest.mark.parametrize("serial", ["0", "1"])
def test_a_failure_in_either_part_fails_it_and_both_reports_show(tmp_path, serial):
    (tmp_path / "test_good.py").write_text("def test_good():\n    pass\n")
    (tmp_path / "test_bad.py").write_text("def test_bad():\n    assert 1 == 2, 'the bad part'\n")
    good, bad = str(tmp_path / "test_good.py"), str(tmp_path / "test_bad.py")
    for parts in (f"{good} {bad}", f"{bad} {good}"):
        r = dot_test("-q", "-p", "no:cacheprovider", *LEAN, SEAM_TEST_PARTS=parts, SEAM_SERIAL=serial)
        assert r.returncode == 1, r.stdout[-2000:] + r.stderr[-2000:]
        assert "1 passed" in r.stdout and "1 failed" in r.stdout and "the bad part" in r.stdout
        # the first part's report, then the second's, whichever finished first
        first = parts.split()[0]
        assert r.stdout.index("1 passed" if first == good else "1 failed") < r.stdout.index(
            "1 failed" if first == good else "1 passed"
        )
    r = dot_test("-q", "-p", "no:cacheprovider", *LEAN, SEAM_TEST_PARTS=f"{good} {good}", SEAM_SERIAL=serial)
    assert r.returncode == 0 and r.stdout.count("1 passed") == 2, r.stdout[-2000:] + r.stderr[-2000:]


@pytest.mark.slow
def test_a_slow_mark():
    """What ./test leaves out by default (the test above counts on it)."""
