"""Foot slide: each actor's slide on the original's contacts as a small table (and what IK
changed, when B shows a corrected result), a curve of slide per frame with the original's
level and the playhead, and the worst contacts (click one to go to it). The IK toggle is
there only while B shows a compression result."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from ..footslide_view import Analysis
from ..state import Actor, AppState
from . import plots
from .bin import elide_middle
from .tips import tip

LEVEL = (0.75, 0.55, 1.0)  # the original's level: a colour neither actor nor the playhead has
TERMS = {
    "slide": "Slide per contact-frame (cm): how far the planted feet move over the ground, summed over "
    "every contact, divided by the contact-frames (one foot joint planted during one frame). "
    "Contacts are the original's, so a clip and its decoded or corrected versions are measured alike",
    "skating": "Skating (cm/s): the feet's speed over the ground weighted by how near the floor they are "
    "(full weight on it, none from 2.5 cm up), averaged over feet and frames, as the motion synthesis "
    "literature measures it",
    "contacts": "Contacts: how many times a foot or toe joint is planted (from the original)",
    "ik": "What the IK correction changed on B: corrected minus decoded",
    "actor": "Whose contact: A or B",
    "frames": "The contact's first and last frame",
    "joint": "The foot or toe joint in contact",
    "slid": "How far the joint moved over the ground during the contact (cm)",
    "clip": "The clip each actor shows; B's slide is measured on the original's contacts",
}
Row = tuple[str, Actor, Analysis]  # an actor with something to measure: its label and analysis


def _header(name: str, term: str) -> None:
    imgui.table_next_column()
    imgui.table_header(name)
    tip(TERMS[term])


def _table(state: AppState, rows: list[Row], ik_change: tuple[float, float] | None) -> None:
    flags = imgui.TableFlags_.row_bg | imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.sizing_fixed_fit
    if not imgui.begin_table("##slide", 3, flags):
        return
    imgui.table_setup_column("actor", imgui.TableColumnFlags_.width_stretch)
    for name in ("slide", "skating"):
        imgui.table_setup_column(name)
    imgui.table_next_row(imgui.TableRowFlags_.headers)
    _header("actor", "clip")
    _header("slide cm/contact-frame", "slide")
    _header("skating cm/s", "skating")
    for label, actor, an in rows:
        assert actor.item is not None  # an actor with an analysis shows a clip
        rep = an.report
        imgui.table_next_row()
        imgui.table_next_column()
        imgui.text_colored(imgui.ImVec4(*actor.color, 1.0), label)
        tip(f"{label}: {actor.item.name}")
        imgui.table_next_column()
        imgui.text(f"{rep.cm_per_contact_frame:.4f}")
        tip(TERMS["slide"])
        imgui.table_next_column()
        imgui.text(f"{rep.skating_cm_s:.2f}")
        tip(TERMS["skating"])
    if ik_change is not None:
        d_slide, d_skate = ik_change
        imgui.table_next_row()
        imgui.table_next_column()
        imgui.text("IK change")
        tip(TERMS["ik"])
        imgui.table_next_column()
        imgui.text(f"{d_slide:+.4f}")
        tip(TERMS["ik"])
        imgui.table_next_column()
        imgui.text(f"{d_skate:+.2f}")
        tip(TERMS["ik"])
    imgui.end_table()
    for label, actor, an in rows:  # which clip the figures belong to
        assert actor.item is not None
        imgui.text_colored(imgui.ImVec4(*actor.color, 1.0), label)
        imgui.same_line()
        contacts = f"  {len(an.report.contacts)} contacts"
        room = imgui.get_content_region_avail().x - imgui.calc_text_size(contacts).x
        imgui.text_disabled(elide_middle(actor.item.name, room) + contacts)
        tip(f"{label} shows {actor.item.name}. {TERMS['contacts']}")


def show(state: AppState) -> None:
    fs = state.footslide
    b = state.actors["B"]
    r = state.result_for(b)
    _, fs.show_overlay = imgui.checkbox("Contacts in the viewport", fs.show_overlay)
    tip("Rings under the planted feet, and the trail of how far each has slid in its contact (red at 2 cm)")
    if r is not None:
        changed, fs.ik_on_b = imgui.checkbox("IK correction on B", fs.ik_on_b)
        tip("B shows the result with its feet pulled back to where the original planted them (CCD IK)")
        if changed:
            state.poll_jobs()
        if fs.busy or fs.message:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_disabled(fs.message)
            imgui.pop_text_wrap_pos()
    else:
        imgui.text_disabled("IK correction: for a compression result on B")
        tip("Compress a clip and show the result on B to correct its feet with IK")
    rows: list[Row] = []
    for label in ("A", "B"):
        actor = state.actors[label]
        an = state.slide_analysis(actor)
        if an is not None:
            rows.append((label, actor, an))
    if not rows:
        imgui.text_disabled("No clip with feet on A or B.")
        return
    ik_change = None
    if r is not None and fs.ik_on_b and b.motion is fs.repaired(r.decoded):
        after = state.slide_analysis(b).report
        before = fs.analysis(r.decoded, r.source).report
        ik_change = (
            after.cm_per_contact_frame - before.cm_per_contact_frame,
            after.skating_cm_s - before.skating_cm_s,
        )
    _table(state, rows, ik_change)
    _plot(state, rows)
    _worst(state, rows)


def _plot(state: AppState, rows: list[Row]) -> None:
    curves = [(label, actor, an.report.per_frame_cm) for label, actor, an in rows]
    original = next((an for label, actor, an in rows if state.result_for(actor) is None), None)
    level = float(np.mean(original.report.per_frame_cm)) if original is not None else None
    top = plots.top_of(*(float(c.max()) for _, _, c in curves), level)
    if plots.begin("Slide per frame (cm)", "slide", top):
        for label, actor, c in curves:
            plots.curve(f"slide {label}", c, actor.color)
        if level is not None and state.result_for(state.actors["B"]) is not None:
            plots.level("original", level, LEVEL, "orig. mean")
        ref = rows[0][1]
        plots.playhead(ref.frame_at(state.playback.time))
        f = plots.frame_under_mouse(ref.motion.n_frames)
        if f is not None:
            state.set_frame(f, ref)
            state.playback.playing = False
        plots.end("slide")
    tip(
        "Horizontal travel of the planted feet at each frame (cm), A orange, B blue; the violet line is "
        "the original's mean. Click or drag to go to a frame; drag the bottom edge to make it taller"
    )


def _worst(state: AppState, rows: list[Row]) -> None:
    imgui.separator_text("Worst contacts")
    tip("The contacts that slid most; click one to go to its first frame")
    flags = imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg | imgui.TableFlags_.sizing_fixed_fit
    if not imgui.begin_table("worst", 4, flags):
        return
    imgui.table_setup_column("actor")
    imgui.table_setup_column("frames")
    imgui.table_setup_column("joint", imgui.TableColumnFlags_.width_stretch)
    imgui.table_setup_column("slid cm")
    imgui.table_next_row(imgui.TableRowFlags_.headers)
    _header("actor", "actor")
    _header("frames", "frames")
    _header("joint", "joint")
    _header("slid cm", "slid")
    for label, actor, an in rows:
        for i, w in enumerate(an.report.worst(6)):
            imgui.table_next_row()
            imgui.table_next_column()
            if imgui.selectable(f"{label}##worst{label}{i}", False, imgui.SelectableFlags_.span_all_columns)[0]:
                state.set_frame(w.start, actor)
                state.playback.playing = False
            tip(f"{w.name} of {label}, frames {w.start}-{w.stop - 1}: slid {w.travel_cm:.2f} cm; click to go there")
            imgui.table_next_column()
            imgui.text(f"{w.start}-{w.stop - 1}")
            imgui.table_next_column()
            imgui.text(w.name)
            imgui.table_next_column()
            imgui.text(f"{w.travel_cm:.2f}")
    imgui.end_table()
