"""Timeline: transport, a ruler of frames and times, one bar per actor showing where its
clip ends, and the sequence's track of cut and transition blocks. A cut's in and out
handles and a transition's length handle are dragged frame by frame (Ctrl snaps a cut
handle to the clip's contact changes); a drag is one undo step, and the viewport shows the
re-blended result while dragging; a cut's block drags to another place in the sequence, and
a click on a block selects it and brings the Sequence panel forward. The wheel zooms around
the mouse (over the ruler, the track and its blocks), Shift+wheel or Ctrl+wheel scrolls,
and the range bar below sets the part shown. Clips are dropped here from the bin."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from imgui_bundle import imgui

from core.clip import Clip
from core.sequence import Cut

from ..edit import clips_of
from ..state import SPEED_RANGE, AppState
from .tips import show as show_tip
from .tips import tip

RULER_H, BAR_H, TRACK_H, RANGE_H = 20, 13, 38, 12
HANDLE_W = 7  # pixels of a block's handle
TICK_W, TICK_H = 5, 7  # pixels of a warning's tick over its transition
SNAP_PX = 12  # Ctrl: a cut handle snaps to a contact change this close
PAYLOAD = "SEAM_BIN_CLIP"  # drag and drop from the bin: the bin index
COLORS = {
    "cut": (0.30, 0.36, 0.46),
    "missing": (0.75, 0.16, 0.16),
    "direct": (0.42, 0.42, 0.42),
    "search": (0.16, 0.50, 0.50),
    "graph": (0.42, 0.30, 0.58),
    "learned": (0.55, 0.45, 0.20),
    "selected": (0.95, 0.85, 0.35),
    "warning": (1.0, 0.25, 0.2),
}
NICE_STEPS = (1, 2, 5, 10, 15, 30, 60, 120, 300, 600, 1200, 3000, 6000)  # frames between labelled ticks


def _u32(rgb, a: float = 1.0) -> int:
    return imgui.get_color_u32(imgui.ImVec4(rgb[0], rgb[1], rgb[2], a))


@dataclass
class Block:
    kind: str  # "cut" or "transition"
    index: int  # into the sequence's cuts or transitions
    start: float  # seconds
    end: float  # seconds (exclusive: the next block's start)
    frames: int
    label: str
    missing: bool = False
    mode: str = ""
    short: tuple[str, ...] = ()  # shorter forms of the label, for a narrow block, longest first


# the labels drawn on the track the last frame: (text, its full form, x, y, width, room in px)
drawn_labels: list[tuple[str, str, float, float, float, float]] = []


def fit(forms: tuple[str, ...], room: float) -> str:
    """The longest of `forms` (longest first) whose width fits `room` pixels, else the last
    one cut short with '..', or '' where not even that fits: a label is never clipped."""
    for f in forms:
        if imgui.calc_text_size(f).x <= room:
            return f
    last = forms[-1] if forms else ""
    for k in range(len(last) - 1, 0, -1):
        f = last[:k].rstrip() + ".."
        if imgui.calc_text_size(f).x <= room:
            return f
    return ""


def sequence_fps(state: AppState) -> float | None:
    clips = clips_of(state.bin)
    for c in state.edit.sequence.cuts:
        if 0 <= c.clip < len(clips) and clips[c.clip] is not None:
            return clips[c.clip].fps
    return None


def blocks(state: AppState) -> list[Block]:
    """Where each cut and transition of the current sequence sits, in seconds: cuts from
    their frames, transitions from their length (auto: as last rendered), so that the track
    follows a handle at once while the render catches up."""
    seq = state.edit.sequence
    fps = sequence_fps(state)
    if fps is None:
        fps = 30.0
    clips = clips_of(state.bin)
    rendered = state.edit.rendered
    last = {t.index: t.frames for t in rendered.transitions} if rendered is not None else {}
    out: list[Block] = []
    frame = 0
    valid = [i for i, c in enumerate(seq.cuts) if 0 <= c.clip < len(clips) and clips[c.clip] is not None]
    for i, c in enumerate(seq.cuts):
        name = state.bin[c.clip].name if 0 <= c.clip < len(state.bin) else "a clip no longer there"
        if i not in valid:  # left out of the rendering: a mark where it would be
            out.append(Block("cut", i, frame / fps, frame / fps, 0, f"{name} (missing)", True))
            continue
        src = clips[c.clip]
        s, e = c.start, c.end
        if abs(src.fps - fps) > 1e-6 * fps:  # conformed to the sequence's rate, as rendered
            s = int(round(s * fps / src.fps))
            e = int(round(e * fps / src.fps))
        n = max(e - s + 1, 1)
        stem = name.rsplit(".", 1)[0] if "." in name else name
        span = f"{c.start}-{c.end}"
        out.append(Block("cut", i, frame / fps, (frame + n) / fps, n, f"{name} {span}", short=(f"{stem} {span}", stem)))
        frame += n
        if valid.index(i) < len(valid) - 1:
            ti = min(i, len(seq.transitions) - 1)
            t = seq.transitions[ti]
            L = t.length if t.length is not None else last.get(ti, int(round(0.5 * fps)))
            label = f"{t.mode} {L}" + (" auto" if t.length is None else "")
            short = (f"{t.mode} {L}", t.mode, str(L))
            out.append(Block("transition", ti, frame / fps, (frame + L) / fps, L, label, mode=t.mode, short=short))
            frame += L
    return out


def contact_changes(state: AppState, clip: Clip) -> np.ndarray:
    """Frames of `clip` where a foot or toe lands or lifts (Ctrl-snap targets)."""
    an = state.footslide.analysis(clip)
    c = an.contacts
    ks = c.of_parts(("foot", "toe"))
    if not len(ks):
        return np.zeros(0, int)
    m = c.mask[:, ks].astype(np.int8)
    return np.unique(np.flatnonzero(np.any(np.diff(m, axis=0) != 0, axis=1)) + 1)


class _Axis:
    """Seconds to pixels for the part of the timeline shown."""

    def __init__(self, x0: float, width: float, start: float, span: float):
        self.x0, self.width, self.start, self.span = x0, max(width, 1.0), start, max(span, 1e-6)

    def x(self, t: float) -> float:
        return self.x0 + (t - self.start) / self.span * self.width

    def t(self, x: float) -> float:
        return self.start + (x - self.x0) / self.width * self.span


def _transport(state: AppState) -> None:
    pb = state.playback
    if imgui.button("|<"):
        state.go_to_start()
    tip("Go to the first frame", "start")
    imgui.same_line()
    if imgui.button("-1"):
        state.step(-1)
    tip("One frame back", "step_back")
    imgui.same_line()
    if imgui.button("Pause###play" if pb.playing else "Play###play", imgui.ImVec2(60, 0)):
        pb.playing = not pb.playing
    tip("Play both actors in sync, or pause", "play")
    imgui.same_line()
    if imgui.button("+1"):
        state.step(1)
    tip("One frame forward", "step_forward")
    imgui.same_line()
    if imgui.button(">|"):
        state.go_to_end()
    tip("Go to the last frame of the longest clip", "end")
    imgui.same_line()
    _, pb.loop = imgui.checkbox("Loop", pb.loop)
    tip("Start again from the first frame at the end")
    imgui.same_line()
    imgui.set_next_item_width(110)
    changed, v = imgui.slider_float("Speed", pb.speed, *SPEED_RANGE, "%.2fx")
    tip("Playback speed (Ctrl+click to type it)")
    if changed:
        pb.speed = v
    imgui.same_line()
    ref = state.reference_actor()
    imgui.text_disabled("| frame")
    imgui.same_line()
    imgui.set_next_item_width(90)
    f = ref.frame_at(pb.time) if ref is not None else 0
    changed, v = imgui.input_int("##frame", f, 1, 10, imgui.InputTextFlags_.enter_returns_true)
    tip("The current frame (of the selected actor's clip): type a frame and press Enter")
    if changed and ref is not None:
        state.set_frame(v, ref)
        pb.playing = False
    imgui.same_line()
    t = pb.time
    clock = f"{int(t // 60)}:{t % 60:06.3f}"
    actors = state.active_actors()
    full = [f"{a.label}: {a.frame_at(t)} / {a.motion.n_frames - 1} @ {a.motion.display_fps:g} fps" for a in actors]
    bare = [f"{a.label}: {a.frame_at(t)} / {a.motion.n_frames - 1}" for a in actors]
    rates = {f"{a.motion.display_fps:g}" for a in actors}
    forms = ["   ".join([clock] + full)]
    if len(rates) == 1:  # one rate for both: said once
        forms.append("   ".join([clock] + bare) + f" @ {rates.pop()} fps")
    forms += ["   ".join([clock] + bare), "  ".join(bare), clock]
    text = fit(tuple(forms), imgui.get_content_region_avail().x)
    imgui.text(text)
    if text != forms[0]:
        tip(forms[0])


def _ruler(dl, axis: _Axis, y: float, fps: float, end: float) -> None:
    px_per_frame = axis.width / (axis.span * fps)
    step = next((s for s in NICE_STEPS if s * px_per_frame >= 70), NICE_STEPS[-1])
    minor = max(1, step // 5) if step >= 5 else 1
    text = imgui.get_color_u32(imgui.Col_.text)
    dim = imgui.get_color_u32(imgui.Col_.text_disabled)
    f0 = max(0, int(math.floor(axis.start * fps / minor)) * minor)
    f1 = int(math.ceil(min(end, axis.start + axis.span) * fps))
    for f in range(f0, f1 + 1, minor):
        x = axis.x(f / fps)
        if x < axis.x0 - 1 or x > axis.x0 + axis.width + 1:
            continue
        major = f % step == 0
        dl.add_line(imgui.ImVec2(x, y + (8 if major else 14)), imgui.ImVec2(x, y + RULER_H), dim if not major else text)
        if major:
            label = f"{f}  {f / fps:.2f}s" if step * px_per_frame >= 110 else f"{f}"
            dl.add_text(imgui.ImVec2(x + 3, y - 1), dim, label)


def _zoom_and_scroll(state: AppState, axis: _Axis, total: float) -> None:
    io = imgui.get_io()
    if not io.mouse_wheel:
        return
    tv = state.timeline
    span = tv.span if tv.span is not None else total
    if io.key_shift or io.key_ctrl:  # scroll (Ctrl+wheel pans, as in Blender's timeline)
        tv.start = tv.start - io.mouse_wheel * 0.1 * span
    else:  # zoom around the mouse
        at = axis.t(io.mouse_pos.x)
        new = float(np.clip(span * (0.8**io.mouse_wheel), 10.0 / 120.0, max(total, 1e-3)))
        tv.start = at - (at - tv.start) * new / span
        span = new
        tv.span = None if span >= total - 1e-9 else span
    tv.start = float(np.clip(tv.start, 0.0, max(0.0, total - (tv.span or total))))


def _range_bar(state: AppState, x0: float, y: float, width: float, total: float) -> None:
    """The in/out bar of the part shown: drag its ends to zoom, its middle to scroll."""
    tv = state.timeline
    dl = imgui.get_window_draw_list()
    span = tv.span if tv.span is not None else total
    a = x0 + tv.start / max(total, 1e-9) * width
    b = x0 + (tv.start + span) / max(total, 1e-9) * width
    dl.add_rect_filled(
        imgui.ImVec2(x0, y), imgui.ImVec2(x0 + width, y + RANGE_H), imgui.get_color_u32(imgui.Col_.frame_bg)
    )
    col = imgui.get_color_u32(
        imgui.Col_.scrollbar_grab_active
        if imgui.is_mouse_hovering_rect(imgui.ImVec2(a, y), imgui.ImVec2(b, y + RANGE_H))
        else imgui.Col_.scrollbar_grab
    )
    dl.add_rect_filled(imgui.ImVec2(a, y + 1), imgui.ImVec2(max(b, a + 4), y + RANGE_H - 1), col, 3.0)
    per_px = total / max(width, 1)
    # the end handles over the bar's ends, inside the bar (never wider than the panel), and
    # the middle between them
    lefts = [float(np.clip(x - HANDLE_W / 2, x0, x0 + width - HANDLE_W)) for x in (a, b)]
    for name, left in zip(("range_in", "range_out"), lefts):
        imgui.set_cursor_screen_pos(imgui.ImVec2(left, y))
        imgui.invisible_button(name, imgui.ImVec2(HANDLE_W, RANGE_H))
        if imgui.is_item_hovered():
            imgui.set_mouse_cursor(imgui.MouseCursor_.resize_ew)
        tip("Drag to zoom the timeline (the mouse wheel zooms too)")
        if imgui.is_item_active():
            d = imgui.get_io().mouse_delta.x * per_px
            lo, hi = tv.start, tv.start + span
            if name == "range_in":
                lo = float(np.clip(lo + d, 0.0, hi - 10.0 / 120.0))
            else:
                hi = float(np.clip(hi + d, lo + 10.0 / 120.0, total))
            tv.start, tv.span = lo, (None if hi - lo >= total - 1e-9 else hi - lo)
    imgui.set_cursor_screen_pos(imgui.ImVec2(lefts[0] + HANDLE_W, y))
    imgui.invisible_button("range_middle", imgui.ImVec2(max(lefts[1] - lefts[0] - HANDLE_W, 1), RANGE_H))
    tip("Drag to scroll the timeline (Shift+wheel scrolls too)")
    if imgui.is_item_active():
        tv.start = float(np.clip(tv.start + imgui.get_io().mouse_delta.x * per_px, 0.0, max(0.0, total - span)))


def show(state: AppState) -> None:
    drawn_labels.clear()
    pb = state.playback
    _transport(state)
    ref = state.reference_actor()
    total = max(state.end_time, 1e-3)
    tv = state.timeline
    span = min(tv.span, total) if tv.span is not None else total
    tv.start = float(np.clip(tv.start, 0.0, max(0.0, total - span)))
    width = max(imgui.get_content_region_avail().x, 50)
    pos = imgui.get_cursor_screen_pos()
    axis = _Axis(pos.x, width, tv.start, span)
    fps = sequence_fps(state) or (ref.motion.fps if ref is not None else 30.0)
    actors = state.active_actors()
    scrub_h = RULER_H + BAR_H * max(len(actors), 1) + 2
    dl = imgui.get_window_draw_list()

    # ruler and actor bars: click or drag to scrub
    imgui.invisible_button("scrub", imgui.ImVec2(width, scrub_h))
    scrub_hover = imgui.is_item_hovered()
    tip("Click or drag to go to a frame; wheel zooms, Shift+wheel scrolls")
    if imgui.is_item_active() and ref is not None:
        t = float(np.clip(axis.t(imgui.get_io().mouse_pos.x), 0.0, total))
        state.set_frame(int(round(t * ref.motion.fps)), ref)
        pb.playing = False
    dl.add_rect_filled(pos, imgui.ImVec2(pos.x + width, pos.y + scrub_h), imgui.get_color_u32(imgui.Col_.frame_bg))
    dl.push_clip_rect(pos, imgui.ImVec2(pos.x + width, pos.y + scrub_h + TRACK_H + 4), True)
    _ruler(dl, axis, pos.y, fps, total)
    y = pos.y + RULER_H
    selected_item = (
        state.bin[state.bin_selection]
        if state.bin_selection is not None and state.bin_selection < len(state.bin)
        else None
    )
    for a in actors:
        assert a.item is not None  # an active actor shows a clip
        end = a.last_time()
        col = a.color
        dl.add_rect_filled(
            imgui.ImVec2(axis.x(0), y + 2), imgui.ImVec2(axis.x(end), y + BAR_H - 1), _u32(col, 0.55), 2.0
        )
        dl.add_text(
            imgui.ImVec2(max(axis.x(0), pos.x) + 3, y - 1),
            imgui.get_color_u32(imgui.Col_.text),
            f"{a.label}: {a.item.name}",
        )
        marks = state.edit.marks.get(id(a.item)) if a.item is selected_item else None
        if marks:
            for k, m in enumerate(marks):
                if m is not None:
                    x = axis.x(m / a.motion.fps)
                    dl.add_line(imgui.ImVec2(x, y), imgui.ImVec2(x, y + BAR_H), _u32((1, 1, 0.3)), 2.0)
                    dl.add_text(imgui.ImVec2(x + 2, y - 1), _u32((1, 1, 0.3)), "I" if k == 0 else "O")
        y += BAR_H
    dl.pop_clip_rect()
    if scrub_hover:
        _zoom_and_scroll(state, axis, total)

    # the track
    track_y = pos.y + scrub_h + 2
    imgui.set_cursor_screen_pos(imgui.ImVec2(pos.x, track_y))
    _track(state, axis, track_y, width, total)

    if state.timeline.drag is not None and not imgui.is_mouse_down(0):  # released where no handle was drawn
        state.edit.end_drag()
        state.timeline.drag = None
        state.render_sequence()

    # the playhead over everything
    if ref is not None:
        x = axis.x(ref.frame_at(pb.time) / ref.motion.fps)
        if pos.x <= x <= pos.x + width:
            white = imgui.get_color_u32(imgui.ImVec4(1, 1, 1, 0.95))
            dl.add_line(imgui.ImVec2(x, pos.y), imgui.ImVec2(x, track_y + TRACK_H), white, 2.0)
    imgui.set_cursor_screen_pos(imgui.ImVec2(pos.x, track_y + TRACK_H + 4))
    _range_bar(state, pos.x, track_y + TRACK_H + 4, width, total)
    imgui.set_cursor_screen_pos(imgui.ImVec2(pos.x, track_y + TRACK_H + 4 + RANGE_H + 2))
    imgui.dummy(imgui.ImVec2(1, 1))


def _track(state: AppState, axis: _Axis, y: float, width: float, total: float) -> None:
    ed = state.edit
    dl = imgui.get_window_draw_list()
    x0 = axis.x0
    imgui.set_next_item_allow_overlap()
    imgui.invisible_button("track", imgui.ImVec2(width, TRACK_H))
    # over the track, its blocks and their handles alike (each block is an item of its own)
    track_hover = imgui.is_window_hovered() and imgui.is_mouse_hovering_rect(
        imgui.ImVec2(x0, y), imgui.ImVec2(x0 + width, y + TRACK_H)
    )
    if imgui.begin_drag_drop_target():
        payload = imgui.accept_drag_drop_payload_py_id(PAYLOAD)
        if payload is not None:
            _drop(state, int(payload.data_id), axis.t(imgui.get_io().mouse_pos.x))
        imgui.end_drag_drop_target()
    dl.add_rect_filled(
        imgui.ImVec2(x0, y), imgui.ImVec2(x0 + width, y + TRACK_H), imgui.get_color_u32(imgui.Col_.frame_bg, 0.6)
    )
    seq = ed.sequence
    if not seq.cuts:
        dl.add_text(
            imgui.ImVec2(x0 + 8, y + 11),
            imgui.get_color_u32(imgui.Col_.text_disabled),
            "Drag clips here from the Clip Bin (or select one and press Append) to build a sequence",
        )
        return
    bl = blocks(state)
    dl.push_clip_rect(imgui.ImVec2(x0, y), imgui.ImVec2(x0 + width, y + TRACK_H), True)
    warned = _warnings(state)
    for b in bl:
        a, e = _px(b, axis, width)
        sel = ed.selection == (b.kind, b.index)
        if b.kind == "cut":
            col = COLORS["missing"] if b.missing else COLORS["cut"]
            y0, y1 = y + 2, y + TRACK_H - 2
        else:
            col = COLORS.get(b.mode, COLORS["direct"])
            y0, y1 = y + 8, y + TRACK_H - 8
        dl.add_rect_filled(imgui.ImVec2(a, y0), imgui.ImVec2(e, y1), _u32(col), 3.0)
        if sel:
            dl.add_rect(imgui.ImVec2(a, y0), imgui.ImVec2(e, y1), _u32(COLORS["selected"]), 3.0, 2.0)
        # the label between the block's handles, in the part of the block in view
        left, right = max(a, x0) + HANDLE_W + 2, min(e, x0 + width) - HANDLE_W - 2
        text = fit((b.label,) + b.short, right - left)
        if text:
            at = imgui.ImVec2(left, y0 + 2 if b.kind == "cut" else (y0 + y1 - imgui.get_text_line_height()) / 2)
            dl.add_text(at, imgui.get_color_u32(imgui.Col_.text), text)
            drawn_labels.append((text, b.label, at.x, at.y, imgui.calc_text_size(text).x, right - left))
    dl.pop_clip_rect()
    for b in bl:  # blocks to click, then handles over them
        a, e = _px(b, axis, width)
        if e < x0 or a > x0 + width:
            continue
        imgui.set_cursor_screen_pos(imgui.ImVec2(max(a, x0), y))
        imgui.set_next_item_allow_overlap()
        imgui.invisible_button(f"{b.kind}{b.index}", imgui.ImVec2(max(min(e, x0 + width) - max(a, x0), 1), TRACK_H))
        if imgui.is_item_clicked():
            ed.selection = (b.kind, b.index)
            state.focus("Sequence")
            if b.missing:  # a red block: where is its clip now?
                c = seq.cuts[b.index].clip
                if 0 <= c < len(state.bin):
                    state.locate_request = state.bin[c]
        if b.kind == "cut" and imgui.is_item_active() and imgui.is_mouse_dragging(0, 6.0) and len(seq.cuts) > 1:
            state.timeline.moving = b.index
        tip(_block_tip(state, b) + ("; drag it to move the cut" if b.kind == "cut" and len(seq.cuts) > 1 else ""))
    _moving(state, bl, axis, y)
    for b in bl:
        a, e = axis.x(b.start), axis.x(b.end)
        if b.kind == "cut" and not b.missing:
            _handle(state, b, "in", a, y, axis)
            _handle(state, b, "out", e, y, axis)
        elif b.kind == "transition":
            _handle(state, b, "length", e, y, axis)
    _ticks(state, warned, axis, y)
    if track_hover:
        _zoom_and_scroll(state, axis, total)


MISSING_PX = 90  # a missing clip's cut has no frames: its red block is this wide, to be seen


def _px(b: Block, axis: _Axis, width: float) -> tuple[float, float]:
    """Where a block is drawn on the track (pixels): its frames, at least 2 px; a missing
    clip's block MISSING_PX wide around its place, kept inside the track."""
    a, e = axis.x(b.start), axis.x(b.end)
    if b.missing:
        a = min(max(a - MISSING_PX / 2, axis.x0), axis.x0 + width - MISSING_PX)
        return a, a + MISSING_PX
    return a, max(e, a + 2)


