"""Clip Bin: the loaded clips with their metadata; show one on A or B; remove it.
A file that failed to load stays listed with its error."""

from __future__ import annotations

from imgui_bundle import imgui

from core.clip import Clip

from ..state import AppState
from .timeline import PAYLOAD

ERROR_COLOR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
MARK_COLOR = imgui.ImVec4(1.0, 1.0, 0.3, 1.0)
NOTE_COLOR = imgui.ImVec4(0.95, 0.8, 0.45, 1.0)


def show(state: AppState, actions) -> None:
    if imgui.button("Open..."):
        actions.open_dialog()
    imgui.same_line()
    if imgui.button("Demo clips"):
        actions.load_demos()
    imgui.separator()
    if not state.bin:
        imgui.text_disabled("No clips. Open a BVH, ASE, TRC or C3D file,\nor drop files on the window.")
        return
    remove = None
    for i, item in enumerate(state.bin):
        imgui.push_id(f"bin{i}")
        shown = [k for k, a in state.actors.items() if a.item is item]
        label = f"{item.name}" + (f"  [{'/'.join(shown)}]" if shown else "")
        if item.ok:
            clicked, _ = imgui.selectable(f"{label}###sel", state.bin_selection == i)
            if clicked:
                state.bin_selection = i
            if imgui.begin_drag_drop_source():
                imgui.set_drag_drop_payload_py_id(PAYLOAD, i)
                imgui.text(f"{item.name}: drop on the timeline's track to add a cut")
                imgui.end_drag_drop_source()
            marks = state.edit.marks.get(id(item))
            if marks and any(m is not None for m in marks):
                a, b = ("-" if m is None else str(m) for m in marks)
                imgui.text_colored(MARK_COLOR, f"in {a}  out {b}")
            s = item.summary()
            imgui.text_disabled(f"{s['format']}  {s['joints']} {s['points']}  {s['frames']} frames")
            imgui.text_disabled(f"{s['fps']:g} fps  {s['duration']:.2f} s  unit {s['unit']}")
            # what the reader forgave or assumed (seam info shows the same notes)
            imgui.push_text_wrap_pos(0.0)
            for note in s["notes"]:
                imgui.text_colored(NOTE_COLOR, f"note: {note}")
            imgui.pop_text_wrap_pos()
            if imgui.small_button(f"A##bin{i}"):
                state.assign(item, "A")
            imgui.same_line()
            if imgui.small_button(f"B##bin{i}"):
                state.assign(item, "B")
                state.edit.worker.compare = False  # B previews this clip, not the direct twin
            imgui.same_line()
            if isinstance(item.motion, Clip):
                if imgui.small_button(f"Append##bin{i}"):
                    state.add_cut(item)
                if imgui.is_item_hovered():
                    imgui.set_tooltip("Add this clip to the end of the sequence: its I/O marks, or all of it")
                imgui.same_line()
        else:
            imgui.text_colored(ERROR_COLOR, f"{item.name}: not loaded")
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(ERROR_COLOR, item.error or "")
            imgui.pop_text_wrap_pos()
        if imgui.small_button(f"Remove##bin{i}"):
            remove = item
        imgui.separator()
        imgui.pop_id()
    if remove is not None:
        state.remove(remove)
