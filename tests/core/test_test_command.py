"""`./test` itself (issue 23): pytest's own options, values and all, go to both runs (the
core's and the editor's, each in its own process); a test path runs just that."""

from __future__ import annotations

import os
import subprocess

import pytest

from tests.conftest import ROOT


def dot_test(*args):
    return subprocess.run(["./test", *args], cwd=ROOT, capture_output=True, text=True, env=dict(os.environ))


def test_options_with_values_go_to_both_runs():
    r = dot_test("--collect-only", "-q", "-p", "no:cacheprovider", "-k", "help_lists_match", "-o", "addopts=")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    # two pytest runs: the core's (which has the test) and the editor's (nothing selected)
    assert r.stdout.count("test_help_lists_match") == 1
    assert "tests/core/test_match_cli.py::test_help_lists_match" in r.stdout
    assert r.stdout.count("deselected") == 2


def test_a_test_path_runs_just_that():
    r = dot_test("-q", "-p", "no:cacheprovider", "tests/core/test_match_cli.py::test_help_lists_match")
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "1 passed" in r.stdout


def test_the_long_sweeps_are_left_out_unless_asked_for():
    env = {k: v for k, v in os.environ.items() if k != "SEAM_SLOW"}
    # a test of the codec over one LAFAN1 take is a sweep (marked slow), or it is not there
    # without the corpus; the CLI's help test is not
    args = ("--collect-only", "-q", "-p", "no:cacheprovider", "-o", "addopts=", "-k", "help_lists_match or slow_mark")

    def run(*more, **extra):
        r = subprocess.run(["./test", *args, *more], cwd=ROOT, capture_output=True, text=True, env=dict(env, **extra))
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return r.stdout

    plain, every, asked = run(), run(SEAM_SLOW="1"), run("-m", "slow")
    assert "left out" in plain and "test_help_lists_match" in plain and "test_a_slow_mark" not in plain
    assert "left out" not in every and "test_help_lists_match" in every and "test_a_slow_mark" in every
    assert "test_a_slow_mark" in asked and "test_help_lists_match" not in asked


@pytest.mark.slow
def test_a_slow_mark():
    """What ./test leaves out by default (the test above counts on it)."""
