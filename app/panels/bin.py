"""Clip Bin: the loaded clips with their metadata (their rig family too, the body-part map
in its tooltip); show one on A or B; remove it. A file that failed to load stays listed
with its error, to be read again (Retry) or removed. Long names are shortened in the
middle; the full path is in the tooltip."""

from __future__ import annotations

from imgui_bundle import imgui

from core.clip import Clip, Markers

from ..state import AppState, BinItem
from .timeline import PAYLOAD
from .tips import tip

ERROR_COLOR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
MARK_COLOR = imgui.ImVec4(1.0, 1.0, 0.3, 1.0)
NOTE_COLOR = imgui.ImVec4(0.95, 0.8, 0.45, 1.0)
UNIT_TEXT = {
    "mm": "millimetres",
    "cm": "centimetres",
    "m": "metres",
    "inch": "inches",
    "CMU": "the CMU conversions' unit, 1/0.45 inch",
}


def elide_middle(text: str, width: float) -> str:
    """`text`, with its middle replaced by "..." if it is wider than `width` pixels."""
    if imgui.calc_text_size(text).x <= width:
        return text
    lo, hi = 0, len(text)
    while lo < hi:  # the most characters kept that fit
        mid = (lo + hi + 1) // 2
        head = (mid + 1) // 2
        cut = text[:head] + "..." + text[len(text) - (mid - head) :]
        if imgui.calc_text_size(cut).x <= width:
            lo = mid
        else:
            hi = mid - 1
    head = (lo + 1) // 2
    return text[:head] + "..." + text[len(text) - (lo - head) :]


def _summary(item: BinItem) -> tuple[str, str, str]:
    s = item.summary()
    m = item.motion
    assert m is not None  # the bin sums up the items that loaded
    if isinstance(m, Markers):
        count = f"{s['joints']} markers"
        detail = f"{s['joints']} markers, no skeleton"
    else:
        ends = len(m.skeleton.end_sites)
        count = f"{s['joints']} joints"
        detail = f"{s['joints']} joints: {s['joints'] - ends} with channels and {ends} End Sites"
    line1 = f"{s['format']}  {count}  {s['frames']} frames"
    line2 = f"{s['fps']:g} fps  {s['duration']:.2f} s  unit {s['unit']}"
    full = (
        f"{item.path or item.name + ' (made in the editor)'}\n{detail}; {s['frames']} frames at "
        f"{s['fps']:g} fps, {s['duration']:.2f} s\nunit {s['unit']}: {UNIT_TEXT.get(s['unit'], s['unit'])}, "
        f"{m.cm_per_unit:.4g} cm"
    )
    return line1, line2, full


def show(state: AppState, actions) -> None:
    if imgui.button("Open..."):
        actions.open_dialog()
    tip("Open BVH, ASE or TRC files (or drop them on the window)", "open")
    imgui.same_line()
    if imgui.button("Demo clips"):
        actions.load_demos()
    tip("Add the two demo clips Seam makes itself, and show them on A and B")
    imgui.separator()
    if not state.bin:
        imgui.text_disabled("No clips. Open a BVH, ASE, TRC or C3D file,\nor drop files on the window.")
        return
    remove = None
    avail = imgui.get_content_region_avail().x
    for i, item in enumerate(state.bin):
        imgui.push_id(f"bin{i}")
        shown = [k for k, a in state.actors.items() if a.item is item]
        tag = f"  [{'/'.join(shown)}]" if shown else ""
        name = elide_middle(item.name, avail - imgui.calc_text_size(tag).x - 4) + tag
        if item.ok:
            line1, line2, full = _summary(item)
            clicked, _ = imgui.selectable(f"{name}###sel", state.bin_selection == i)
            if clicked:
                state.bin_selection = i
            tip(full)
            if imgui.begin_drag_drop_source():
                imgui.set_drag_drop_payload_py_id(PAYLOAD, i)
                imgui.text(f"{item.name}: drop on the timeline's track to add a cut")
                imgui.end_drag_drop_source()
            marks = state.edit.marks.get(id(item))
            if marks and any(m is not None for m in marks):
                a, b = ("-" if m is None else str(m) for m in marks)
                imgui.text_colored(MARK_COLOR, f"in {a}  out {b}")
                tip("The in and out points marked with I and O: Append and dropping on the track use them")
            imgui.text_disabled(line1)
            tip(full)
            imgui.text_disabled(line2)
            tip(full)
            rig = item.rig  # found once per clip (BinItem.rig), not every frame
            if rig is not None:  # no map is no fault of the file's: not in the notes' colour
                imgui.text_disabled(f"rig {rig.label}")
                tip(rig.tooltip())
            # what the reader forgave or assumed (seam info shows the same notes)
            imgui.push_text_wrap_pos(0.0)
            for note in item.summary()["notes"]:
                imgui.text_colored(NOTE_COLOR, f"note: {note}")
            imgui.pop_text_wrap_pos()
            if imgui.small_button(f"A##bin{i}"):
                state.assign(item, "A")
            tip(f"Show {item.name} on actor A (orange)")
            imgui.same_line()
            if imgui.small_button(f"B##bin{i}"):
                state.assign(item, "B")
                state.edit.worker.compare = False  # B previews this clip, not the direct twin
            tip(f"Show {item.name} on actor B (blue)")
            imgui.same_line()
            if isinstance(item.motion, Clip):
                if imgui.small_button(f"Append##bin{i}"):
                    state.add_cut(item)
                tip("Add this clip to the end of the sequence: its I/O marks, or all of it")
                imgui.same_line()
        else:
            imgui.text_colored(ERROR_COLOR, elide_middle(f"{item.name}: not loaded", avail))
            tip(item.path or item.name)
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(ERROR_COLOR, item.error or "")
            imgui.pop_text_wrap_pos()
            if imgui.small_button(f"Retry##bin{i}"):
                state.retry(item)
            tip("Read the file again (after putting it right, or back)")
            imgui.same_line()
            if imgui.small_button(f"Locate...##bin{i}"):
                state.locate_request = item
            tip("Point it at the file where it is now; its cuts come back, and the project keeps the new path")
            imgui.same_line()
        if imgui.small_button(f"Remove##bin{i}"):
            remove = item
        tip(f"Remove {item.name} from the bin (and from the actor showing it); the file stays")
        imgui.separator()
        imgui.pop_id()
    if remove is not None:
        state.remove(remove)
