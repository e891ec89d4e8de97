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
def _render_threads_closed(monkeypatch):
    """Every render worker a test made is closed after it: an editor closes its own when its
    window closes (test_editor_exit.py checks that); a state used without a window is closed
    here, so that no thread of one test runs on into the next."""
    from app.edit import RenderWorker

    made = []
    init = RenderWorker.__init__

    def record(self, *args, **kw):
        init(self, *args, **kw)
        made.append(self)

    monkeypatch.setattr(RenderWorker, "__init__", record)
    yield
    for w in made:
        w.close()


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
