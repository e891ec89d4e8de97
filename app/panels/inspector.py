"""Inspector: the seed's three dials (playback speed, actor size, floor size), the display
mode, each actor's clip and place, and the joint picked in the viewport: its name, parent,
local rotation, world position and trail."""

from __future__ import annotations

from imgui_bundle import imgui, imgui_knobs

from ..state import FLOOR_RANGE, SIZE_RANGE, SPEED_RANGE, AppState
from .bin import elide_middle
from .tips import keys, tip

KNOB = 48


def _dials(state: AppState) -> None:
    v = state.view
    knob = imgui_knobs.ImGuiKnobVariant_.wiper_dot

    def dial(label, value, lo, hi, speed, fmt, what):
        imgui.begin_group()  # the dial and its box: one tooltip for both
        changed, value = imgui_knobs.knob(label, value, lo, hi, speed, fmt, knob, KNOB)
        imgui.end_group()
        tip(what)
        return changed, value

    changed, val = dial(
        "Speed",
        state.playback.speed,
        *SPEED_RANGE,
        0.01,
        "%.2fx",
        "Playback speed (drag the dial, or double-click the box to type; also Playback > Speed)",
    )
    if changed:
        state.playback.speed = val
    imgui.same_line()
    changed, val = dial(
        "Size",
        v.actor_size,
        *SIZE_RANGE,
        0.01,
        "%.2fx",
        "Actor size: both actors drawn this many times their real size",
    )
    if changed:
        v.actor_size = val
    imgui.same_line()
    changed, val = dial(
        "Floor",
        v.floor_size,
        *FLOOR_RANGE,
        0.1,
        "%.0f m",
        "Floor size: the grid's width, around where the camera looks",
    )
    if changed:
        v.floor_size = val


def _actors(state: AppState) -> None:
    for label, actor in state.actors.items():
        imgui.text_colored(imgui.ImVec4(*actor.color, 1.0), f"Actor {label}")
        imgui.same_line()
        _, state.selected[label] = imgui.checkbox(f"selected##insp{label}", state.selected[label])
        tip(f"Select actor {label}: the camera follows the selected actors, I J K L move them")
        item, m = actor.item, actor.motion
        if item is None or m is None:
            imgui.text_disabled("  empty: A or B in the Clip Bin")
            continue
        f = actor.frame_at(state.playback.time)
        imgui.text("  " + elide_middle(item.name, imgui.get_content_region_avail().x - 12))
        tip(item.path or item.name)
        imgui.text_disabled(f"  frame {f} / {m.n_frames - 1}, {m.display_fps:g} fps")
        imgui.text_disabled(f"  at x {actor.offset[0]:+.2f} m, z {actor.offset[1]:+.2f} m")
        tip(f"Where the actor stands on the ground (its clip starts there); move it with {keys('move')}")
        for note in getattr(m, "notes", [])[:3]:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_disabled(f"  note: {note}")
            imgui.pop_text_wrap_pos()


def _joint(state: AppState) -> None:
    imgui.separator_text("Joint")
    info = state.joint_info()
    if info is None:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_disabled("Click a joint in the viewport to inspect it (hover one for its name).")
        imgui.pop_text_wrap_pos()
        return
    a = state.actors[info["label"]]
    imgui.text_colored(imgui.ImVec4(*a.color, 1.0), info["label"])
    imgui.same_line()
    imgui.text(f"{info['name']}  ({info['joint']})" + ("  End Site" if info["end_site"] else ""))
    imgui.same_line()
    if imgui.small_button("Let go"):
        state.pick(None)
    tip("Stop inspecting this joint", "unpick")
    rows = []
    if info["parent"] is not None:
        rows.append(("parent", info["parent"], "The joint this one hangs from"))
    if info["rotation"] is not None:
        r = info["rotation"]
        rows.append(
            (
                f"rotation {info['order']}",
                f"{r[0]:.1f}  {r[1]:.1f}  {r[2]:.1f} deg",
                "Local rotation (relative to the parent) at this frame, as Euler angles in the file's channel order",
            )
        )
    if info["quaternion"] is not None:
        q = info["quaternion"]
        rows.append(("quaternion", f"{q[0]:.3f} {q[1]:.3f} {q[2]:.3f} {q[3]:.3f}", "The same rotation as (w, x, y, z)"))
    w = info["world_m"]
    rows.append(("world", f"{w[0]:+.3f} {w[1]:+.3f} {w[2]:+.3f} m", "Position in the editor's world (x, y up, z), m"))
    p = info["file"]
    rows.append(("in file", f"{p[0]:.2f} {p[1]:.2f} {p[2]:.2f} {info['unit']}", "Position in the file's own units"))
    flags = imgui.TableFlags_.sizing_fixed_fit | imgui.TableFlags_.row_bg
    if imgui.begin_table("##joint", 2, flags):
        for name, value, what in rows:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_disabled(name)
            tip(what)
            imgui.table_next_column()
            imgui.text(value)
            tip(what)
        imgui.end_table()
    _, state.view.trail = imgui.checkbox("Trail", state.view.trail)
    tip(f"Draw the joint's path {state.view.trail_seconds:g} s before and after now (bright behind, faint ahead)")


def show(state: AppState) -> None:
    v = state.view
    _dials(state)
    imgui.text("Display")
    imgui.same_line()
    if imgui.radio_button("Stick figure", v.mode == "stick"):
        v.mode = "stick"
    tip("Bones and joints", "points")
    imgui.same_line()
    if imgui.radio_button("Points", v.mode == "points"):
        v.mode = "points"
    tip("Joints as points with their numbers (hover one for its name)", "points")
    imgui.separator()
    _actors(state)
    _joint(state)
    imgui.separator()
    if imgui.small_button("Keyboard shortcuts (F1)"):
        v.help_open = True
    tip("Every key and mouse gesture", "help")
