"""Editor tests: the real editor under Xvfb (pytest-xvfb), driven by the ImGui Test Engine.
Screenshots go to test-output/app (printed at the end of the run): look at them."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import ROOT

SHOTS = ROOT / "test-output" / "app"


@pytest.fixture(scope="session")
def shots() -> Path:
    SHOTS.mkdir(parents=True, exist_ok=True)
    return SHOTS


def pytest_terminal_summary(terminalreporter):
    if SHOTS.is_dir() and any(SHOTS.iterdir()):
        terminalreporter.write_line(f"editor screenshots: {SHOTS}")


@pytest.fixture(autouse=True)
def _strict(monkeypatch):
    """A panel's exception fails the test (the editor itself would recover and go on)."""
    monkeypatch.setenv("SEAM_STRICT", "1")


@pytest.fixture(autouse=True)
def _no_editor_thread_left():
    """An editor that closed leaves no thread of its own running (its render worker ends
    with its window): a process that goes on after it, as a test run does, runs clean."""
    yield
    import threading

    left = [t.name for t in threading.enumerate() if t.name == "seam-render"]
    assert not left, f"threads left running after the editor closed: {left}"


@pytest.fixture(autouse=True)
def _need_display():
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        pytest.skip("no display: run the tests with ./test (pytest-xvfb starts Xvfb)")


def read_png(path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"))


def color_pixels(img: np.ndarray, rgb, tol: float = 0.12) -> int:
    """How many pixels have about the hue of `rgb` (lighting scales brightness, so compare
    colour directions), and are not dark."""
    x = img[..., :3].astype(float) / 255.0
    n = np.linalg.norm(x, axis=-1)
    c = np.asarray(rgb, float)
    c = c / np.linalg.norm(c)
    cos = (x @ c) / np.maximum(n, 1e-6)
    return int(((cos > 1 - tol * 0.1) & (n > 0.35)).sum())
