"""Compression preview (in the Inspector): pick a clip, a codec and a bound; the decoded
clip plays on actor B with its joints coloured by their error; a curve of the error per
frame, with the playhead. Encoding runs in a worker thread."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from core.clip import Clip

from ..state import AppState


def show(state: AppState) -> None:
    cp = state.compression
    clips = [i for i in state.bin if i.ok and isinstance(i.motion, Clip) and not i.derived]
    if not clips:
        imgui.text_disabled("Open a BVH or ASE clip to compress it.")
        return
    names = [i.name for i in clips]
    current = clips.index(cp.item) if cp.item in clips else 0
    imgui.set_next_item_width(-1)
    changed, current = imgui.combo("##clip", current, names)
    item = clips[current]
    if changed:
        cp.item = item
    if imgui.radio_button("Seam", cp.codec == "seam"):
        cp.codec = "seam"
    imgui.same_line()
    if imgui.radio_button("Seed (thesis)", cp.codec == "seed"):
        cp.codec = "seed"
    if cp.codec == "seam":
        imgui.set_next_item_width(140)
        _, cp.bound_cm = imgui.slider_float(
            "Max error (cm)", cp.bound_cm, 0.001, 2.0, "%.3f", imgui.SliderFlags_.logarithmic
        )
    _, cp.overlay = imgui.checkbox("Overlay B on A", cp.overlay)
    imgui.begin_disabled(cp.running)
    if imgui.button("Compress"):
        cp.start(item)
        state.status = f"Compressing {item.name}..."
    imgui.end_disabled()
    imgui.same_line()
    imgui.progress_bar(
        cp.progress if cp.running or cp.result else 0.0,
        imgui.ImVec2(-1, 0),
        "encoding..." if cp.running else (cp.message or ""),
    )
    r = cp.result
    if r is None:
        return
    imgui.text(f"{r.size.compressed_bytes:,} bytes, {r.size.ratio:.2f}:1")
    imgui.text(f"{r.size.bits_per_joint_sample:.2f} bits per joint-sample")
    imgui.text(f"max error {r.error.max:.4f} cm (p99 {r.error.p99:.4f})")
    per_frame = r.error.per_frame.astype(np.float64)
    if implot.begin_plot("Max error per frame (cm)", imgui.ImVec2(-1, 130), implot.Flags_.no_legend):
        implot.setup_axes("frame", "cm", implot.AxisFlags_.auto_fit, implot.AxisFlags_.auto_fit)
        implot.plot_line("max error", per_frame)
        if r.bound_cm:
            spec = implot.Spec()
            spec.flags = implot.InfLinesFlags_.horizontal
            implot.plot_inf_lines("bound", np.array([r.bound_cm]), spec)
        b = state.actors["B"]
        if b.item is not None and b.item.motion is r.decoded:
            implot.plot_inf_lines("playhead", np.array([float(b.frame_at(state.playback.time))]))
        implot.end_plot()
