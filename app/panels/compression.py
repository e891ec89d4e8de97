"""Compression preview: pick a clip, a codec and a bound, compress (in a worker thread).
Each result is a bin item of its own, listed here to be compared; the one selected shows
its figures and a curve of the error per frame, and goes on actor B (over the original on
A) when "Show on B" is on; turning it off gives B back what it showed before."""

from __future__ import annotations

from imgui_bundle import imgui

from core.clip import Clip

from ..state import AppState
from . import plots
from .bin import elide_middle
from .tips import tip

CURVE = (0.55, 0.85, 0.45)  # the error curve; the joints' colours go green to red too
BOUND = (1.0, 0.35, 0.3)

TERMS = {
    "size": "Bytes of the compressed .seamz file (container, side information and all)",
    "ratio": "Raw size over compressed size: the animated tracks as float32 (a quaternion per rotated "
    "joint, a vector per translated one, every frame) over the file's bytes",
    "bits": "Bits per joint-sample: the file's bits over (joints with channels x frames); "
    "one joint's raw float32 quaternion is 128 bits",
    "max": "The largest error at any joint of any frame, measured as ACL measures it: the distance "
    "(cm) of virtual vertices 3 cm from each joint, End Sites included",
    "p99": "p99: 99% of all joint-frames have an error at or below this (the 99th percentile)",
    "encode": "Time the encoder took in the worker thread",
}


def _figures(r) -> None:
    rows = [
        ("size", "size", f"{r.size.compressed_bytes:,} bytes"),
        ("ratio", "ratio", f"{r.size.ratio:.2f} : 1"),
        ("bits", "bits per joint-sample", f"{r.size.bits_per_joint_sample:.2f}"),
        ("max", "max error", f"{r.error.max:.4f} cm"),
        ("p99", "p99 error", f"{r.error.p99:.4f} cm"),
        ("encode", "encoding", f"{r.encode_s:.1f} s"),
    ]
    if imgui.begin_table("##figures", 2, imgui.TableFlags_.sizing_stretch_prop | imgui.TableFlags_.row_bg):
        for key, name, value in rows:
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.text_disabled(name)
            tip(TERMS[key])
            imgui.table_next_column()
            imgui.text(value)
            tip(TERMS[key])
        imgui.end_table()


def _results(state: AppState) -> None:
    cp = state.compression
    items = state.previews()
    imgui.separator_text(f"Results ({len(items)})")
    if not items:
        imgui.text_disabled("None yet: each compression adds one here and to the bin.")
        return
    flags = imgui.TableFlags_.row_bg | imgui.TableFlags_.sizing_fixed_fit | imgui.TableFlags_.borders_inner_h
    if not imgui.begin_table("##results", 4, flags):
        return
    imgui.table_setup_column("result", imgui.TableColumnFlags_.width_stretch)
    imgui.table_setup_column("ratio")
    imgui.table_setup_column("max cm")
    imgui.table_setup_column("")
    imgui.table_next_row(imgui.TableRowFlags_.headers)
    for name, what in (
        ("result", "Each compression's result (a bin item too); click one for its figures"),
        ("ratio", TERMS["ratio"]),
        ("max cm", TERMS["max"]),
        ("##remove", "Remove the result"),
    ):
        imgui.table_next_column()
        imgui.table_header(name)
        tip(what)
    remove = None
    for k, item in enumerate(items):
        r = item.preview
        assert r is not None  # state.previews(): the items with a result
        imgui.table_next_row()
        imgui.table_next_column()
        label = elide_middle(item.name, imgui.get_content_region_avail().x)
        if imgui.selectable(f"{label}###res{k}", cp.current is item)[0]:
            cp.current = item
            if state.result_for(state.actors["B"]) is not None:
                state.show_preview(item)  # B was showing a result: now this one
        tip(f"{item.name}\nof {r.source.name}; click to see its figures")
        imgui.table_next_column()
        imgui.text(f"{r.size.ratio:.1f}:1")
        tip(TERMS["ratio"])
        imgui.table_next_column()
        imgui.text(f"{r.error.max:.3f}")
        tip(TERMS["max"])
        imgui.table_next_column()
        if imgui.small_button(f"x##res{k}"):
            remove = item
        tip(f"Remove {item.name} (from the bin too)")
    imgui.end_table()
    if remove is not None:
        state.remove(remove)


