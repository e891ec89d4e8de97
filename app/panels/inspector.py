"""Inspector: the selected actor, display settings and the seed's three dials
(playback speed, actor size, floor size)."""

from __future__ import annotations

from imgui_bundle import imgui, imgui_knobs

from ..state import FLOOR_RANGE, SIZE_RANGE, SPEED_RANGE, AppState

KEYS = [
    ("Space", "play / pause"),
    ("N", "stick figure / numbered points"),
    ("I J K L", "move the selected actor on the ground"),
    ("W A S D", "move the camera"),
    ("Up / Down", "dolly in / out"),
    ("right-drag", "orbit"),
    ("wheel", "zoom"),
    ("F", "frame both actors"),
    ("Left / Right", "step one frame"),
]


def show(state: AppState) -> None:
    v = state.view
    imgui.text("Dials")
    knob = imgui_knobs.ImGuiKnobVariant_.wiper_dot
    changed, val = imgui_knobs.knob("Speed", state.playback.speed, *SPEED_RANGE, 0.01, "%.2fx", knob, 56)
    if changed:
        state.playback.speed = val
    imgui.same_line()
    changed, val = imgui_knobs.knob("Size", v.actor_size, *SIZE_RANGE, 0.01, "%.2fx", knob, 56)
    if changed:
        v.actor_size = val
    imgui.same_line()
    changed, val = imgui_knobs.knob("Floor", v.floor_size, *FLOOR_RANGE, 0.1, "%.0f m", knob, 56)
    if changed:
        v.floor_size = val
    imgui.separator()
    imgui.text("Display")
    if imgui.radio_button("Stick figure", v.mode == "stick"):
        v.mode = "stick"
    imgui.same_line()
    if imgui.radio_button("Numbered points", v.mode == "points"):
        v.mode = "points"
    imgui.separator()
    for label, actor in state.actors.items():
        col = imgui.ImVec4(*actor.color, 1.0)
        imgui.text_colored(col, f"Actor {label}")
        imgui.same_line()
        _, state.selected[label] = imgui.checkbox(f"selected##insp{label}", state.selected[label])
        m = actor.motion
        if m is None:
            imgui.text_disabled("  (empty: press A or B in the Clip Bin)")
            continue
        f = actor.frame_at(state.playback.time)
        imgui.text(f"  {actor.item.name}")
        imgui.text_disabled(f"  frame {f} / {m.n_frames - 1}, {m.display_fps:g} fps, {m.unit}")
        imgui.text_disabled(f"  ground offset x {actor.offset[0]:+.2f} m, z {actor.offset[1]:+.2f} m")
        for note in getattr(m, "notes", [])[:3]:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_disabled(f"  note: {note}")
            imgui.pop_text_wrap_pos()
    imgui.separator()
    if imgui.collapsing_header("Keys"):
        for k, what in KEYS:
            imgui.text(f"{k:<13}")
            imgui.same_line(110)
            imgui.text_disabled(what)
