"""Driving the editor as a person would, through the ImGui Test Engine: the gestures the
editor tests share."""

from __future__ import annotations

import ctypes
import signal
from contextlib import contextmanager

import numpy as np
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from tests.app.conftest import read_png

# The signals the ImGui Test Engine takes for its crash handler when it starts, and keeps
# after it has gone: a broken pipe (which Python ignores, and a process pool's threads meet
# when a worker dies) then aborted the test run, and the handler, reading the engine it
# outlived, crashed in turn (signal 11), hiding faulthandler's trace with it.
CRASH_SIGNALS = ("SIGILL", "SIGABRT", "SIGBUS", "SIGFPE", "SIGSEGV", "SIGPIPE")


class _Action(ctypes.Structure):
    """glibc's `struct sigaction` (Linux); its mask is 1024 bits, the kernel's first 64."""

    _fields_ = [
        ("handler", ctypes.c_void_p),
        ("mask", ctypes.c_ulong * 16),
        ("flags", ctypes.c_int),
        ("restorer", ctypes.c_void_p),
    ]


def _sigaction(sig: int, new: _Action | None) -> _Action:
    old = _Action()
    ctypes.CDLL(None).sigaction(sig, None if new is None else ctypes.byref(new), ctypes.byref(old))
    return old


def native_actions() -> dict[int, tuple]:
    """Each crash signal's action as the C library holds it (whatever Python's `signal`
    module believes): what a C library that installs handlers changes."""
    out = {}
    for name in CRASH_SIGNALS:
        a = _sigaction(getattr(signal, name), None)
        out[getattr(signal, name)] = (a.handler, a.flags, a.mask[0])
    return out


@contextmanager
def signals_kept():
    """The crash signals' actions as they were before, whatever ran inside."""
    saved = {getattr(signal, n): _sigaction(getattr(signal, n), None) for n in CRASH_SIGNALS}
    try:
        yield
    finally:
        for sig, action in saved.items():
            _sigaction(sig, action)


def run(editor: Editor, test) -> None:
    """Run the editor under the Test Engine, driven by `test(ctx)`; the process's signal
    handlers are as they were afterwards."""
    with signals_kept():
        testing.run(test_function=test, runner_params=editor.params, add_ons_params=editor.addons)


def settle(ctx, ed: Editor, frames: int = 900) -> None:
    """Yield frames until the editor's jobs (files opening, searches) and the sequence's
    render are done and handed back: a test waits on the work, not on a count of frames."""
    st = ed.state
    for _ in range(frames):
        ctx.yield_(1)
        if not st.jobs.running and not st.edit.worker.busy:
            break
    ctx.yield_(3)


def viewport_center(ctx, fy: float = 0.6) -> imgui.ImVec2:
    w = ctx.window_info("//Viewport").window
    return imgui.ImVec2(w.pos.x + w.size.x * 0.5, w.pos.y + w.size.y * fy)


def hover_viewport(ctx) -> imgui.ImVec2:
    ctx.set_ref("Viewport")
    ctx.window_focus("")
    c = viewport_center(ctx)
    ctx.mouse_move_to_pos(c)
    ctx.yield_(2)
    return c


def drag(ctx, start: imgui.ImVec2, dx: float, dy: float, button: int = 1, shift: bool = False) -> None:
    ctx.mouse_move_to_pos(start)
    if shift:
        ctx.key_down(imgui.Key.mod_shift)
    ctx.mouse_down(button)
    ctx.mouse_move_to_pos(imgui.ImVec2(start.x + dx, start.y + dy))
    ctx.mouse_up(button)
    if shift:
        ctx.key_up(imgui.Key.mod_shift)
    ctx.yield_(2)


def hold(ctx, key, frames=20) -> None:
    ctx.key_down(key)
    ctx.yield_(frames)
    ctx.key_up(key)
    ctx.yield_(1)


def viewport_pixels(ctx, ed: Editor) -> np.ndarray:
    ed.request_pixels()
    ctx.yield_(2)
    return ed.pixels


def capture_window(ctx, path, window: str = "Viewport") -> np.ndarray:
    """A screenshot of the whole editor at `path`, and the crop of one window of it."""
    testing.capture(ctx, str(path))
    img = read_png(path)
    w = ctx.window_info(f"//{window}").window
    y0, x0 = int(w.pos.y), int(w.pos.x)
    return img[y0 : y0 + int(w.size.y), x0 : x0 + int(w.size.x)]


def projected_box(ed: Editor, actor) -> tuple[np.ndarray, np.ndarray]:
    """Pixel box (lo, hi) of `actor`'s pose as the viewport drew it last, and the view's size."""
    st = ed.state
    pos = actor.world_positions(actor.frame_at(st.playback.time), st.view.actor_size)
    pos = pos[np.isfinite(pos).all(axis=1)]
    w, h = ed.renderer.size
    px, front = st.view.camera.project(pos, w, h)
    if not front.all():
        return np.array([-1e9, -1e9]), np.array([1e9, 1e9])
    return np.r_[px.min(0)], np.r_[px.max(0)]


def answer_path(ctx, menu: str | None, title: str, path) -> None:
    """A menu item (or, with menu None, a button already clicked) that asks for a path: no
    native file dialog here, so the editor's path box, typed into and entered."""
    if menu is not None:
        ctx.set_ref("##MainMenuBar")
        ctx.menu_click(menu)
        ctx.yield_(2)
    ctx.set_ref(title)
    ctx.item_input_value("Path", str(path))
    ctx.yield_(3)