def show(state: AppState, actions=None) -> None:
    cp = state.compression
    clips = [i for i in state.bin if i.ok and isinstance(i.motion, Clip) and not i.derived]
    if not clips:
        imgui.text_disabled("Open a BVH or ASE clip to compress it.")
        _results(state)
        return
    if cp.item not in clips:  # what A shows, by default
        a = state.actors["A"].item
        cp.item = a if a in clips else clips[0]
    names = [i.name for i in clips]
    imgui.align_text_to_frame_padding()
    imgui.text("Clip")
    imgui.same_line(60)
    imgui.set_next_item_width(-1)
    changed, current = imgui.combo("##clip", clips.index(cp.item), names)
    if changed:
        cp.item = clips[current]
    tip("The clip to compress")
    imgui.text("Codec")
    imgui.same_line(60)
    if imgui.radio_button("Seam", cp.codec == "seam"):
        cp.codec = "seam"
    tip("Seam's codec: no joint of any frame moves more than the bound")
    imgui.same_line()
    if imgui.radio_button("Seed (thesis)", cp.codec == "seed"):
        cp.codec = "seed"
    tip("The thesis' codec: every 4th frame, Squad in between, 16-bit values (no bound)")
    if cp.codec == "seam":
        imgui.align_text_to_frame_padding()
        imgui.text("Bound")
        imgui.same_line(60)
        imgui.set_next_item_width(-30)
        _, cp.bound_cm = imgui.slider_float(
            "cm##bound", cp.bound_cm, 0.001, 2.0, "%.3f", imgui.SliderFlags_.logarithmic
        )
        tip("Max error (cm) allowed at any joint of any frame; Ctrl+click to type it")
    _, cp.overlay = imgui.checkbox("Overlay B on A", cp.overlay)
    tip("Put the result on B right over the original on A (else B stays where it is)")
    imgui.begin_disabled(cp.running)
    if imgui.button("Compress"):
        cp.start(cp.item)
        state.status = f"Compressing {cp.item.name}..."
    imgui.end_disabled()
    tip("Encode the clip in the background; the result goes into the bin and the list below")
    imgui.same_line()
    imgui.progress_bar(cp.progress if cp.running else 0.0, imgui.ImVec2(-1, 0), cp.message if cp.running else "")
    tip("Encoding progress")
    if cp.message.startswith("compression failed"):
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(imgui.ImVec4(1.0, 0.45, 0.4, 1.0), cp.message)
        imgui.pop_text_wrap_pos()
    _results(state)
    item = cp.current
    if item is None or all(i is not item for i in state.bin):
        cp.current = None
        return
    r = item.preview
    b = state.actors["B"]
    on_b = state.result_for(b) is r
    if imgui.checkbox("Show on B", on_b)[0]:
        if on_b:
            state.hide_preview()
        else:
            state.show_preview(item)
    tip("B shows this result over the original on A; off: B gets back its clip and place")
    imgui.same_line()
    if imgui.button("Save .seamz...") and actions is not None:
        actions.save_seamz(item)
    tip("Write this result as a .seamz file (the compressed clip Seam reads back and decompresses)")
    imgui.separator_text(elide_middle(item.name, imgui.get_content_region_avail().x - 20))
    imgui.text_disabled(f"of {r.source.name}, {r.codec}" + (f", bound {r.bound_cm:g} cm" if r.bound_cm else ""))
    _figures(r)
    _error_plot(state, r)


def _error_plot(state: AppState, r) -> None:
    per_frame = r.error.per_frame
    n = len(per_frame)
    top = plots.top_of(float(per_frame.max()), r.bound_cm)
    if plots.begin("Max error per frame (cm)", "err", top):
        plots.curve("max error", per_frame, CURVE)
        if r.bound_cm:
            plots.level("bound", r.bound_cm, BOUND, "bound")
        shows = [a for a in state.actors.values() if a.motion is not None and state.result_for(a) is r]
        shows += [a for a in state.actors.values() if a.motion is r.source]
        ref = shows[0] if shows else state.reference_actor()
        if ref is not None:
            plots.playhead(ref.frame_at(state.playback.time))
            f = plots.frame_under_mouse(n)
            if f is not None:
                state.set_frame(f, ref)
                state.playback.playing = False
        plots.end("err")
    tip(
        "The largest joint error of each frame; the red line is the bound. Click or drag to go to a frame; "
        "drag the bottom edge to make it taller"
    )
