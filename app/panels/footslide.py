"""Foot slide: each actor's slide on the original's contacts (cm per contact-frame, skating),
an IK-correction toggle for the decoded actor, a curve of slide per frame with the playhead,
and the worst contacts (click one to go to it)."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from ..state import AppState


def show(state: AppState) -> None:
    fs = state.footslide
    r = state.compression.result
    b = state.actors["B"]
    decoded_on_b = (
        r is not None and b.motion is not None and any(b.motion is m for m in (r.decoded, fs.repaired(r.decoded)))
    )
    _, fs.show_overlay = imgui.checkbox("Contacts and trails in the viewport", fs.show_overlay)
    imgui.begin_disabled(not decoded_on_b)
    changed, fs.ik_on_b = imgui.checkbox("IK correction on B", fs.ik_on_b)
    imgui.end_disabled()
    if changed:
        state.poll_jobs()
    if not decoded_on_b:
        imgui.same_line()
        imgui.text_disabled("(compress a clip first)")
    if fs.busy or fs.message:
        imgui.text_disabled(fs.message)
    rows = []
    for label in ("A", "B"):
        actor = state.actors[label]
        an = state.slide_analysis(actor)
        if an is None:
            continue
        rep = an.report
        col = imgui.ImVec4(*actor.color, 1.0)
        imgui.text_colored(col, f"{label}")
        imgui.same_line()
        imgui.text(
            f"{rep.cm_per_contact_frame:.4f} cm per contact-frame, skating {rep.skating_cm_s:.2f} cm/s, "
            f"{len(rep.contacts)} contacts"
        )
        rows.append((label, actor, an))
    if not rows:
        imgui.text_disabled("No clip with feet on A or B.")
        return
    if implot.begin_plot("Slide per frame (cm)", imgui.ImVec2(-1, 130), implot.Flags_.no_legend):
        implot.setup_axes("frame", "cm", implot.AxisFlags_.auto_fit, implot.AxisFlags_.auto_fit)
        for label, actor, an in rows:
            spec = implot.Spec()
            spec.line_color = imgui.ImVec4(*actor.color, 1.0)
            implot.plot_line(f"slide {label}", an.report.per_frame_cm.astype(np.float64), spec=spec)
        ref = rows[0][1]
        implot.plot_inf_lines("playhead", np.array([float(ref.frame_at(state.playback.time))]))
        implot.end_plot()
    imgui.text("Worst contacts (click to go there)")
    if imgui.begin_table("worst", 4, imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg):
        for name in ("actor", "frame", "joint", "cm"):
            imgui.table_setup_column(name)
        imgui.table_headers_row()
        for label, actor, an in rows:
            for i, w in enumerate(an.report.worst(6)):
                imgui.table_next_row()
                imgui.table_next_column()
                if imgui.selectable(f"{label}##worst{label}{i}", False, imgui.SelectableFlags_.span_all_columns)[0]:
                    state.set_frame(w.start, actor)
                    state.playback.playing = False
                imgui.table_next_column()
                imgui.text(f"{w.start}-{w.stop - 1}")
                imgui.table_next_column()
                imgui.text(w.name)
                imgui.table_next_column()
                imgui.text(f"{w.travel_cm:.2f}")
        imgui.end_table()
