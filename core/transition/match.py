"""Cut points the data suggests (Kovar, Gleicher & Pighin 2002; thesis 5.2): the distance
between every frame of A, as an out-point, and every frame of B, as an in-point, whose
local minima are the good places to cut.

The distance at (i, j) is the transition distance of distance.py (point clouds over a
window, aligned by a yaw and a ground move, in cm) between the window of WINDOW_S
(ends.window_frames) centred on A's frame i and the one centred on B's frame j: the two
moments look alike when the bodies around them move alike. A frame whose centred window
does not fit in its clip has no distance. B at another frame rate is resampled to A's, as
a transition does; its frames are reported in its own numbering.

The grid is distance.Frames.grid: the windows' distances for every pair at once, in
float64 (the sums of distance.distance, the search's, to 1e-8 cm^2); a cell is a match
when its distance is no more than its 8 neighbours'. Cells kept in float32 (a coarse
grid's refined blocks) are checked again in float64 with Frames.between. A grid of more
than `work` pairs goes coarse to fine: every s-th frame of both clips, then, lowest first,
the coarse cells the triangle inequality cannot rule out, until the best matches found are
below every bound left. The matches are those of the full grid either way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..clip import Clip
from ..resample import resample
from ..runs import true_runs
from . import warnings
from .distance import Frames, joint_weights
from .ends import window_frames

TOP = 10  # matches reported
MIN_GAP_S = 0.5  # matches at least this far apart in both clips
WORK = 1.5e6  # pairs computed in full at most; past it, coarse to fine (5000 x 5000: 7x faster)
SNAP_TRIED = 4  # matches near a cut whose direct joins a snap tries, best first
SNAP_GAP_S = 0.1  # those matches at least this far apart
POP_SLACK = 0.1  # a snap pops at most this much more than the cut it moves
STRIDE_MAX = 9  # coarser, the bounds are too loose to save work (2 min at 120 fps: 12 costs 3x 9)
BAND = 48  # fine rows refined at once (coarse to fine)
BRIDGE = 384  # fine columns of a gap computed rather than split into two blocks
EPS = 1e-6  # the grid's error bound, relative to its largest cost (float32 rounds at 6e-8)


@dataclass
class Match:
    a_out: int  # A's frame, in A's numbering
    b_in: int  # B's frame, in B's numbering
    distance_cm: float
    pop: float | None = None  # snap(): the direct join's largest pop ratio (metrics.pop_ratios)

    def as_dict(self) -> dict:
        d = {"a_out": self.a_out, "b_in": self.b_in, "distance_cm": round(self.distance_cm, 4)}
        if self.pop is not None:
            d["pop"] = round(self.pop, 3)
        return d


@dataclass
class Result:
    """The grid (rows: A's frames `a_frames`, columns: B's `b_frames`, both every `stride`-th
    frame of the range, in each clip's own numbering) of costs in cm^2 (float32), and the
    matches found on it, best first."""

    a_frames: np.ndarray
    b_frames: np.ndarray
    cost: np.ndarray
    stride: int
    a_range: tuple[int, int]
    b_range: tuple[int, int]
    matches: list[Match] = field(default_factory=list)

    @property
    def cm(self) -> np.ndarray:
        return np.sqrt(np.maximum(self.cost, 0.0))

    def at(self, a_out: int, b_in: int) -> float:
        """The grid's distance (cm) at the cell nearest to A's frame a_out and B's b_in."""
        i = int(np.argmin(np.abs(self.a_frames - a_out)))
        j = int(np.argmin(np.abs(self.b_frames - b_in)))
        return float(np.sqrt(max(float(self.cost[i, j]), 0.0)))

    def as_dict(self, a_name: str, b_name: str) -> dict:
        return {
            "a": a_name,
            "b": b_name,
            "a_range": list(self.a_range),
            "b_range": list(self.b_range),
            "matches": [m.as_dict() for m in self.matches],
        }


class Side:
    """One clip made ready for matching at a frame rate: its positions (cm), ready for window distances."""

    def __init__(self, clip: Clip, fps: float):
        self.clip = clip
        self.own_fps = clip.fps
        c = resample(clip, fps) if abs(clip.fps - fps) > 1e-6 * fps else clip
        self.fps = c.fps
        self.n_frames = c.n_frames
        self.k = window_frames(fps)
        self.h = (self.k - 1) // 2  # the window's frames before its centre
        self.positions = warnings.source_positions_cm(c, 0, c.n_frames).astype(np.float64)
        self.weights = joint_weights(c.skeleton)
        self.frames = Frames(self.positions, self.weights)

    @property
    def centres(self) -> tuple[int, int]:
        """The first and last frame (at self.fps) whose centred window fits."""
        return self.h, self.n_frames - self.k + self.h

    def to_own(self, f) -> np.ndarray:
        """Frames at self.fps in the clip's own numbering."""
        return np.rint(np.asarray(f) * self.own_fps / self.fps).astype(int)

    def from_own(self, f: int) -> int:
        return int(round(f * self.fps / self.own_fps))


_SIDES: dict = {}


def side(clip: Clip, fps: float) -> Side:
    """Side of a clip, kept for the next match of the same clip (a dragged cut asks often)."""
    key = (id(clip), round(fps, 6))
    hit = _SIDES.get(key)
    if hit is not None and hit.clip is clip:
        return hit
    if len(_SIDES) > 16:
        _SIDES.clear()
    s = _SIDES[key] = Side(clip, fps)
    return s


def same_take(a: Clip, b: Clip) -> bool:
    """a and b are one take (one clip, or read from one file at one frame rate): its own
    moments are no match for each other."""
    if a is b:
        return True
    return bool(a.source) and a.source == b.source and a.n_frames == b.n_frames and abs(a.fps - b.fps) < 1e-6


def check_pair(a: Clip, b: Clip) -> None:
    """A ValueError unless a and b are on one skeleton (the same joints, parented alike)."""
    if a.skeleton.n_joints != b.skeleton.n_joints:
        how = f"{a.n_joints} and {b.n_joints} joints"
    elif not np.array_equal(a.skeleton.parents, b.skeleton.parents):
        how = f"{a.n_joints} joints each, parented differently"
    else:
        return
    raise ValueError(
        f"{a.name or 'A'} and {b.name or 'B'} have different skeletons ({how}): a match compares clips of one skeleton"
    )


def _frames(s: Side, rng: tuple[int, int] | None, role: str, name: str) -> np.ndarray:
    """The frames (at s.fps) of the range given in the clip's own numbering, inclusive, that
    have a centred window."""
    lo, hi = s.centres
    if rng is not None:
        lo = max(lo, s.from_own(rng[0]))
        hi = min(hi, s.from_own(rng[1]))
    if hi < lo:
        given = f" in {role}'s range {rng[0]}:{rng[1]}" if rng is not None else ""
        first, last = s.to_own(s.centres[0]), s.to_own(s.centres[1])
        raise ValueError(
            f"{name}: no frame{given} has a full window around it (frames {first}-{last} of {s.clip.n_frames} do)"
        )
    return np.arange(lo, hi + 1)


def exact(a: Side, b: Side, ia: np.ndarray, jb: np.ndarray) -> np.ndarray:
    """Costs (n,) in cm^2, float64, of the windows centred on A's frames ia and B's jb."""
    ia = np.asarray(ia, np.int64)
    jb = np.asarray(jb, np.int64)
    if not len(ia):
        return np.zeros(0)
    return a.frames.between(ia - a.h, jb - b.h, a.k, b.frames)[0]


def _block(a: Side, b: Side, rows: np.ndarray, cols: np.ndarray, step: int = 1, dtype=np.float32) -> np.ndarray:
    """The grid of the windows centred on rows[0], rows[0] + step, ... (len(rows) of them)
    of A and cols[0], cols[0] + step, ... of B."""
    return a.frames.grid(b.frames, int(rows[0]) - a.h, len(rows), int(cols[0]) - b.h, len(cols), a.k, step, dtype)


def _grid(a: Side, b: Side, rows: np.ndarray, cols: np.ndarray, step: int, progress, dtype=np.float32) -> np.ndarray:
    """The grid of the windows centred on frames rows (A) and cols (B), each every step-th
    frame of the clip, in row blocks, telling `progress`."""
    out = np.empty((len(rows), len(cols)), dtype)
    block = max(1, 2_000_000 // max(1, len(cols)))
    for r0 in range(0, len(rows), block):
        out[r0 : r0 + block] = _block(a, b, rows[r0 : r0 + block], cols, step, dtype)
        if progress is not None:
            progress(min(1.0, (r0 + block) / len(rows)))
    return out


_NEIGHBOURS = np.array([(di, dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj])


def _eps(g: np.ndarray) -> float:
    """A bound (cm^2) on how far a cell of grid g may be from its exact value (float32: its
    rounding; float64: the running sums' digits)."""
    top = float(g.max()) if g.size else 0.0
    return EPS * top + 1e-6 if g.dtype == np.float32 else 1e-10 * top + 1e-7


def _low(v: np.ndarray) -> np.ndarray:
    """The least of each cell's 3 x 3 neighbourhood (itself included; inf beyond the edges)."""
    rows = v.copy()
    np.minimum(rows[1:], v[:-1], out=rows[1:])
    np.minimum(rows[:-1], v[1:], out=rows[:-1])
    out = rows.copy()
    np.minimum(out[:, 1:], rows[:, :-1], out=out[:, 1:])
    np.minimum(out[:, :-1], rows[:, 1:], out=out[:, :-1])
    return out


class _Fine:
    """The fine grid (A's frames `rows` by B's `cols`) as far as it is known: float32
    values, inf where not computed; `floor` is a lower bound (cm^2) on every cell not
    computed, `e` a bound on a computed cell's error. Each block computed adds its
    candidates (cells within `e` of being no more than their known neighbours)."""

    def __init__(self, a: Side, b: Side, rows: np.ndarray, cols: np.ndarray, e: float, values=None):
        self.a, self.b, self.rows, self.cols, self.e = a, b, rows, cols, e
        self.same = same_take(a.clip, b.clip)
        self._cand: list[np.ndarray] = []
        if values is None:
            self.v = np.full((len(rows), len(cols)), np.inf, np.float32)
            self.floor = 0.0
        else:
            self.v, self.floor = values, np.inf
            self._found(0, len(rows), 0, len(cols))

    def fill(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """Compute the block of row indices r0..r1 - 1 by column indices c0..c1 - 1."""
        self.v[r0:r1, c0:c1] = _block(self.a, self.b, self.rows[r0:r1], self.cols[c0:c1])
        self._found(r0, r1, c0, c1)

    def _found(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """The block's candidates, against its neighbours known so far (a neighbour computed
        later can only take a candidate away: minima() checks them all)."""
        p0, p1, q0, q1 = max(0, r0 - 1), min(self.v.shape[0], r1 + 1), max(0, c0 - 1), min(self.v.shape[1], c1 + 1)
        pad = self.v[p0:p1, q0:q1]
        inner = (slice(r0 - p0, r0 - p0 + r1 - r0), slice(c0 - q0, c0 - q0 + c1 - c0))
        ri, ci = np.nonzero(pad[inner] <= _low(pad)[inner] + 2 * self.e)
        self._cand.append((ri + r0).astype(np.int64) * self.v.shape[1] + (ci + c0))

    def candidates(self) -> tuple[np.ndarray, np.ndarray]:
        """The candidates below `floor` (a neighbour not known is more, for a cell below it)."""
        flat = np.unique(np.concatenate(self._cand)) if self._cand else np.zeros(0, np.int64)
        ri, ci = np.divmod(flat, self.v.shape[1])
        ok = self.v[ri, ci] - self.e < self.floor
        return ri[ok], ci[ok]

    def exact(self, ri: np.ndarray, ci: np.ndarray) -> np.ndarray:
        if self.v.dtype == np.float64 and self.floor == np.inf:  # a whole float64 grid: its own
            return self.v[ri, ci]
        return exact(self.a, self.b, self.rows[ri], self.cols[ci])

    def minima(self, ri: np.ndarray, ci: np.ndarray):
        """Of candidate cells, those no more than any neighbour in float64, with their cost."""
        here = self.exact(ri, ci)
        ok = here < self.floor
        n_r, n_c = self.v.shape
        for di, dj in _NEIGHBOURS:
            ni, nj = ri + di, ci + dj
            m = np.flatnonzero((ni >= 0) & (ni < n_r) & (nj >= 0) & (nj < n_c) & ok)
            m = m[self.v[ni[m], nj[m]] - self.e <= here[m]]  # the others are more in any precision
            if len(m):
                ok[m[self.exact(ni[m], nj[m]) < here[m]]] = False
        return ri[ok], ci[ok], here[ok]


def _pick(ia, jb, cost, top: int, gap: int) -> list[int]:
    """Greedily, best first: matches at least `gap` frames from every one taken, in both clips."""
    order = np.argsort(cost, kind="stable")
    got: list[int] = []
    for i in order:
        if len(got) >= top:
            break
        if all(abs(ia[i] - ia[g]) >= gap and abs(jb[i] - jb[g]) >= gap for g in got):
            got.append(int(i))
    return got


def _select(fine: _Fine, top: int, gap: int):
    """The top matches of the known grid (row and column indices, exact costs) and whether
    they are final: every cell left unverified is surely worse. Candidates are verified
    best first, in growing batches."""
    ri, ci = fine.candidates()
    if fine.same:  # a clip against itself: not the moment itself, nor one within the gap
        keep = np.abs(fine.rows[ri] - fine.cols[ci]) >= gap
        ri, ci = ri[keep], ci[keep]
    order = np.argsort(fine.v[ri, ci], kind="stable")
    ri, ci = ri[order], ci[order]
    got_r, got_c, got_v = np.zeros(0, int), np.zeros(0, int), np.zeros(0)
    done, batch = 0, 64
    while True:
        r, c, v = fine.minima(ri[done : done + batch], ci[done : done + batch])
        got_r, got_c, got_v = np.r_[got_r, r], np.r_[got_c, c], np.r_[got_v, v]
        done += batch
        batch *= 2
        rest = float(fine.v[ri[done], ci[done]]) - fine.e if done < len(ri) else np.inf
        sure = min(rest, fine.floor)  # every cell not verified costs at least this
        picks = _pick(fine.rows[got_r], fine.cols[got_c], got_v, top, gap)
        final = [p for p in picks if got_v[p] < sure]
        if len(final) == len(picks) and (len(picks) >= top or done >= len(ri)):
            return got_r[picks], got_c[picks], got_v[picks], len(picks) >= top or fine.floor == np.inf
        if done >= len(ri):
            return got_r[final], got_c[final], got_v[final], False


def _bridged(runs: list[tuple[int, int]], gap: int) -> list[tuple[int, int]]:
    """Runs [start, stop) joined where less than `gap` apart."""
    out: list[tuple[int, int]] = []
    for a, b in runs:
        if out and a - out[-1][1] < gap:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out


def _cells(n: int, s: int) -> tuple[np.ndarray, np.ndarray]:
    """Coarse cells of s fine indices over 0..n - 1: their starts and their centres, every
    s-th index (near the middle of each cell, and never past n - 1)."""
    starts = np.arange(0, n, s)
    return starts, starts + min(s // 2, n - 1 - int(starts[-1]))


def _radii(s: Side, frames: np.ndarray, starts: np.ndarray, centres: np.ndarray, e: float) -> np.ndarray:
    """Per coarse cell, the largest distance (cm) from its centre's window to any of its
    frames' windows, with the error bound."""
    cell = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(frames)]))
    d = s.frames.between(frames - s.h, frames[centres[cell]] - s.h, s.k)[0]
    r = np.zeros(len(starts))
    np.maximum.at(r, cell, d)
    return np.sqrt(r + e)


def _minima(a: Side, b: Side, rows, cols, s: int, g: np.ndarray, top: int, gap: int):
    """The top exact matches (row indices, column indices, costs) over the grid of rows x
    cols whose coarse grid (stride s, at the cells' centres) is g.

    With s > 1, the triangle inequality (the square root of the distance is a metric
    between windows up to a yaw and a ground move) bounds every fine cell from below by
    its coarse cell's distance less the two cells' radii; coarse cells are computed in
    full, lowest bound first, until the best matches found are below every bound left."""
    e = _eps(g)
    if s == 1:
        r, c, v, _ = _select(_Fine(a, b, rows, cols, e, g), top, gap)
        return r, c, v
    fine = _Fine(a, b, rows, cols, e)
    (rs, rc), (cs, cc) = _cells(len(rows), s), _cells(len(cols), s)
    ra = _radii(a, rows, rs, rc, e)
    rb = _radii(b, cols, cs, cc, e)
    lb = np.maximum(np.sqrt(np.maximum(g.astype(np.float64) - e, 0.0)) - ra[:, None] - rb[None, :], 0.0) ** 2
    ci, cj = np.nonzero(g <= _low(g))
    picks = _pick(rows[rc[ci]], cols[cc[cj]], g[ci, cj], top, gap)
    tau = float(g[ci[picks], cj[picks]].max()) if len(picks) >= top else np.inf
    refined = np.zeros(g.shape, bool)
    while True:
        todo = ~refined & (lb <= tau + e)
        # in bands of about BAND fine rows, over spans of columns that bridge short gaps: a
        # few large blocks cost less than many small ones
        band = max(1, -(-BAND // s))
        for b0 in range(0, len(rs), band):
            need = todo[b0 : b0 + band].any(axis=0)
            if not need.any():
                continue
            r0, r1 = int(rs[b0]), int(min(rs[min(b0 + band, len(rs)) - 1] + s, len(rows)))
            for c0, c1 in _bridged(true_runs(need), max(1, BRIDGE // s)):
                fine.fill(r0, r1, int(cs[c0]), int(min(cs[c1 - 1] + s, len(cols))))
            todo[b0 : b0 + band] |= need[None, :] & ~refined[b0 : b0 + band]  # all computed now
        refined |= todo
        fine.floor = float(lb[~refined].min()) if (~refined).any() else np.inf
        r, c, v, final = _select(fine, top, gap)
        if final or fine.floor == np.inf:
            return r, c, v
        tau = max(2.0 * tau, fine.floor) if np.isfinite(tau) else np.inf


def stride_for(pairs: float, work: float = WORK) -> int:
    """The coarse grid's stride compute() takes for a grid of `pairs` cells (1: in full)."""
    return min(STRIDE_MAX, max(1, int(np.ceil(np.sqrt(pairs / work)))))


def compute(
    a: Clip,
    b: Clip,
    a_range: tuple[int, int] | None = None,
    b_range: tuple[int, int] | None = None,
    top: int = TOP,
    min_gap_s: float = MIN_GAP_S,
    work: float = WORK,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """The grid of A's out-points against B's in-points over the ranges (each clip's own
        frame numbers, both ends included; None: the whole clip) and its `top` best local
        minima at least min_gap_s apart in both clips (a take against itself: and at least that
    far from the moment itself, which always matches). The grid is computed in full up to
        `work` pairs, else coarse to fine (the matches are the same). `progress(fraction)` is
        told how far the grid is (it may raise to stop)."""
    check_pair(a, b)
    sa, sb = side(a, a.fps), side(b, a.fps)
    rows = _frames(sa, a_range, "A", a.name or "A")
    cols = _frames(sb, b_range, "B", b.name or "B")
    s = stride_for(len(rows) * len(cols), work)
    rc, cc = _cells(len(rows), s)[1], _cells(len(cols), s)[1]
    g = _grid(sa, sb, rows[rc], cols[cc], s, progress, np.float64 if s == 1 else np.float32)
    gap = max(1, int(round(min_gap_s * a.fps)))
    ri, ci, cost = _minima(sa, sb, rows, cols, s, g, top, gap)
    # A is never resampled; B's frames go back to its own numbering
    matches = [Match(int(rows[i]), int(sb.to_own(cols[j])), float(np.sqrt(v))) for i, j, v in zip(ri, ci, cost)]
    a_span = (int(rows[0]), int(rows[-1]))
    b_span = (int(sb.to_own(cols[0])), int(sb.to_own(cols[-1])))
    return Result(rows[rc], sb.to_own(cols[cc]), g.astype(np.float32, copy=False), s, a_span, b_span, matches)


@dataclass
class Snap:
    """What snap() found: the match to move the cut to (None: keep it) and why not."""

    match: Match | None
    note: str = ""


def snap(
    a: Clip, a_out: int, b: Clip, b_in: int, within_s: float = 1.0, a_first: int = 0, b_last: int | None = None
) -> Snap:
    """Where to move the cut (a_out, b_in): of the best SNAP_TRIED matches within
    `within_s` seconds of it in both clips (A's out-point no earlier than a_first, B's
    in-point no later than b_last: the pieces either side stay whole), the best whose direct
    join pops no joint past metrics.POP (join.direct_pop), else the one that pops least.
    No move where there is no match within reach, or where it would pop more (by
    POP_SLACK) than the cut as it is: a snap never makes a join worse. The Match's `pop`
    says how its direct join pops."""
    from . import join, metrics

    wa, wb = int(round(within_s * a.fps)), int(round(within_s * b.fps))
    b_last = b.n_frames - 1 if b_last is None else b_last
    ra = (max(a_first, a_out - wa), min(a.n_frames - 1, a_out + wa))
    rb = (max(0, b_in - wb), min(b_last, b_in + wb))
    reach = f"within {within_s:g} s"
    if ra[1] < ra[0] or rb[1] < rb[0]:
        return Snap(None, f"no frames {reach}")
    try:
        r = compute(a, b, ra, rb, top=SNAP_TRIED, min_gap_s=SNAP_GAP_S)
    except ValueError as e:
        return Snap(None, str(e))
    if not r.matches:
        return Snap(None, f"no match {reach}")
    bj = resample(b, a.fps) if abs(b.fps - a.fps) > 1e-6 * a.fps else b

    def pop(a_f: int, b_f: int) -> float:
        return join.direct_pop(a, a_f, bj, min(bj.n_frames - 1, int(round(b_f * bj.fps / b.fps))))

    best, least = r.matches[0], np.inf
    for m in r.matches:
        m.pop = p = pop(m.a_out, m.b_in)
        if p <= metrics.POP:  # the best that joins without a pop
            best, least = m, p
            break
        if p < least:
            best, least = m, p
    if (best.a_out, best.b_in) != (a_out, b_in):
        here = pop(a_out, b_in)
        if least > here + POP_SLACK:
            return Snap(
                None,
                f"the matches {reach} join with a bigger pop ({least:.1f}x) than the cut as it is ({here:.1f}x)",
            )
    return Snap(best)