def move_target(bl: list, index: int, t: float) -> int:
    """Where cut `index`, dropped at time t, goes: before the first other cut whose middle
    is after t."""
    others = [b for b in bl if b.kind == "cut" and b.index != index]
    return sum(1 for b in others if (b.start + b.end) / 2 < t)


def _moving(state: AppState, bl: list, axis: _Axis, y: float) -> None:
    """A cut block dragged along the track: a marker where it would go; on release, the cut
    moves there (one undo step; the transitions are rebuilt as the sequence renders)."""
    tv = state.timeline
    if tv.moving is None:
        return
    t = axis.t(imgui.get_io().mouse_pos.x)
    to = move_target(bl, tv.moving, t)
    if imgui.is_mouse_down(0):
        cuts = [b for b in bl if b.kind == "cut" and b.index != tv.moving]
        at = cuts[to].start if to < len(cuts) else (cuts[-1].end if cuts else 0.0)
        x = axis.x(at)
        dl = imgui.get_window_draw_list()
        dl.add_line(imgui.ImVec2(x, y - 2), imgui.ImVec2(x, y + TRACK_H + 2), _u32(COLORS["selected"]), 3.0)
        imgui.set_tooltip(f"Move cut {tv.moving + 1} to place {to + 1}")
        return
    index, tv.moving = tv.moving, None
    if to != index:
        state.edit_sequence(state.edit.sequence.move(index, to), "move cut")
        state.edit.selection = ("cut", to)
        state.status = f"Cut {index + 1} moved to place {to + 1}"


