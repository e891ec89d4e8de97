"""Every key and mouse gesture of the editor in one list, and the tooltip helper.

The Help overlay (F1) lists SHORTCUTS and every tooltip quotes its key from it, so what
the overlay says and what a control says cannot drift apart."""

from __future__ import annotations

from dataclasses import dataclass

from imgui_bundle import imgui

ANYWHERE = "Anywhere (not while typing in a text field)"
VIEWPORT = "In the viewport (mouse over it, or it has focus)"
MOUSE = "Mouse in the viewport"


@dataclass(frozen=True)
class Shortcut:
    keys: str
    what: str
    where: str


SHORTCUTS = {
    "play": Shortcut("Space", "play / pause", ANYWHERE),
    "step_back": Shortcut("Left", "one frame back (with Shift: 10 frames)", ANYWHERE),
    "step_forward": Shortcut("Right", "one frame forward (with Shift: 10 frames)", ANYWHERE),
    "start": Shortcut("Home", "go to the first frame", ANYWHERE),
    "end": Shortcut("End", "go to the last frame", ANYWHERE),
    "open": Shortcut("Ctrl+O", "open capture files", ANYWHERE),
    "open_project": Shortcut("Ctrl+Shift+O", "open a project", ANYWHERE),
    "save": Shortcut("Ctrl+S", "save the project (Ctrl+Shift+S: save as)", ANYWHERE),
    "new": Shortcut("Ctrl+N", "a new, empty project (asks first about unsaved changes)", ANYWHERE),
    "quit": Shortcut("Ctrl+Q", "quit (asks first about unsaved changes: Enter saves, Esc cancels)", ANYWHERE),
    "export": Shortcut("Ctrl+E", "export the sequence as BVH", ANYWHERE),
    "undo": Shortcut("Ctrl+Z", "undo the last edit of the sequence", ANYWHERE),
    "redo": Shortcut("Ctrl+Shift+Z or Ctrl+Y", "redo", ANYWHERE),
    "mark_in": Shortcut("I", "mark the selected bin clip's in point (mouse away from the viewport)", ANYWHERE),
    "mark_out": Shortcut("O", "mark its out point (mouse away from the viewport)", ANYWHERE),
    "delete": Shortcut("Delete", "delete the selected cut (mouse away from the viewport)", ANYWHERE),
    "snap": Shortcut("Ctrl + drag a cut's end", "snap it to a foot landing or lifting", ANYWHERE),
    "match_snap": Shortcut("M", "move the selected transition's cut to its best match within 1 s", ANYWHERE),
    "timeline_zoom": Shortcut(
        "wheel over the timeline",
        "zoom it around the mouse (Shift+wheel or Ctrl+wheel: scroll, as in Blender)",
        ANYWHERE,
    ),
    "timeline_move": Shortcut("drag a cut's block", "move the cut to another place in the sequence", ANYWHERE),
    "help": Shortcut("F1 or ?", "show this list of keys", ANYWHERE),
    "follow": Shortcut("C", "follow the selected actors on / off", VIEWPORT),
    "frame": Shortcut("F", "frame the selected actors' pose now, and follow them again", VIEWPORT),
    "front": Shortcut("1", "front view, from +Z (numpad 1 too; Ctrl+1: back)", VIEWPORT),
    "side": Shortcut("3", "side view, from +X (numpad 3 too; Ctrl+3: other side)", VIEWPORT),
    "top": Shortcut("7", "top view (numpad 7 too)", VIEWPORT),
    "floor": Shortcut("G", "floor grid on / off", VIEWPORT),
    "points": Shortcut("N", "stick figure / numbered points", VIEWPORT),
    "move": Shortcut("I J K L", "move the selected actors away, left, towards, right of the camera", VIEWPORT),
    "pan_keys": Shortcut("W A S D", "move the camera over the ground (pauses following)", VIEWPORT),
    "dolly": Shortcut("Up / Down", "dolly in / out", VIEWPORT),
    "unpick": Shortcut("Esc", "let go of the inspected joint", VIEWPORT),
    "orbit": Shortcut("right-drag or middle-drag", "orbit the camera (200 pixels: about 45 degrees)", MOUSE),
    "pan": Shortcut("Shift + right- or middle-drag", "pan the camera (pauses following)", MOUSE),
    "zoom": Shortcut("wheel", "zoom (the lens' field of view)", MOUSE),
    "hover": Shortcut("hover a joint", "its name and number", MOUSE),
    "pick": Shortcut("click a joint", "inspect it: name, parent, rotation, position, trail", MOUSE),
}

GROUPS = (ANYWHERE, VIEWPORT, MOUSE)

# the text of the tooltip shown in the last frame, for tests
last_shown: list[str] = [""]


def keys(name: str) -> str:
    return SHORTCUTS[name].keys


def tip(text: str, shortcut: str | None = None) -> None:
    """A tooltip on the last item: `text`, then the key that does the same."""
    if imgui.is_item_hovered(imgui.HoveredFlags_.for_tooltip | imgui.HoveredFlags_.allow_when_disabled):
        full = f"{text}  ({keys(shortcut)})" if shortcut else text
        show(full)


def show(text: str) -> None:
    """A tooltip now, wrapped to a readable width."""
    imgui.begin_tooltip()
    imgui.push_text_wrap_pos(imgui.get_font_size() * 28)
    imgui.text_unformatted(text)
    imgui.pop_text_wrap_pos()
    imgui.end_tooltip()
    last_shown[0] = text
