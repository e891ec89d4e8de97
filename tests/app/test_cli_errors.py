"""The editor's errors a desktop user sees, each one line and a status (issue 22, item 5):
no display, a screenshot into a folder that is not there, a --frame outside the clip, a
project that cannot be opened (in the terminal and in the editor's status)."""

from __future__ import annotations

import os
import subprocess
import sys

from app.main import Editor
from tests.conftest import ROOT, one_line


def seam(*args, env=None):
    e = dict(os.environ, **(env or {}))
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *map(str, args)], cwd=ROOT, capture_output=True, text=True, env=e, timeout=300
    )


def test_no_display_is_one_line_naming_xvfb_run(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    r = subprocess.run(
        [sys.executable, "-m", "app.cli"], cwd=ROOT, capture_output=True, text=True, env=env, timeout=300
    )
    line = one_line(r, 1)
    assert "no display" in line and "xvfb-run" in line
    r = seam("--screenshot", tmp_path / "x.png", env={"DISPLAY": ":97"})
    assert "':97' cannot be opened" in one_line(r, 1)
    assert not (tmp_path / "x.png").exists()


def test_screenshot_errors_are_one_line_and_write_nothing(tmp_path):
    r = seam("--screenshot", tmp_path / "nope" / "x.png")
    assert "does not exist" in one_line(r, 2)
    r = seam("--screenshot", tmp_path / "x.png", "--frame", 5000)
    assert "--frame 5000 is outside demo_step_touch (frames 0-539)" in one_line(r, 2)
    assert not (tmp_path / "x.png").exists()
    bad = tmp_path / "bad.seamproj"
    bad.write_text("{bad")
    line = one_line(seam("--screenshot", tmp_path / "y.png", "--project", bad), 2)
    assert str(bad) in line and "JSON" in line
    assert not (tmp_path / "y.png").exists()


def test_a_project_that_fails_to_open_is_named_in_the_status(tmp_path):
    bad = tmp_path / "bad.seamproj"
    bad.write_text("{bad")
    ed = Editor(ini_path=None, config_dir=None)
    ed.open_project(str(bad))
    assert str(bad) in ed.state.status and "JSON" in ed.state.status
    ed.open_project(str(tmp_path / "gone.seamproj"))
    assert "gone.seamproj" in ed.state.status and "cannot read" in ed.state.status
