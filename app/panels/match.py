"""Match: where the two clips of a cut look alike (core.transition.match). For the selected
transition, or the one the playhead is in: the distance (cm) of A's frames around its
out-point (rows, A down) to B's around its in-point (columns, B across), dark where they
are close, with the cut's crosshair and the grid's best matches numbered (1 the best).
Hovering a cell tells its frames and distance, and the actors take those two poses; a
click moves the cut there (one undo step). Snap (M) moves the cut to the best match
within a second of it."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from core.transition import match

from ..edit import clips_of
from ..match_view import RANGES, SNAP_S, CutPoints, cut_points
from ..state import AppState
from . import timeline
from .tips import show as show_tip
from .tips import tip

WARN = imgui.ImVec4(1.0, 0.55, 0.35, 1.0)
CMAP = implot.Colormap_.viridis  # dark (close) to yellow (far), read in grey too
CROSSHAIR = (1.0, 1.0, 1.0, 0.85)
MARKER = (1.0, 0.2, 0.6)  # the minima: a pink that Viridis never comes near
MARKER_PX = 7.0  # the mouse this close to a numbered match picks the match itself
SCALE_W = 30  # pixels of the colour scale beside its labels
FLAGS = implot.Flags_.no_legend | implot.Flags_.no_menus | implot.Flags_.no_box_select | implot.Flags_.no_mouse_text
LOCK = implot.AxisFlags_.lock
# the heat map as last drawn, for tests: its plot area on the screen, its limits, and where
# the numbered matches and the crosshair were drawn
drawn: dict = {}


def selected(state: AppState) -> CutPoints | str | None:
    """The cut of the transition selected; else of the one shown last while a cut next to
    it is selected (its end is being dragged, say); else of the transition the playhead is
    in. A message when that transition's clips are missing; None when there is none."""
    seq = state.edit.sequence
    if len(seq.cuts) < 2:
        return None
    sel = state.edit.selection
    last = state.match.index
    i: int | None = None
    if sel is not None and sel[0] == "transition" and sel[1] < len(seq.transitions):
        i = sel[1]
    elif (
        sel is not None
        and sel[0] == "cut"
        and last is not None
        and last < len(seq.transitions)
        and sel[1] - 1 <= last <= sel[1]
    ):
        i = last
    else:
        t = state.playback.time
        i = next((b.index for b in timeline.blocks(state) if b.kind == "transition" and b.start <= t < b.end), None)
        if i is None:
            return None
    names = [state.bin[c.clip].name if 0 <= c.clip < len(state.bin) else "" for c in seq.cuts[i : i + 2]]
    return cut_points(seq, clips_of(state.bin), names, i, state.edit.worker.renderer.retargeted)


def move_cut(state: AppState, p: CutPoints, a_out: int, b_in: int, label: str, what: str) -> bool:
    """A's out-point and B's in-point to (a_out, b_in), as one undo step."""
    refused = p.allows(a_out, b_in)
    if refused is not None:
        state.status = f"Transition {p.index + 1}: {refused}: the cut stays"
        return False
    seq = state.edit.sequence
    state.edit_sequence(seq.with_cut(p.index, end=a_out).with_cut(p.index + 1, start=b_in), label)
    state.edit.selection = ("transition", p.index)  # the view stays on this cut wherever the playhead is
    state.status = f"Transition {p.index + 1}: A out {a_out}, B in {b_in} ({what})"
    return True


