"""The search of thesis 5.1: pieces C = (clip, start, end) of the database whose start is
like A's end and whose end is like B's start.

A piece is scored D(A's out-window, the window ending at C's start) + D(B's in-window,
the window starting at C's end) + a length term (a piece longer or shorter than asked is
time-warped to fit) and, when B cannot move (in-betweening: the target frame is fixed),
how far C's end lands from B once C's start is aligned onto A, and how much more C turns
than the short way from A's heading to B's (a piece turning the long way round is not
what anyone meant). Candidates are the frames nearest by pose features on both sides;
the distance is exact on each of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .database import Entry, Group
from .distance import Alignment, distance

CANDIDATES = 192  # nearest frames by features, on each side
EXPAND = 48  # of those, how many are followed to every allowed length
LENGTH_WEIGHT = 40.0  # cm^2 for a piece twice (or half) as long as asked: (ln 2)^2 * this
DISPLACEMENT_WEIGHT = 0.3  # per cm^2 of C's end landing off B (B fixed)
TURN_RADIUS_CM = 40.0  # a radian of needless turning costs as much as this far off B
SPREAD_S = 2.0 / 30.0  # pieces closer than this (start and end) are one piece (2 frames at 30 fps)


@dataclass
class Query:
    """A transition to find, in cm at the group's frame rate.
    a_window (ka, J, 3): A's frames up to the cut; b_window (kb, J, 3): B's frames from its
    in-point; lengths: allowed frame counts from C's start to its end (the transition's
    frames + 1); target: the preferred count (None: the length term is off);
    b_fixed: B cannot move; a_heading, b_heading: where A's last and B's first frame face
    (radians, features.heading)."""

    a_window: np.ndarray
    b_window: np.ndarray
    lengths: tuple[int, int]
    target: float | None = None
    b_fixed: bool = False
    a_heading: float = 0.0
    b_heading: float = 0.0
    root: int = 0
    weights: np.ndarray | None = None  # per-joint weights of the distance (None: the group's)


class Span:
    """Where a piece-like thing (a search.Piece, a graph.Path) starts and ends in its clips:
    it has `group`, `start` and `end` (group frames)."""

    group: Group
    start: int
    end: int

    @property
    def entry(self) -> Entry:
        """The clip the piece starts in."""
        return self.group.entries[int(self.group.clip_of[self.start])]

    @property
    def first(self) -> int:
        """The piece's first frame in its own clip."""
        return int(self.group.frame_of[self.start])

    @property
    def last(self) -> int:
        """Its last frame, in the clip it ends in."""
        return int(self.group.frame_of[self.end])


@dataclass
class Piece(Span):
    """C = frames start..end of one database clip (group frame indices), and its scores."""

    group: Group
    start: int
    end: int
    cost: float
    cost_a: float  # D at the A-C seam (cm^2)
    cost_b: float  # D at the C-B seam
    miss_cm: float  # B fixed: how far C's end lands from B once aligned onto A
    turn: float  # B fixed: radians C turns beyond the short way
    align_a: Alignment  # takes C onto A's end
    align_b: Alignment  # takes C's end onto B's start

    @property
    def length(self) -> int:
        return self.end - self.start

    def motion(self):
        """Local rotations (m + 1, J, 4) and translations (m + 1, J, 3), group unit, of the
        piece's frames, in its clip's own place."""
        return self.group.motion(np.arange(self.start, self.end + 1))

    def contacts(self) -> np.ndarray:
        """Contact masks (m + 1, K) of the piece's frames (the group's contact columns)."""
        return self.group.contacts[self.start : self.end + 1]

    def describe(self) -> dict:
        from .distance import cm

        e = self.entry
        return {
            "clip": e.name,
            "file": e.source,
            "mirrored": e.mirrored,
            "start": self.first,
            "end": self.last,
            "frames": self.length + 1,
            "distance_a_cm": float(cm(self.cost_a)),
            "distance_b_cm": float(cm(self.cost_b)),
            "score": float(self.cost),
            **(
                {"miss_cm": float(self.miss_cm), "turn_deg": float(np.degrees(self.turn))}
                if np.isfinite(self.miss_cm)
                else {}
            ),
        }


