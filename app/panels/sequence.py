"""Sequence: the inspector of the edit. For the selected cut, its frames and its place in
the order; for the selected transition, its mode, length (auto shows what was chosen),
the piece C it is made of with its seam distances and the alternatives to switch to, its
seam settings, its warnings (core.transition.warnings), and curves over it (seam
distance, foot skate, joint-velocity jump) against the cuts' own level. Also the motion
database, and B's direct comparison."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot
from imgui_bundle.implot import internal as implot_internal

from core.sequence import MODES
from core.transition.seams import SHAPES

from ..edit import DRAFT_AVERAGE
from ..state import AppState

WARN = imgui.ImVec4(1.0, 0.55, 0.35, 1.0)
ALARM = imgui.ImVec4(1.0, 0.25, 0.2, 1.0)  # a join's warnings: the red of their ticks on the track
MARGIN = 6  # frames of the cuts shown either side of a transition in its curves


def _tip(text: str) -> None:
    if imgui.is_item_hovered():
        imgui.set_tooltip(text)


def show(state: AppState, actions) -> None:
    ed = state.edit
    seq = ed.sequence
    r = ed.result
    rendered = ed.rendered
    if not seq.cuts:
        imgui.text_disabled("No sequence yet.")
        imgui.push_text_wrap_pos(0.0)
        imgui.text_disabled(
            "Drag clips from the Clip Bin onto the timeline's track, or select a clip and press "
            "Append (I and O mark its in and out points first)."
        )
        imgui.pop_text_wrap_pos()
        _database(state, actions)
        return
    frames = rendered.n_frames if rendered is not None else 0
    fps = rendered.clip.fps if rendered is not None and rendered.clip is not None else 0
    imgui.text(f"{len(seq.cuts)} cuts, {frames} frames" + (f" ({frames / fps:.1f} s)" if fps else ""))
    if ed.worker.busy:
        imgui.same_line()
        imgui.text_disabled("rendering...")
    if r is not None and r.error:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(WARN, r.error)
        imgui.pop_text_wrap_pos()
    if rendered is not None and rendered.notes:  # cuts of another rig, retargeted
        imgui.push_text_wrap_pos(0.0)
        for note in rendered.notes:
            imgui.text_disabled(note)
        imgui.pop_text_wrap_pos()
    changed, compare = imgui.checkbox("Compare: B plays it joined directly", ed.worker.compare)
    _tip("Actor B plays the same sequence with every transition a direct interpolation of the same length")
    if changed:
        ed.worker.compare = compare
        b = state.actors["B"]
        if compare and b.item is not state.direct_item:  # B is given back to the comparison
            b.item, b._cached = None, None
        state.render_sequence()
    if state.actors["A"].item is not state.sequence_item:
        imgui.same_line()
        if imgui.small_button("Show on A"):
            state.sequence_on_actors = True
            state._sequence_start = None
            state.poll_jobs()
            state._show_sequence()
    _database(state, actions)
    imgui.separator()
    sel = ed.selection
    if sel is None:
        imgui.text_disabled("Click a cut or a transition on the timeline to inspect it.")
    elif sel[0] == "cut" and sel[1] < len(seq.cuts):
        _cut(state, sel[1])
    elif sel[0] == "transition" and sel[1] < len(seq.transitions):
        _transition(state, sel[1])


def _database(state: AppState, actions) -> None:
    ed = state.edit
    if ed.database is not None:
        n = ed.database.n_frames
        imgui.text_disabled(f"database: {n:,} frames")
        _tip(ed.database_folder or "")
    elif state.jobs.busy("database"):
        imgui.text_disabled("database: reading...")
    elif any(t.mode in ("search", "graph") for t in ed.sequence.transitions):
        imgui.text_colored(WARN, "no database: search joins directly")
    else:
        imgui.text_disabled("no database (direct needs none)")
    imgui.same_line()
    if imgui.small_button("Database..."):
        actions.choose_database()
    _tip("The folder of capture files transition pieces are searched in (File > Motion database...)")
    if ed.database is not None:
        imgui.indent()
        for h in state.database_families():  # found once per database
            imgui.text_disabled(f"{h.family}: {h.frames:,} frames")
            mirrored = f", {h.mirrored:,} of them their left/right mirror" if h.mirrored else ""
            _tip(f"{h.frames:,} frames of the {h.family} rig family: {h.clips} clip(s){mirrored}")
        imgui.unindent()
    learned = any(t.mode == "learned" for t in ed.sequence.transitions)
    if ed.model is not None:
        s = ed.model.sizes
        imgui.text_disabled(f"model: {ed.model.n_joints} joints, {s.fps:g} fps")
        _tip(ed.model_path or "")
    elif state.jobs.busy("model"):
        imgui.text_disabled("model: reading...")
    elif learned:
        imgui.text_colored(WARN, "no model: learned joins directly")
    else:
        imgui.text_disabled("no model (only learned needs one)")
    imgui.same_line()
    if imgui.small_button("Model..."):
        actions.choose_model()
    _tip("The in-betweening model learned transitions use (File > In-betweening model...)")


def _cut(state: AppState, i: int) -> None:
    ed = state.edit
    seq = ed.sequence
    c = seq.cuts[i]
    item = state.bin[c.clip] if 0 <= c.clip < len(state.bin) else None
    imgui.text(f"Cut {i + 1}: {item.name if item is not None else 'missing clip'}")
    if item is None or not item.ok:
        imgui.text_colored(WARN, "its clip is missing: it is left out of the sequence")
    n = item.motion.n_frames if item is not None and item.motion is not None else c.end + 1
    imgui.set_next_item_width(110)
    ch_in, v_in = imgui.input_int("in", c.start, 1, 10, imgui.InputTextFlags_.enter_returns_true)
    _tip("The cut's first frame (of its clip); Enter to apply")
    imgui.same_line()
    imgui.set_next_item_width(110)
    ch_out, v_out = imgui.input_int("out", c.end, 1, 10, imgui.InputTextFlags_.enter_returns_true)
    _tip("The cut's last frame (kept); Enter to apply")
    if ch_in:
        state.edit_sequence(seq.with_cut(i, start=int(np.clip(v_in, 0, c.end))), "cut in")
    if ch_out:
        state.edit_sequence(seq.with_cut(i, end=int(np.clip(v_out, c.start, n - 1))), "cut out")
    imgui.text_disabled(f"{c.frames} frames of {n}")
    if imgui.button("Earlier") and i > 0:
        state.edit_sequence(seq.move(i, i - 1), "move cut")
        ed.selection = ("cut", i - 1)
    _tip("Move this cut one place earlier")
    imgui.same_line()
    if imgui.button("Later") and i < len(seq.cuts) - 1:
        state.edit_sequence(seq.move(i, i + 1), "move cut")
        ed.selection = ("cut", i + 1)
    _tip("Move this cut one place later")
    imgui.same_line()
    if imgui.button("Delete cut"):
        state.edit_sequence(seq.remove(i), "delete cut")
    _tip("Delete this cut and its transition (Delete)")


def _transition(state: AppState, i: int) -> None:
    ed = state.edit
    seq = ed.sequence
    t = seq.transitions[i]
    span = next((s for s in ed.rendered.transitions if s.index == i), None) if ed.rendered is not None else None
    up_to_date = ed.result is not None and ed.result.sequence == seq
    imgui.text(f"Transition {i + 1}")
    for k, m in enumerate(MODES):
        if k:
            imgui.same_line()
        if imgui.radio_button(m, t.mode == m) and t.mode != m:
            state.edit_sequence(seq.with_transition(i, mode=m), f"transition mode {m}")
    _tip(
        "direct: interpolate A's end into B's start; search: a piece of the database between them;\n"
        "graph: a path through the motion graph; learned: frames the in-betweening model makes\n"
        "(File > In-betweening model..., trained on your clips by seam train-inbetween)"
    )
    auto = t.length is None
    changed, auto_now = imgui.checkbox("auto length", auto)
    _tip("Let the best piece found choose the length")
    if changed:
        length = None if auto_now else (span.frames if span is not None else 30)
        state.edit_sequence(seq.with_transition(i, length=length, searched=length), "transition length")
    imgui.same_line()
    imgui.set_next_item_width(110)
    shown = t.length if t.length is not None else (span.frames if span is not None else 0)
    imgui.begin_disabled(auto)
    ch, v = imgui.input_int("frames##length", shown, 1, 5, imgui.InputTextFlags_.enter_returns_true)
    imgui.end_disabled()
    _tip("The transition's length in frames (or drag its right end on the timeline)")
    if ch and not auto:
        state.edit_sequence(seq.with_transition(i, length=max(1, v)), "transition length")
    if auto and span is not None:
        imgui.same_line()
        imgui.text_disabled(f"chosen: {span.frames}")
    if t.mode != "direct":
        stale = t.searched != t.length
        imgui.begin_disabled(not stale)
        if imgui.small_button("Search again"):
            state.edit_sequence(seq.with_transition(i, searched=t.length, pick=None), "search again")
        imgui.end_disabled()
        _tip(
            f"Pieces were searched for {'auto' if t.searched is None else t.searched} frames: "
            "search again for this length"
            if stale
            else "The pieces shown were searched for this length"
        )
    imgui.set_next_item_width(120)
    k = SHAPES.index(t.shape)
    ch, k2 = imgui.combo("seam", k, list(SHAPES))
    _tip("How the offsets at the seams are spread over the piece")
    if ch and k2 != k:
        state.edit_sequence(seq.with_transition(i, shape=SHAPES[k2]), "seam shape")
    ch, v = imgui.checkbox("alternate feet", t.foot_alternating)
    _tip("A leg that must step moves while the other foot stays planted, then the other way round")
    if ch:
        state.edit_sequence(seq.with_transition(i, foot_alternating=v), "foot alternation")
    imgui.same_line()
    ch, v = imgui.checkbox("foot lock", t.foot_lock)
    _tip("IK holds planted feet where they are planted and lifts moving ones clear of the floor")
    if ch:
        state.edit_sequence(seq.with_transition(i, foot_lock=v), "foot lock")
    if span is None:
        imgui.text_disabled("rendering..." if ed.worker.busy else "not rendered")
        return
    if not up_to_date or ed.result is None:
        imgui.text_disabled("(updating)")
    elif ed.result.draft:
        imgui.text_disabled(f"(while dragging: the best {DRAFT_AVERAGE} pieces averaged; all on release)")
    if span.mode != t.mode:
        imgui.text_colored(WARN, f"joined {span.mode}ly" if span.mode == "direct" else f"used {span.mode}")
    for n in span.notes:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(WARN, n)
        imgui.pop_text_wrap_pos()
    _warnings(state, span)
    if span.pieces:
        c = span.chosen
        imgui.text(f"C: {c.entry.name} frames {c.first}-{c.last}")  # a mirror's name says so
        if span.seam_cm is not None:
            imgui.text(f"seams: A-C {span.seam_cm[0]:.1f} cm, C-B {span.seam_cm[1]:.1f} cm")
            _tip(
                "Kovar-Gleicher point-cloud distance of C's first frames to A's end,\n"
                "and of C's last frames to B's start"
            )
        _alternatives(state, i, t, span)
    _curves(state, span)


def _warnings(state: AppState, span) -> None:
    """The transition's warnings (core.transition.warnings): kind, frames, what; a click
    on one goes to its first frame."""
    if not span.warnings:
        imgui.text_disabled("no warnings: nothing A and B do not do themselves")
        _tip("pop, skate, floor, flight and speed, each measured against 1 s of A and of B around the cut")
        return
    n = len(span.warnings)
    imgui.text_colored(ALARM, f"{n} warning{'s' if n > 1 else ''} (red ticks on the track)")
    flags = imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg
    if imgui.begin_table("warnings", 3, flags):
        fixed, stretch = imgui.TableColumnFlags_.width_fixed, imgui.TableColumnFlags_.width_stretch
        imgui.table_setup_column("kind", fixed, 48)
        imgui.table_setup_column("frames", fixed, 76)
        imgui.table_setup_column("what", stretch)
        imgui.table_headers_row()
        for k, w in enumerate(span.warnings):
            lo, hi = w.frames
            imgui.table_next_row()
            imgui.table_next_column()
            imgui.push_style_color(imgui.Col_.text, ALARM)
            clicked = imgui.selectable(f"{w.kind}##warning{k}", False, imgui.SelectableFlags_.span_all_columns)[0]
            imgui.pop_style_color()
            _tip("Click to go to its first frame")
            if clicked:
                state.go_to_sequence_frame(lo)
            imgui.table_next_column()
            imgui.text(f"{lo}" if lo == hi else f"{lo}-{hi}")
            imgui.table_next_column()
            imgui.push_text_wrap_pos(0.0)
            imgui.text(w.detail)
            imgui.pop_text_wrap_pos()
        imgui.end_table()


def _alternatives(state: AppState, i: int, t, span) -> None:
    seq = state.edit.sequence
    flags = imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg | imgui.TableFlags_.scroll_y
    if imgui.begin_table("pieces", 4, flags, imgui.ImVec2(0, 130)):
        imgui.table_setup_scroll_freeze(0, 1)
        fixed, stretch = imgui.TableColumnFlags_.width_fixed, imgui.TableColumnFlags_.width_stretch
        imgui.table_setup_column("#", fixed, 28)
        imgui.table_setup_column("piece", stretch)
        imgui.table_setup_column("A-C cm", fixed, 48)
        imgui.table_setup_column("C-B cm", fixed, 48)
        imgui.table_headers_row()
        imgui.table_next_row()
        imgui.table_next_column()
        if (
            imgui.selectable("avg##avg", t.pick is None, imgui.SelectableFlags_.span_all_columns)[0]
            and t.pick is not None
        ):
            state.edit_sequence(seq.with_transition(i, pick=None), "average the best pieces")
        _tip("The best pieces averaged (the default)")
        imgui.table_next_column()
        imgui.text("the best averaged")
        # ranks as found: a picked piece leads span.pieces, so list them from the search's order
        pieces = list(span.pieces)
        if t.pick is not None and t.pick < len(pieces):
            p = pieces.pop(0)
            pieces.insert(t.pick, p)
        from core.transition.distance import cm

        for k, p in enumerate(pieces):
            imgui.table_next_row()
            imgui.table_next_column()
            if (
                imgui.selectable(f"{k + 1}##piece{k}", t.pick == k, imgui.SelectableFlags_.span_all_columns)[0]
                and t.pick != k
            ):
                state.edit_sequence(seq.with_transition(i, pick=k), f"use piece {k + 1}")
            imgui.table_next_column()
            imgui.text(f"{p.entry.name} {p.first}-{p.last}")
            imgui.table_next_column()
            imgui.text(f"{float(cm(p.cost_a)):.1f}")
            imgui.table_next_column()
            imgui.text(f"{float(cm(p.cost_b)):.1f}")
        imgui.end_table()


PLOT_LINES = 9  # a plot is at least this many text lines tall: room for its legend, title, ticks
# each plot as last drawn (a plot scrolled out of view is not): title -> (frame rect, plot
# area, legend rect, y tick labels), rects as (x0, y0, x1, y1) in screen pixels
drawn_plots: dict[str, tuple[tuple, tuple, tuple, list[str]]] = {}


def _rect(r) -> tuple[float, float, float, float]:
    return (r.min.x, r.min.y, r.max.x, r.max.y)


def _record(title: str) -> None:
    """What the current plot laid out, for the layout test."""
    p = implot_internal.get_current_plot()
    y = p.y_axis(0)
    ticks = [y.ticker.get_text(i) for i in range(y.ticker.tick_count())]
    drawn_plots[title] = (_rect(p.frame_rect), _rect(p.plot_rect), _rect(p.items.legend.rect), ticks)


def _curves(state: AppState, span) -> None:
    r = state.edit.result
    if r is None or r.curves is None or r.rendered is None:
        return
    cv = r.curves
    k = next((n for n, s in enumerate(r.rendered.transitions) if s.index == span.index), None)
    if k is None:
        return
    s = r.rendered.transitions[k]
    lo, hi = max(0, s.start - MARGIN), min(len(cv.skate_cm), s.start + s.frames + MARGIN)
    x = np.arange(lo, hi, dtype=np.float64)
    a = state.actors["A"]
    f_now = a.frame_at(state.playback.time) if a.item is state.sequence_item else None
    # the legend names the two curves only (the marks are said in the tooltip): two names
    # fit on one line above a plot as narrow as the panel at 1280x720
    legend = implot.LegendFlags_.horizontal | implot.LegendFlags_.outside
    unnamed = implot.Spec()
    unnamed.flags = implot.ItemFlags_.no_legend
    level = implot.Spec()
    level.flags = implot.ItemFlags_.no_legend | implot.InfLinesFlags_.horizontal

    def marks(y_label: str):
        # the x axis's ticks are frames (the tooltip says so): its label's line is the plot's
        implot.setup_axes("", y_label, implot.AxisFlags_.none, implot.AxisFlags_.auto_fit)
        implot.setup_axis_limits(implot.ImAxis_.x1, float(lo), float(hi - 1), implot.Cond_.always)
        implot.setup_legend(implot.Location_.north, legend)
        implot.plot_inf_lines("transition", np.array([float(s.start), float(s.start + s.frames)]), unnamed)
        if f_now is not None:
            implot.plot_inf_lines("playhead", np.array([float(f_now)]), unnamed)
        if implot.is_plot_hovered() and imgui.is_mouse_clicked(0) and a.item is state.sequence_item:
            state.set_frame(int(round(implot.get_plot_mouse_pos().x)), a)  # a click goes to that frame
            state.playback.playing = False

    height = max(PLOT_LINES * imgui.get_text_line_height_with_spacing(), 200.0)
    if implot.begin_plot("Skate and pops##tcurves", imgui.ImVec2(-1, height)):
        marks("cm/frame")
        implot.plot_line("foot skate", x, cv.skate_cm[lo:hi].astype(np.float64))
        implot.plot_line("velocity jump", x, cv.jump_cm[lo:hi].astype(np.float64))
        implot.plot_inf_lines("cuts' skate", np.array([cv.skate_level]), level)
        implot.plot_inf_lines("cuts' jump", np.array([cv.jump_level]), level)
        _record("Skate and pops")
        implot.end_plot()
    _tip(
        "Foot skate (cm/frame) and the largest joint-velocity jump (cm/frame^2) over the transition;\n"
        "the level lines are the cuts' own 99th percentiles, the vertical lines the transition's\n"
        "ends and the playhead, along the sequence's frames. Click to go to a frame."
    )
    if implot.begin_plot("Seam distance##tseams", imgui.ImVec2(-1, height)):
        marks("cm")
        tx = np.arange(s.start, s.start + s.frames, dtype=np.float64)
        implot.plot_line("to A's last pose", tx, cv.seam_cm[k][0].astype(np.float64))
        implot.plot_line("to B's first pose", tx, cv.seam_cm[k][1].astype(np.float64))
        _record("Seam distance")
        implot.end_plot()
    _tip(
        "Each transition frame's point-cloud distance (cm) to the pose it leaves and to the one it\n"
        "reaches, along the sequence's frames; the vertical lines are the transition's ends and the playhead"
    )
    bad = cv.flagged[k]
    if len(bad):
        imgui.text_colored(WARN, f"{len(bad)} frames beyond the cuts' own skate or jump")
    else:
        imgui.text_disabled("within the cuts' own skate and jump")
