"""The Match view's state: for the cut of one transition (A's out-point, B's in-point), the
distance grid of A's frames against B's around it (core.transition.match) and its minima.

A grid is kept until the clips, the cut's frames or the range change. One that fits in a
frame (FRAME_PAIRS pairs or fewer, both clips seen before) is computed in the frame, so
that it follows a dragged cut. A larger one, or the first of a clip (its positions are
computed then), runs as a job, one at a time, the newest wanted next; the grid shown
meanwhile is the previous one. Plain state; no GL, no imgui."""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field
from itertools import count

import numpy as np

from core import fk
from core.clip import Clip
from core.motion_root import body_joints
from core.sequence import same_skeleton
from core.transition import match

from .jobs import Cancelled, Job, Jobs
from .placement import placement

RANGES = (("±2 s", 2.0), ("±5 s", 5.0), ("whole clips", None))  # the grid around the cut
SNAP_S = 1.0  # Snap finds the best match this close to the cut, in both clips
FRAME_PAIRS = 2.5e5  # a grid this size or smaller is computed inside a frame (481 x 481: about 11 ms)


@dataclass(frozen=True)
class CutPoints:
    """The cut of transition `index`: A = the clip of cuts[index], its out-point its end;
    B = the clip of cuts[index + 1], its in-point its start. `a_start` and `b_end` are the
    other ends of the two cuts, which an out-point and an in-point must not pass."""

    index: int
    a: Clip
    b: Clip
    a_out: int
    b_in: int
    a_start: int
    b_end: int
    a_name: str
    b_name: str

    def allows(self, a_out: int, b_in: int) -> str | None:
        """Why the cut cannot move to (a_out, b_in), or None if it can."""
        if a_out < self.a_start:
            return f"A's out-point {a_out} would come before its in-point {self.a_start}"
        if b_in > self.b_end:
            return f"B's in-point {b_in} would come after its out-point {self.b_end}"
        return None


def cut_points(sequence, clips: list, names: list, index: int, retargeted=None) -> CutPoints | str:
    """The cut of transition `index` of `sequence` (clips: the bin's clips, None where
    there is none), or why there is none. A cut's clip of another rig than the first
    cut's is matched as the sequence plays it, retargeted onto that rig:
    `retargeted(clip, ref)` gives it (core.sequence.Renderer.retargeted), None until the
    render has made it, the reason (a str) where it cannot be."""
    ca, cb = sequence.cuts[index], sequence.cuts[index + 1]
    for k, c in ((index, ca), (index + 1, cb)):
        if not (0 <= c.clip < len(clips)) or clips[c.clip] is None:
            return f"Cut {k + 1}'s clip is missing: there is nothing to match"
    a, b = clips[ca.clip], clips[cb.clip]
    first = clips[sequence.cuts[0].clip] if 0 <= sequence.cuts[0].clip < len(clips) else None
    if retargeted is not None and isinstance(first, Clip):
        on_rig = []
        for k, c in ((index, a), (index + 1, b)):
            if isinstance(c, Clip) and not same_skeleton(c, first):
                r = retargeted(c, first)
                if r is None:
                    return f"Cut {k + 1}'s clip is of another rig: Match shows it once the sequence has retargeted it"
                if isinstance(r, Clip):  # else it cannot be retargeted: match says why
                    c = r
            on_rig.append(c)
        a, b = on_rig
    return CutPoints(index, a, b, ca.end, cb.start, ca.start, cb.end, *names)


def span(clip: Clip, at: int, seconds: float | None) -> tuple[int, int] | None:
    """Frames of `clip` within `seconds` of frame `at` (inclusive; None: the whole clip)."""
    if seconds is None:
        return None
    h = int(round(seconds * clip.fps))
    return max(0, at - h), min(clip.n_frames - 1, at + h)


def pairs(p: CutPoints, a_range, b_range) -> float:
    """About how many pairs the grid of these ranges holds (B counted at A's rate)."""
    na = (a_range[1] - a_range[0] + 1) if a_range is not None else p.a.n_frames
    nb = (b_range[1] - b_range[0] + 1) if b_range is not None else p.b.n_frames
    return float(na) * nb * p.a.fps / p.b.fps


_serials = count()


@dataclass
class Shown:
    """A grid as computed: its clips, the ranges asked, the stride it has, or its error."""

    a: Clip
    b: Clip
    ranges: tuple
    stride: int
    result: match.Result | None
    error: str | None
    seconds: float
    serial: int = field(default_factory=lambda: next(_serials))  # tells grids apart (ids are reused)

    def is_for(self, a: Clip, b: Clip, ranges: tuple) -> bool:
        return self.a is a and self.b is b and self.ranges == ranges