def snap(state: AppState) -> None:
    """The selected cut to the best match within SNAP_S of it (the button, and M). A snap
    tries direct joins of the best matches near the cut (tenths of a second), so it runs as
    a job; the cut moves when it is done, unless the cut was edited meanwhile."""
    p = selected(state)
    if not isinstance(p, CutPoints):
        state.status = p or "Select a transition to snap its cut to the best match"
        return
    try:
        match.check_pair(p.a, p.b)
    except ValueError as e:
        state.status = str(e)
        return
    if state.jobs.busy("snap"):
        state.status = "Snapping already: one moment"
        return
    where = f"within {SNAP_S:g} s of transition {p.index + 1}'s cut (A out {p.a_out}, B in {p.b_in})"
    state.status = f"Looking for the best match {where}..."

    def run(job):
        return match.snap(p.a, p.a_out, p.b, p.b_in, SNAP_S, a_first=p.a_start, b_last=p.b_end)

    def done(s: match.Snap) -> None:
        now = selected(state)
        if not isinstance(now, CutPoints) or (now.index, now.a_out, now.b_in) != (p.index, p.a_out, p.b_in):
            state.status = f"Transition {p.index + 1}'s cut changed while snapping: it stays as it is"
            return
        m = s.match
        if m is None:
            state.status = f"Transition {p.index + 1}: the cut stays: {s.note}"
        elif (m.a_out, m.b_in) == (p.a_out, p.b_in):
            state.status = f"Transition {p.index + 1} is at its best match already ({m.distance_cm:.1f} cm)"
        else:
            pop = f", direct pop {m.pop:.1f}x" if m.pop is not None else ""
            move_cut(state, p, m.a_out, m.b_in, "snap to match", f"the best match {where}, {m.distance_cm:.1f} cm{pop}")

    def failed(e: BaseException) -> None:
        state.status = f"Snap failed: {type(e).__name__}: {e}"

    state.jobs.start("snap", run, on_done=done, on_error=failed)


_lut: list[np.ndarray] = []


def colours(cm: np.ndarray, top: float) -> np.ndarray:
    """(H, W, 4) uint8: each distance's colour on the colour scale from 0 to `top` cm."""
    if not _lut:
        _lut.append(
            np.array([tuple(implot.sample_colormap(t, CMAP)) for t in np.linspace(0.0, 1.0, 256)]) * 255.0 + 0.5
        )
    k = np.clip(np.nan_to_num(cm / max(top, 1e-9), nan=1.0) * 255.0, 0, 255).astype(int)
    return _lut[0][k].astype(np.uint8)


def show(state: AppState, actions) -> None:
    mv = state.match
    mv.hover = None  # until the mouse is over a cell in this frame
    p = selected(state)
    if p is None:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_disabled("Select a transition to see where its clips match.")
        imgui.text_disabled(
            "Click one on the timeline's track (or put the playhead in it): A's frames around its "
            "out-point against B's around its in-point, dark where the two bodies move alike."
        )
        imgui.pop_text_wrap_pos()
        return
    if isinstance(p, str):
        imgui.text_colored(WARN, p)
        return
    mv.index = p.index
    mv.update(p, state.edit.dragging, state.jobs)
    _controls(state, p)
    shown = mv.shown if mv.shown is not None and mv.shown.a is p.a and mv.shown.b is p.b else None
    job = mv.job
    if job is not None:
        pct = f"{100 * job.progress:.0f}%"
        imgui.progress_bar(
            job.progress, imgui.ImVec2(-70, 0), f"computing the grid ({RANGES[mv.range_index][0]}): {pct}"
        )
        tip("The grid is computed off the editor's thread; the one shown meanwhile is the last one")
        imgui.same_line()
        if imgui.small_button("Cancel##match"):
            mv.cancel()
        tip("Stop computing this grid (a new cut or range asks again)")
    if shown is None:
        if not mv.busy:
            imgui.text_disabled("Computing...")
        return
    if shown.result is None:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(WARN, shown.error or "no grid")
        imgui.pop_text_wrap_pos()
        return
    _heat_map(state, actions, p, shown.result, shown.serial)