def _warnings(state: AppState) -> list:
    """(transition index, warning, sequence fps) of the rendered sequence, when it is the
    sequence shown."""
    r = state.edit.result
    if r is None or r.rendered is None or r.rendered.clip is None or r.sequence != state.edit.sequence:
        return []
    fps = r.rendered.clip.fps
    return [(t.index, w, fps) for t in r.rendered.transitions for w in t.warnings]


def _ticks(state: AppState, warned: list, axis: _Axis, y: float) -> None:
    """A red tick over its transition per warning, at its first frame with a line under
    its frames; hover says what, a click goes there. Ticks that would cover each other
    stand side by side."""
    dl = imgui.get_window_draw_list()
    col = _u32(COLORS["warning"])
    taken: list[float] = []
    count: dict = {}
    for ti, w, fps in warned:
        k = count[ti] = count.get(ti, -1) + 1
        lo, hi = w.frames
        x = axis.x(lo / fps)
        while any(abs(x - t) < TICK_W + 1 for t in taken):
            x += TICK_W + 1
        taken.append(x)
        if x < axis.x0 - TICK_W or x > axis.x0 + axis.width:
            continue
        x1 = max(axis.x((hi + 1) / fps), x + TICK_W)
        dl.add_line(imgui.ImVec2(x, y + TICK_H - 1), imgui.ImVec2(x1, y + TICK_H - 1), col, 1.0)
        imgui.set_cursor_screen_pos(imgui.ImVec2(x, y))
        imgui.invisible_button(f"warning{ti}_{k}", imgui.ImVec2(TICK_W, TICK_H + 1))
        hot = imgui.is_item_hovered()
        dl.add_rect_filled(
            imgui.ImVec2(x, y), imgui.ImVec2(x + TICK_W, y + TICK_H), col if not hot else _u32((1, 1, 1))
        )
        where = f"frame {lo}" if lo == hi else f"frames {lo}-{hi}"
        tip(f"Transition {ti + 1}: {w.kind} at {where}. {w.detail}. Click to go there")
        if imgui.is_item_clicked():
            state.edit.selection = ("transition", ti)
            state.go_to_sequence_frame(lo)


