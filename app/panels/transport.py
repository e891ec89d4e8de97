"""Transport: play, step, go to start or end, loop and speed, as keys that act whatever
has focus (not while a text field is typed in) and as the Playback menu."""

from __future__ import annotations

from imgui_bundle import imgui

from ..state import SPEED_RANGE, AppState
from .tips import keys, tip

SPEEDS = (0.25, 0.5, 1.0, 1.5, 2.0, 4.0)
BIG_STEP = 10  # frames, Left/Right with Shift


def handle_keys(state: AppState) -> None:
    """The transport keys; the caller checks that no text field or widget has them."""
    K = imgui.Key
    pb = state.playback
    big = BIG_STEP if imgui.get_io().key_shift else 1
    if imgui.is_key_pressed(K.space, False):
        pb.playing = not pb.playing
    if imgui.is_key_pressed(K.left_arrow):
        state.step(-big)
    if imgui.is_key_pressed(K.right_arrow):
        state.step(big)
    if imgui.is_key_pressed(K.home, False):
        state.go_to_start()
    if imgui.is_key_pressed(K.end, False):
        state.go_to_end()


def menu(state: AppState) -> None:
    """The Playback menu's items (the caller opens and closes the menu)."""
    pb = state.playback
    if imgui.menu_item("Play" if not pb.playing else "Pause", keys("play"), pb.playing)[0]:
        pb.playing = not pb.playing
    tip("Play both actors in sync, or pause")
    if imgui.menu_item("Step back", keys("step_back"), False)[0]:
        state.step(-1)
    tip("One frame back (of the selected actor's clip); Shift+Left: 10 frames")
    if imgui.menu_item("Step forward", keys("step_forward"), False)[0]:
        state.step(1)
    tip("One frame forward; Shift+Right: 10 frames")
    if imgui.menu_item("Go to start", keys("start"), False)[0]:
        state.go_to_start()
    tip("The first frame")
    if imgui.menu_item("Go to end", keys("end"), False)[0]:
        state.go_to_end()
    tip("The last frame of the longer clip")
    imgui.separator()
    if imgui.menu_item("Loop", "", pb.loop)[0]:
        pb.loop = not pb.loop
    tip("Start again from the first frame at the end")
    if imgui.begin_menu("Speed"):
        for s in SPEEDS:
            if imgui.menu_item(f"{s:g}x", "", abs(pb.speed - s) < 1e-6)[0]:
                pb.speed = s
        imgui.set_next_item_width(160)
        changed, v = imgui.slider_float("##speed", pb.speed, *SPEED_RANGE, "%.2fx")
        if changed:
            pb.speed = v
        tip("Playback speed (also the Speed dial in the Inspector)")
        imgui.end_menu()
    tip(f"Playback speed: now {pb.speed:.2f}x")