def _controls(state: AppState, p: CutPoints) -> None:
    mv = state.match
    if imgui.button("Snap to best match"):
        snap(state)
    tip(f"Move the cut to the best match within {SNAP_S:g} s of it in both clips", "match_snap")
    imgui.same_line()
    imgui.set_next_item_width(imgui.calc_text_size("whole clips").x + imgui.get_frame_height() + 12)
    names = [name for name, _ in RANGES]
    changed, k = imgui.combo("Range", mv.range_index, names)
    tip("How much of each clip around the cut the grid covers (whole clips: longer to compute)")
    if changed:
        mv.set_range(k)
    r = mv.shown.result if mv.shown is not None and mv.shown.a is p.a and mv.shown.b is p.b else None
    imgui.text(f"Transition {p.index + 1}: A out {p.a_out}, B in {p.b_in}")
    tip(f"A: {p.a_name}, its out-point (its cut's last frame)\nB: {p.b_name}, its in-point (its cut's first frame)")
    if r is not None and r.a_range[0] <= p.a_out <= r.a_range[1] and r.b_range[0] <= p.b_in <= r.b_range[1]:
        imgui.same_line()
        best = f", best {r.matches[0].distance_cm:.1f}" if r.matches else ""
        imgui.text_disabled(f"{r.at(p.a_out, p.b_in):.1f} cm{best}")
        tip("The distance at the cut (the crosshair), and at the best match of the grid (1)")


def _heat_map(state: AppState, actions, p: CutPoints, r: match.Result, serial: int) -> None:
    cm = r.cm
    top = float(np.nanmax(cm)) if cm.size else 1.0
    half_a = _half(r.a_frames)
    half_b = _half(r.b_frames)
    ay0, ay1 = float(r.a_frames[0]) - half_a, float(r.a_frames[-1]) + half_a
    bx0, bx1 = float(r.b_frames[0]) - half_b, float(r.b_frames[-1]) + half_b
    avail = imgui.get_content_region_avail()
    scale_w = imgui.calc_text_size(f"{top:.0f} cm").x + SCALE_W
    h = max(avail.y, 120.0)
    w = max(avail.x - scale_w - imgui.get_style().item_spacing.x, 120.0)
    tex = actions.renderer.picture("match").show(serial, lambda: colours(cm, top))
    implot.push_style_var(implot.StyleVar_.plot_padding, imgui.ImVec2(6, 6))  # the map, not its margins
    if implot.begin_plot("##match", imgui.ImVec2(w, h), FLAGS):
        implot.setup_axes("B in", "A out", LOCK, LOCK | implot.AxisFlags_.invert)
        implot.setup_axis_limits(implot.ImAxis_.x1, bx0, bx1, implot.Cond_.always)
        implot.setup_axis_limits(implot.ImAxis_.y1, ay0, ay1, implot.Cond_.always)
        # A down: the axis runs downwards, so the image's first row (A's first frame) is at the top
        implot.plot_image(
            "##grid",
            imgui.ImTextureRef(tex),
            implot.Point(bx0, ay0),
            implot.Point(bx1, ay1),
            imgui.ImVec2(0, 1),
            imgui.ImVec2(1, 0),
        )
        _crosshair(p)
        px = _marks(r)
        _hover(state, p, r, px)
        pos, size, lim = implot.get_plot_pos(), implot.get_plot_size(), implot.get_plot_limits()
        drawn.update(
            area=(pos.x, pos.y, size.x, size.y),
            x=(lim.x.min, lim.x.max),
            y=(lim.y.min, lim.y.max),
            markers=px,
            cut=(p.a_out, p.b_in),
        )
        implot.end_plot()
    implot.pop_style_var()
    imgui.same_line()
    flags = implot.ColormapScaleFlags_.no_label
    implot.colormap_scale("##matchscale", 0.0, top, imgui.ImVec2(scale_w, h), "%g cm", flags, CMAP)
    tip("The distance (cm) each colour stands for: the bodies' points apart, over a short window, once aligned")


def _half(frames: np.ndarray) -> float:
    """Half a cell, in frames."""
    return float(frames[-1] - frames[0]) / (len(frames) - 1) / 2 if len(frames) > 1 else 0.5