class MatchView:
    def __init__(self):
        self.range_index = 0  # into RANGES
        self.index: int | None = None  # the transition shown last
        self.shown: Shown | None = None  # the grid the panel draws
        self.job: Job | None = None
        self.job_for: tuple | None = None  # (a, b, ranges, stride) of the running job
        self.cancelled: tuple | None = None  # the same, of a job the person cancelled
        self.hover: tuple[int, int, int] | None = None  # (A's frame, B's frame, imgui frame) under the mouse
        self.computed = 0  # grids computed (tests count them)
        self.live = 0  # of those, in the frame while dragging
        self._seen: dict[int, weakref.ref] = {}  # clips whose positions match has computed

    # --- the grid ------------------------------------------------------------------------

    def set_range(self, k: int) -> None:
        """RANGES[k] around the cut; a grid cancelled before is asked for again."""
        self.range_index = k
        self.cancelled = None

    def ranges(self, p: CutPoints) -> tuple:
        seconds = RANGES[self.range_index][1]
        return span(p.a, p.a_out, seconds), span(p.b, p.b_in, seconds)

    def update(self, p: CutPoints, dragging: bool, jobs: Jobs) -> None:
        """The grid for cut p at the range chosen: kept, computed now, or asked of a job."""
        ranges = self.ranges(p)
        n = pairs(p, *ranges)
        full = match.stride_for(n)
        s = self.shown
        # while dragging, any grid of these clips and ranges will do; else the full one
        if s is not None and s.is_for(p.a, p.b, ranges) and (dragging or s.stride == full):
            return
        if self.job is not None:
            if self.job_for is not None and not _same(self.job_for[:3], (p.a, p.b, ranges)):
                self.job.cancel()  # the next starts once it has stopped
            return
        if n <= FRAME_PAIRS and self._known(p.a) and self._known(p.b):
            self._now(p, ranges, dragging)
            return
        want = (p.a, p.b, ranges, full)
        if self.cancelled is not None and _same(self.cancelled, want):
            return
        self._start(p, ranges, full, jobs)

    def _now(self, p: CutPoints, ranges: tuple, dragging: bool) -> None:
        t = time.perf_counter()
        try:
            r, err = match.compute(p.a, p.b, ranges[0], ranges[1]), None
        except ValueError as e:
            r, err = None, str(e)
        self.computed += 1
        self.live += dragging
        self.shown = Shown(p.a, p.b, ranges, r.stride if r is not None else 1, r, err, time.perf_counter() - t)

    def _start(self, p: CutPoints, ranges: tuple, full: int, jobs: Jobs) -> None:
        a, b = p.a, p.b
        t0 = time.perf_counter()

        def run(job: Job):
            job.step(0.0, 1.0, "match grid")
            return match.compute(a, b, ranges[0], ranges[1], progress=lambda f: job.step(f, 1.0, "match grid"))

        def done(r) -> None:
            self.job = self.job_for = None
            self._see(a, b)
            self.computed += 1
            self.shown = Shown(a, b, ranges, r.stride, r, None, time.perf_counter() - t0)

        def failed(e: BaseException) -> None:
            self.job = self.job_for = None
            if isinstance(e, Cancelled):
                return
            self._see(a, b)
            text = str(e) if isinstance(e, ValueError) else f"the match failed: {type(e).__name__}: {e}"
            self.shown = Shown(a, b, ranges, full, None, text, time.perf_counter() - t0)

        self.job_for = (a, b, ranges, full)
        self.job = jobs.start("match", run, on_done=done, on_error=failed)

    def cancel(self) -> None:
        """Stop the running grid; it is not asked for again until the cut or the range changes."""
        if self.job is not None:
            self.cancelled = self.job_for
            self.job.cancel()

    @property
    def busy(self) -> bool:
        return self.job is not None

    def _known(self, clip: Clip) -> bool:
        ref = self._seen.get(id(clip))
        return ref is not None and ref() is clip

    def _see(self, *clips: Clip) -> None:
        for c in clips:
            self._seen[id(c)] = weakref.ref(c)

    # --- hover ---------------------------------------------------------------------------

    def set_hover(self, a_out: int, b_in: int, frame: int) -> None:
        self.hover = (int(a_out), int(b_in), frame)

    def hovered(self, frame: int) -> tuple[int, int] | None:
        """(A's frame, B's frame) under the mouse in this frame or the last one drawn."""
        h = self.hover
        return (h[0], h[1]) if h is not None and frame - h[2] <= 1 else None


def _same(x: tuple, y: tuple) -> bool:
    return x[0] is y[0] and x[1] is y[1] and x[2:] == y[2:]


_floors: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def preview_pose(clip: Clip, frame: int, at_xz: np.ndarray, meters: float) -> np.ndarray:
    """World positions (J, 3), metres, of `clip`'s frame with its hips over the ground point
    at_xz and its floor on the ground (`meters`: metres per file unit, the size dial in)."""
    local = fk.frame(clip, frame)
    floor = _floors.get(clip)
    if floor is None:
        floor = _floors[clip] = float(placement(clip)[1])
    hips = local[body_joints(clip.skeleton)[0]]
    p = (local - np.array([hips[0], floor, hips[2]])) * meters
    p[:, 0] += at_xz[0]
    p[:, 2] += at_xz[1]
    return p