def wrap(a):
    """Angles (radians) wrapped into [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class Searcher:
    """Answers queries on one group; the per-group work (feature tables, turning sums) is done once."""

    def __init__(self, group: Group):
        self.g = group
        d = wrap(np.diff(group.heading))
        d[group.frame_of[1:] == 0] = 0.0  # no turning across clip boundaries
        self.turning = np.concatenate([[0.0], np.cumsum(d)])

    def _w(self, q: Query) -> np.ndarray:
        return self.g.weights if q.weights is None else q.weights

    def _windows(self, ends: np.ndarray, k: int, before: bool) -> np.ndarray:
        """Positions (n, k, J, 3) of the windows ending at (before) or starting at `ends`."""
        off = np.arange(-k + 1, 1) if before else np.arange(k)
        return self.g.positions[ends[:, None] + off[None, :]].astype(float)

    def _fits(self, frames: np.ndarray, k: int, before: bool) -> np.ndarray:
        f = self.g.frame_of[frames]
        n = self.g.clip_len[self.g.clip_of[frames]]
        return f >= k - 1 if before else f + k <= n

    def _starts_by_features(self, q: Query, m: int) -> np.ndarray:
        g = self.g
        feat = g.query_features(q.a_window, g.fps, "out")[-1]
        idx = g.nearest("out", feat, 4 * m)
        ka, kb = len(q.a_window), len(q.b_window)
        ok = self._fits(idx, ka, True)
        rest = g.clip_len[g.clip_of[idx]] - g.frame_of[idx] - 1  # frames after the start
        ok &= rest >= q.lengths[0] + kb - 1
        return idx[ok][:m]

    def _ends_by_features(self, q: Query, m: int) -> np.ndarray:
        g = self.g
        kb = len(q.b_window)
        # one target frame has no velocity: its pose alone is looked up
        side = "pose" if kb == 1 else "in"
        feat = g.query_features(q.b_window, g.fps, side)[0]
        idx = g.nearest(side, feat, 4 * m)
        ok = self._fits(idx, kb, False) & (g.frame_of[idx] >= q.lengths[0] + len(q.a_window) - 1)
        return idx[ok][:m]

    def _score(self, q: Query, s: np.ndarray, e: np.ndarray, ca, aa: Alignment, cb, ab: Alignment):
        m = (e - s).astype(float)
        cost = ca + cb
        if q.target is not None:
            cost = cost + LENGTH_WEIGHT * (np.log(m / q.target) / np.log(2.0)) ** 2
        miss = np.full(len(s), np.nan)
        turn = np.full(len(s), np.nan)
        if q.b_fixed:
            root_e = self.g.positions[e, q.root].astype(float)
            landed = aa.apply(root_e)
            b_root = q.b_window[0, q.root]
            miss = np.hypot(landed[:, 0] - b_root[0], landed[:, 2] - b_root[2])
            need = wrap(q.b_heading - q.a_heading)
            turn = np.abs(self.turning[e] - self.turning[s] - need)
            cost = cost + DISPLACEMENT_WEIGHT * (miss**2 + (TURN_RADIUS_CM * turn) ** 2)
        return cost, miss, turn

    def _pairs(self, q: Query, found: np.ndarray, at_start: bool):
        """(start, end) pairs from frames found like A's end (at_start) or like B's start: the
        EXPAND nearest by the exact distance, each followed to every allowed length, and both
        distances with their alignments."""
        g = self.g
        ka, kb = len(q.a_window), len(q.b_window)
        if not len(found):
            return None
        win, k = (q.a_window, ka) if at_start else (q.b_window, kb)
        c, al = distance(win, self._windows(found, k, at_start), self._w(q))
        keep = np.argsort(c, kind="stable")[:EXPAND]
        found, c, al = found[keep], c[keep], al[keep]
        lens = np.arange(q.lengths[0], q.lengths[1] + 1)
        here = np.repeat(found, len(lens))
        there = here + np.tile(lens, len(found)) * (1 if at_start else -1)
        idx = np.repeat(np.arange(len(found)), len(lens))
        ok = (there < g.n_frames) & (there >= 0)
        ok[ok] &= (g.clip_of[there[ok]] == g.clip_of[here[ok]]) & self._fits(
            there[ok], kb if at_start else ka, not at_start
        )
        here, there, idx = here[ok], there[ok], idx[ok]
        if not len(here):
            return None
        if at_start:
            cb, ab = distance(q.b_window, self._windows(there, kb, False), self._w(q))
            return here, there, c[idx], al[idx], cb, ab
        ca, aa = distance(q.a_window, self._windows(there, ka, True), self._w(q))
        return there, here, ca, aa, c[idx], al[idx]

    def search(self, q: Query, top_k: int = 10, candidates: int = CANDIDATES) -> list[Piece]:
        """The top_k pieces, best first, none within SPREAD_S of a better one."""
        spread = max(1, int(round(SPREAD_S * self.g.fps)))
        found = [
            self._pairs(q, self._starts_by_features(q, candidates), True),
            self._pairs(q, self._ends_by_features(q, candidates), False),
        ]
        found = [f for f in found if f is not None]
        if not found:
            return []
        s = np.concatenate([f[0] for f in found])
        e = np.concatenate([f[1] for f in found])
        ca = np.concatenate([f[2] for f in found])
        aa = Alignment(*(np.concatenate([getattr(f[3], a) for f in found]) for a in ("theta", "x", "z")))
        cb = np.concatenate([f[4] for f in found])
        ab = Alignment(*(np.concatenate([getattr(f[5], a) for f in found]) for a in ("theta", "x", "z")))
        cost, miss, turn = self._score(q, s, e, ca, aa, cb, ab)
        order = np.argsort(cost, kind="stable")
        out: list[Piece] = []
        taken_s: list[int] = []
        taken_e: list[int] = []
        for i in order:
            if len(out) >= top_k:
                break
            si, ei = int(s[i]), int(e[i])
            if any(abs(si - a) <= spread and abs(ei - b) <= spread for a, b in zip(taken_s, taken_e)):
                continue
            taken_s.append(si)
            taken_e.append(ei)
            out.append(
                Piece(
                    self.g,
                    si,
                    ei,
                    float(cost[i]),
                    float(ca[i]),
                    float(cb[i]),
                    float(miss[i]),
                    float(turn[i]),
                    aa[i],
                    ab[i],
                )
            )
        return out