def _block_tip(state: AppState, b: Block) -> str:
    if b.kind == "cut":
        if b.missing:
            return f"Cut {b.index + 1}: its clip is missing (left out of the sequence): click to locate it"
        return f"Cut {b.index + 1}: {b.label}, {b.frames} frames. Drag its ends to trim (Ctrl snaps to contact changes)"
    return f"Transition {b.index + 1}: {b.label} frames. Drag its right end to change its length"


def _handle(state: AppState, b: Block, which: str, x: float, y: float, axis: _Axis) -> None:
    ed = state.edit
    if x < axis.x0 - HANDLE_W or x > axis.x0 + axis.width + HANDLE_W:
        return
    name = f"{b.kind}{b.index}_{which}"
    # inside its own block, so that a transition's end and the next cut's start do not overlap
    left = x if which == "in" else x - HANDLE_W
    x = left + HANDLE_W / 2
    imgui.set_cursor_screen_pos(imgui.ImVec2(left, y))
    imgui.invisible_button(name, imgui.ImVec2(HANDLE_W, TRACK_H))
    hovered, active = imgui.is_item_hovered(), imgui.is_item_active()
    dl = imgui.get_window_draw_list()
    col = COLORS["selected"] if (hovered or active) else (0.85, 0.85, 0.85)
    dl.add_rect_filled(imgui.ImVec2(x - 2, y + 6), imgui.ImVec2(x + 2, y + TRACK_H - 6), _u32(col, 0.9), 1.0)
    if hovered or active:
        imgui.set_mouse_cursor(imgui.MouseCursor_.resize_ew)
    io = imgui.get_io()
    seq = ed.sequence
    if imgui.is_item_activated():
        ed.selection = (b.kind, b.index)
        ed.begin_drag("transition length" if b.kind == "transition" else f"trim ({which})")
        state.timeline.drag = (io.mouse_pos.x, seq, b.frames)
    if active and state.timeline.drag is not None:
        mx0, seq0, frames0 = state.timeline.drag
        fps = sequence_fps(state) or 30.0
        px_per_frame = axis.width / (axis.span * fps)
        if b.kind == "transition":
            t0 = seq0.transitions[b.index]
            base = t0.length if t0.length is not None else frames0  # auto: as long as it was
            new = max(1, base + int(round((io.mouse_pos.x - mx0) / px_per_frame)))
            if new != (seq.transitions[b.index].length or -1):
                ed.drag_to(seq0.with_transition(b.index, length=new))
                state.render_sequence()
        else:
            c0: Cut = seq0.cuts[b.index]
            src = clips_of(state.bin)[c0.clip]
            scale = src.fps / fps  # clip frames per sequence frame
            d = int(round((io.mouse_pos.x - mx0) / px_per_frame * scale))
            if which == "in":
                v = int(np.clip(c0.start + d, 0, c0.end))
            else:
                v = int(np.clip(c0.end + d, c0.start, src.n_frames - 1))
            if io.key_ctrl:
                v = _snap(state, src, v, px_per_frame / scale)
                v = int(np.clip(v, 0, c0.end)) if which == "in" else int(np.clip(v, c0.start, src.n_frames - 1))
            cur = seq.cuts[b.index]
            if (cur.start if which == "in" else cur.end) != v:
                ed.drag_to(seq0.with_cut(b.index, **({"start": v} if which == "in" else {"end": v})))
                state.render_sequence()
        show_tip(_drag_tip(state, b, which))
    elif hovered:
        text = {
            "in": "Drag to trim the cut's start (Ctrl: snap to a foot landing or lifting)",
            "out": "Drag to trim the cut's end (Ctrl: snap to a foot landing or lifting)",
            "length": "Drag to make the transition longer or shorter; the viewport shows it as you drag",
        }[which]
        show_tip(text)
    if imgui.is_item_deactivated():
        ed.end_drag()
        state.timeline.drag = None
        state.status = _drag_tip(state, b, which)
        state.render_sequence()  # the final render, every piece averaged


def _drag_tip(state: AppState, b: Block, which: str) -> str:
    seq = state.edit.sequence
    if b.kind == "transition":
        t = seq.transitions[b.index]
        return f"Transition {b.index + 1}: {t.length} frames"
    c = seq.cuts[b.index]
    return f"Cut {b.index + 1}: frames {c.start}-{c.end} ({c.frames} frames)"


def _snap(state: AppState, clip: Clip, frame: int, px_per_clip_frame: float) -> int:
    changes = contact_changes(state, clip)
    if not len(changes):
        return frame
    k = int(np.argmin(np.abs(changes - frame)))
    if abs(changes[k] - frame) * px_per_clip_frame <= SNAP_PX * 4:
        return int(changes[k])
    return frame


def _drop(state: AppState, bin_index: int, t: float) -> None:
    """A clip dropped on the track at time t: a new cut there (its I/O marks, or all of it)."""
    if not 0 <= bin_index < len(state.bin):
        return
    at = len(state.edit.sequence.cuts)
    for b in blocks(state):  # before the cut dropped on (its first half), or after it
        if b.kind == "cut" and t < b.end:
            at = b.index if t < (b.start + b.end) / 2 else b.index + 1
            break
    state.add_cut(state.bin[bin_index], at)