def _u32(rgb, a: float = 1.0) -> int:
    return imgui.get_color_u32(imgui.ImVec4(rgb[0], rgb[1], rgb[2], a))


def _crosshair(p: CutPoints) -> None:
    spec = implot.Spec()
    spec.line_color = imgui.ImVec4(*CROSSHAIR)
    spec.line_weight = 1.5
    implot.plot_inf_lines("##cut_b", np.array([float(p.b_in)]), spec)
    spec.flags = implot.InfLinesFlags_.horizontal
    implot.plot_inf_lines("##cut_a", np.array([float(p.a_out)]), spec)


def _marks(r: match.Result) -> list[tuple[float, float]]:
    """The grid's matches, numbered from the best; their pixels."""
    dl = implot.get_plot_draw_list()
    implot.push_plot_clip_rect()
    out = []
    dark, fill, white = _u32((0.05, 0.05, 0.08)), _u32(MARKER), _u32((1.0, 1.0, 1.0))
    pos, size = implot.get_plot_pos(), implot.get_plot_size()
    line = imgui.get_text_line_height()
    for k, m in reversed(list(enumerate(r.matches))):  # the best drawn last, on top
        c = implot.plot_to_pixels(implot.Point(float(m.b_in), float(m.a_out)))
        dl.add_circle_filled(c, 4.5, dark)
        dl.add_circle_filled(c, 3.5, fill)
        text = str(k + 1)
        # above and right of the mark, inside the plot near its edges
        x = (
            c.x + 5
            if c.x + 5 + imgui.calc_text_size(text).x <= pos.x + size.x
            else c.x - 5 - imgui.calc_text_size(text).x
        )
        y = c.y - line - 1 if c.y - line - 1 >= pos.y else c.y + 2
        at = imgui.ImVec2(x, y)
        for dx, dy in ((-1, 0), (1, 0), (0, -1), (0, 1)):  # a dark rim: readable on any colour
            dl.add_text(imgui.ImVec2(at.x + dx, at.y + dy), dark, text)
        dl.add_text(at, white, text)
        out.append((c.x, c.y))
    implot.pop_plot_clip_rect()
    return out[::-1]


def _hover(state: AppState, p: CutPoints, r: match.Result, px: list) -> None:
    mv = state.match
    if not implot.is_plot_hovered():
        return
    mouse = imgui.get_mouse_pos()
    near = [k for k, (x, y) in enumerate(px) if (x - mouse.x) ** 2 + (y - mouse.y) ** 2 <= MARKER_PX**2]
    if near:  # a numbered match: its own frames (the grid may be every s-th frame)
        k = near[0]
        m = r.matches[k]
        a_out, b_in, d, what = m.a_out, m.b_in, m.distance_cm, f"match {k + 1}: "
    else:
        at = implot.get_plot_mouse_pos()
        i = int(np.argmin(np.abs(r.a_frames - at.y)))
        j = int(np.argmin(np.abs(r.b_frames - at.x)))
        a_out, b_in, d, what = int(r.a_frames[i]), int(r.b_frames[j]), float(np.sqrt(max(r.cost[i, j], 0.0))), ""
    mv.set_hover(a_out, b_in, imgui.get_frame_count())
    dl = implot.get_plot_draw_list()
    c = implot.plot_to_pixels(implot.Point(float(b_in), float(a_out)))
    dl.add_rect(imgui.ImVec2(c.x - 5, c.y - 5), imgui.ImVec2(c.x + 5, c.y + 5), _u32((1, 1, 1)), 0.0, 1.5)
    show_tip(f"{what}A frame {a_out}, B frame {b_in}: {d:.1f} cm\nClick: A's out-point and B's in-point here")
    if imgui.is_mouse_clicked(imgui.MouseButton_.left):
        move_cut(state, p, a_out, b_in, "cut at a match", f"{d:.1f} cm")
