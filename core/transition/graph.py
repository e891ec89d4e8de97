"""The motion graph of thesis 5.2: the database cut into segments where the support state
changes (which of feet, hands, knees and hips carry the body, core.contact), each segment
a node; an edge from each segment to the one that follows it in its clip, and transition
edges from a segment's end into another segment that starts in the support state the first
one was about to enter, where the distance there has a local minimum below EDGE_CM (Kovar,
Gleicher and Pighin 2002). The graph is pruned to its largest strongly connected part, so
a walk through it never runs into a dead end.

A transition through the graph is a path from a frame like A's end to a frame like B's
start, as long as asked: a Dijkstra search over (segment, frame entered, frames so far)
whose cost is the distance at A, the jumps' distances, the distance at B and the same
length and landing terms as the search (search.py). The path's frames are one motion: each
part after a jump aligned onto the part before it, the jump's leftover offset faded out.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field

import numpy as np

from .. import contact, quat
from ..clip import Clip
from . import join
from .assembly import Join
from .database import Database, Group
from .distance import Alignment, cm, distance
from .ends import from_rotvec, rotvec, window_frames
from .piece import usable
from .seams import Seams
from .search import CANDIDATES, DISPLACEMENT_WEIGHT, EXPAND, LENGTH_WEIGHT, TURN_RADIUS_CM, Span, wrap

MIN_SEGMENT_S = 0.1  # a shorter support state is part of the segment before it
EDGE_CM = 8.0  # a transition edge joins windows at most this far apart
EDGES_PER_NODE = 4  # transition edges kept from each segment, best first
NEIGHBOURS = 24  # segment ends looked at for each segment end (k-d tree)
REFINE_S = 1.0 / 30.0  # either side of the two ends searched for the local minimum
JUMP_COST = 4.0  # cm^2 added per jump, so that a path jumps only when it gains
MAX_POPS = 10000  # search states looked at, at most, per query
SEAM_S = 0.25  # a jump's leftover offset fades out over this long
SAME_MOMENT_S = 1.0 / 3.0  # ends of one clip closer than this are one moment (its own successor)


@dataclass
class Segment:
    clip: int  # the group's entry
    start: int  # group frames [start, stop)
    stop: int
    state: str


@dataclass
class Edge:
    src: int
    dst: int
    leave: int  # the last frame played in src (group frame)
    enter: int  # the first frame played in dst
    cost: float  # the distance (cm^2) of the windows ending at leave and at enter - 1
    align: Alignment  # takes dst's clip onto src's


class Graph:
    """Segments of one group, their successors and transition edges."""

    def __init__(self, group: Group):
        self.g = group
        # in the group's frames, from seconds
        self.window = window_frames(group.fps)
        self.min_segment = max(2, int(round(MIN_SEGMENT_S * group.fps)))
        self.refine = max(1, int(round(REFINE_S * group.fps)))
        self.nodes = self._segments()
        n = len(self.nodes)
        self.node_of = np.empty(group.n_frames, np.int64)
        for i, s in enumerate(self.nodes):
            self.node_of[s.start : s.stop] = i
        self.succ = np.full(n, -1, np.int64)
        for i in range(n - 1):
            if self.nodes[i + 1].clip == self.nodes[i].clip:
                self.succ[i] = i + 1
        self.edges: list[list[Edge]] = [[] for _ in range(n)]
        self._transitions()
        self.alive = self._largest_scc()
        self.n_edges = sum(len(e) for e in self.edges)

    def _segments(self) -> list[Segment]:
        g = self.g
        c = contact.Contacts(
            np.asarray(g.contact_joints),
            list(g.contact_parts),
            list(g.contact_sides),
            g.contacts,
            np.zeros(len(g.contact_joints)),
            0.0,
        )
        labels = contact.support_states(c) if len(g.contact_joints) else ["none"] * g.n_frames
        out: list[Segment] = []
        for ci, e in enumerate(g.entries):
            segs = contact.segments(labels[e.start : e.start + e.n])
            merged: list[list] = []
            for state, s, t in segs:
                if merged and (t - s < self.min_segment or merged[-1][0] == state):
                    merged[-1][2] = t
                else:
                    merged.append([state, s, t])
            if len(merged) > 1 and merged[0][2] - merged[0][1] < self.min_segment:
                merged[1][1] = merged[0][1]
                merged.pop(0)
            out.extend(Segment(ci, e.start + s, e.start + t, state) for state, s, t in merged)
        return out

    def _transitions(self) -> None:
        """For each segment with a successor: segment ends whose window is like its own end's
        and whose next segment is in the state its own successor is in."""
        g = self.g
        nodes = self.nodes
        src = np.array(
            [
                i
                for i in range(len(nodes))
                if self.succ[i] >= 0
                and g.frame_of[nodes[i].stop - 1] >= self.window - 1 + self.refine
                and nodes[i].stop - 1 + self.refine < g.n_frames
            ],
            np.int64,
        )
        if len(src) < 2:
            return
        end = np.array([nodes[i].stop - 1 for i in src])
        nxt_state = [nodes[self.succ[i]].state for i in src]
        feats = g.feature("out")[end]
        # nearest segment ends among those whose next segment is in the same state: by
        # brute force within each state (a k-d tree in this many dimensions is slower)
        by_state: dict[str, list[int]] = {}
        for i, st in enumerate(nxt_state):
            by_state.setdefault(st, []).append(i)
        pa_l, pb_l = [], []
        for members in by_state.values():
            idx = np.array(members)
            if len(idx) < 2:
                continue
            f = feats[idx].astype(np.float64)
            sq = (f * f).sum(axis=1)
            k = min(NEIGHBOURS + 1, len(idx))
            for c0 in range(0, len(idx), 2048):
                d = sq[c0 : c0 + 2048, None] + sq[None, :] - 2.0 * (f[c0 : c0 + 2048] @ f.T)
                near = np.argpartition(d, k - 1, axis=1)[:, :k]
                pa_l.append(np.repeat(idx[c0 : c0 + 2048], k))
                pb_l.append(idx[near.reshape(-1)])
        if not pa_l:
            return
        pa = np.concatenate(pa_l)
        pb = np.concatenate(pb_l)
        ok = pb != pa
        # the same moment of the same clip: its own successor does that
        ok &= ~((g.clip_of[end[pa]] == g.clip_of[end[pb]]) & (np.abs(end[pa] - end[pb]) < SAME_MOMENT_S * g.fps))
        pa, pb = pa[ok], pb[ok]
        if not len(pa):
            return
        fr = g.frames()
        k0 = self.window - 1
        cost0, _ = fr.between(end[pa] - k0, end[pb] - k0, self.window)
        ok = cost0 <= (1.5 * EDGE_CM) ** 2  # worth refining: the best few of each segment
        pa, pb, cost0 = pa[ok], pb[ok], cost0[ok]
        if not len(pa):
            return
        order = np.lexsort((cost0, pa))
        pa, pb = pa[order], pb[order]
        first = np.r_[0, np.flatnonzero(np.diff(pa)) + 1]
        rank = np.arange(len(pa)) - np.repeat(first, np.diff(np.r_[first, len(pa)]))
        pa, pb = pa[rank < 2 * EDGES_PER_NODE], pb[rank < 2 * EDGES_PER_NODE]
        # the local minimum over a few frames either side of both ends
        best_cost = np.full(len(pa), np.inf)
        best_i = end[pa].copy()
        best_j = end[pb].copy()
        for da in range(-self.refine, self.refine + 1):
            for db in range(-self.refine, self.refine + 1):
                ia, ib = end[pa] + da, end[pb] + db
                valid = (
                    (g.clip_of[ia] == g.clip_of[end[pa]])
                    & (g.clip_of[ib] == g.clip_of[end[pb]])
                    & (g.frame_of[ia] >= self.window - 1)
                    & (g.frame_of[ib] >= self.window - 1)
                    & (ib + 1 < g.n_frames)
                )
                valid &= g.clip_of[np.minimum(ib + 1, g.n_frames - 1)] == g.clip_of[ib]
                c, _ = fr.between(np.where(valid, ia, end[pa]) - k0, np.where(valid, ib, end[pb]) - k0, self.window)
                c = np.where(valid, c, np.inf)
                better = c < best_cost
                best_cost[better] = c[better]
                best_i[better] = ia[better]
                best_j[better] = ib[better]
        keep = best_cost <= EDGE_CM**2
        pa, pb, best_cost, best_i, best_j = pa[keep], pb[keep], best_cost[keep], best_i[keep], best_j[keep]
        if not len(pa):
            return
        _, align = fr.between(best_i - k0, best_j - k0, self.window)
        order = np.argsort(best_cost, kind="stable")
        count: dict[int, int] = {}
        for k_ in order:
            s_node = int(src[pa[k_]])
            if count.get(s_node, 0) >= EDGES_PER_NODE:
                continue
            enter = int(best_j[k_]) + 1
            d_node = int(self.node_of[enter])
            count[s_node] = count.get(s_node, 0) + 1
            self.edges[s_node].append(
                Edge(s_node, d_node, int(best_i[k_]), enter, float(best_cost[k_]), align[int(k_)])
            )

    def _largest_scc(self) -> np.ndarray:
        n = len(self.nodes)
        rows, cols = [], []
        for i in range(n):
            if self.succ[i] >= 0:
                rows.append(i)
                cols.append(int(self.succ[i]))
            for e in self.edges[i]:
                rows.append(i)
                cols.append(e.dst)
        if not rows:
            return np.zeros(n, bool)
        # imported here: scipy.sparse is 0.2 s of every `seam transition` and `seam sequence`
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        m = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
        k, labels = connected_components(m, directed=True, connection="strong")
        sizes = np.bincount(labels, minlength=k)
        alive = labels == int(np.argmax(sizes))
        if alive.sum() < 2:
            return np.zeros(n, bool)
        for i in range(n):  # edges into the pruned part are dropped
            self.edges[i] = [e for e in self.edges[i] if alive[e.dst] and alive[i]]
        return alive

    def summary(self) -> dict:
        return {"segments": len(self.nodes), "in_largest_part": int(self.alive.sum()), "transition_edges": self.n_edges}


def of(group: Group) -> Graph:
    """The group's graph, built once."""
    return group.derived(Graph)


# --- paths --------------------------------------------------------------------------------------------


@dataclass
class Path(Span):
    """A walk through the graph, with the fields of a search.Piece."""

    group: Group
    parts: list[tuple[int, int]]  # (first, last) group frames of each stretch, in order
    jumps: list[Edge]
    cost: float
    cost_a: float
    cost_b: float
    align_a: Alignment
    align_b: Alignment = field(default_factory=Alignment.identity)
    miss_cm: float = float("nan")
    turn: float = float("nan")
    start: int = field(init=False)  # the first part's first frame
    end: int = field(init=False)  # the last part's last frame

    def __post_init__(self):
        self.start, self.end = self.parts[0][0], self.parts[-1][1]

    @property
    def length(self) -> int:
        return sum(b - a + 1 for a, b in self.parts) - 1

    def placements(self) -> list[Alignment]:
        """For each part, the alignment taking its clip into the first part's place."""
        out = [Alignment.identity()]
        for e in self.jumps:
            out.append(e.align.then(out[-1]))
        return out

    def motion(self):
        """Local rotations and translations (group unit) of every frame of the path, each
        part moved into the first part's place and the jumps' offsets faded out."""
        g = self.group
        roots = g.skeleton.roots
        fade = max(1, int(round(SEAM_S * g.fps)))
        R, T = [], []
        for k, ((a, b), place) in enumerate(zip(self.parts, self.placements())):
            rot, tr = g.motion(np.arange(a, b + 1))
            rot[:, roots] = quat.mul(place.rotation, rot[:, roots])
            tr[:, roots] = place.apply(tr[:, roots] * g.cm_per_unit) / g.cm_per_unit
            if k and R:
                # the pose this part should have started from: the last one played, moved on
                # by one step of the part before; its offset fades over `fade` frames
                prev_r, prev_t = R[-1], T[-1]
                step_r = rotvec(prev_r[-2], prev_r[-1]) if len(prev_r) > 1 else np.zeros(rot.shape[1:-1] + (3,))
                want_r = from_rotvec(prev_r[-1], step_r)
                step_t = prev_t[-1, roots] - prev_t[-2, roots] if len(prev_t) > 1 else 0.0
                want_t = prev_t[-1, roots] + step_t
                d_r = rotvec(rot[0], want_r)
                d_t = want_t - tr[0, roots]
                w = np.clip(1.0 - np.arange(len(rot)) / fade, 0.0, 1.0)
                w = w * w * (3 - 2 * w)
                rot = from_rotvec(rot, w[:, None, None] * d_r)
                tr[:, roots] = tr[:, roots] + w[:, None, None] * d_t
            R.append(rot)
            T.append(tr)
        return np.concatenate(R), np.concatenate(T)

    def contacts(self) -> np.ndarray:
        return np.concatenate([self.group.contacts[a : b + 1] for a, b in self.parts])

    def describe(self) -> dict:
        g = self.group
        parts = []
        for a, b in self.parts:
            e = g.entries[int(g.clip_of[a])]
            parts.append(
                {
                    "clip": e.name,
                    "file": e.source,
                    "mirrored": e.mirrored,
                    "start": int(g.frame_of[a]),
                    "end": int(g.frame_of[b]),
                }
            )
        return {
            "clip": parts[0]["clip"],
            "file": parts[0]["file"],
            "mirrored": parts[0]["mirrored"],
            "start": self.first,
            "end": self.last,
            "frames": self.length + 1,
            "distance_a_cm": float(cm(self.cost_a)),
            "distance_b_cm": float(cm(self.cost_b)),
            "score": float(self.cost),
            "jumps": len(self.jumps),
            "parts": parts,
            "jump_cm": [float(cm(e.cost)) for e in self.jumps],
        }


def find_paths(g: Group, q, top_k: int) -> list[Path]:
    """The top_k paths for a search.Query, best first. The search's own pieces are paths
    without jumps, so they are among the candidates too."""
    gr = of(g)
    sr = join.searcher(g)
    ka, kb = len(q.a_window), len(q.b_window)
    w = sr._w(q)
    starts = sr._starts_by_features(q, CANDIDATES)
    if not len(starts):
        return []
    ca, aa = distance(q.a_window, sr._windows(starts, ka, True), w)
    keep = np.argsort(ca, kind="stable")[:EXPAND]
    starts, ca, aa = starts[keep], ca[keep], aa[keep]
    lo, hi = q.lengths
    cache: dict[int, tuple] = {}

    def exits(node: int):
        """Every frame of a segment where a path may end, with its distance to B."""
        if node not in cache:
            seg = gr.nodes[node]
            fr = np.arange(seg.start, seg.stop)
            fr = fr[sr._fits(fr, kb, False)]
            cache[node] = (fr,) + (
                distance(q.b_window, sr._windows(fr, kb, False), w) if len(fr) else (np.zeros(0), None)
            )
        return cache[node]

    heap: list = []
    tick = 0
    for k, s in enumerate(starts):
        heapq.heappush(heap, (float(ca[k]), tick, int(gr.node_of[s]), int(s), 0, k, ()))
        tick += 1
    done: list = []  # a bounded max-heap (negated) of the best completions so far
    keep_n = 16 * top_k
    seen: set = set()
    pops = 0
    while heap and pops < MAX_POPS:
        cost, _, node, enter, elapsed, sk, jumps = heapq.heappop(heap)
        pops += 1
        key = (node, enter, elapsed, sk)
        if key in seen:
            continue
        seen.add(key)
        if len(done) >= keep_n and cost >= -done[0][0]:
            break  # nothing left can end better than what is kept
        seg = gr.nodes[node]
        fr, cb, ab = exits(node)
        if len(fr):
            m = elapsed + (fr - enter)
            ok = (fr >= enter) & (m >= lo) & (m <= hi)
            for i in np.flatnonzero(ok):
                total = cost + float(cb[i])
                item = (-total, tick, sk, jumps, int(fr[i]), float(cb[i]), ab[int(i)])
                tick += 1
                if len(done) < keep_n:
                    heapq.heappush(done, item)
                elif total < -done[0][0]:
                    heapq.heapreplace(done, item)
        nxt = gr.succ[node]
        if nxt >= 0 and elapsed + (seg.stop - enter) <= hi:
            heapq.heappush(heap, (cost, tick, int(nxt), seg.stop, elapsed + seg.stop - enter, sk, jumps))
            tick += 1
        if gr.alive[node]:
            for ed in gr.edges[node]:
                t = elapsed + (ed.leave - enter) + 1
                if ed.leave < enter or t > hi:
                    continue
                heapq.heappush(heap, (cost + ed.cost + JUMP_COST, tick, ed.dst, ed.enter, t, sk, jumps + (ed,)))
                tick += 1
    paths = [
        _path(g, q, sr, [int(starts[sk])] + [0] * 0, jumps, e, float(ca[sk]), cb_, aa[sk], ab_)
        for _, _, sk, jumps, e, cb_, ab_ in done
    ]
    # the search's own pieces: paths without a jump
    for pc in sr.search(q, top_k):
        paths.append(
            Path(
                g, [(pc.start, pc.end)], [], pc.cost, pc.cost_a, pc.cost_b, pc.align_a, pc.align_b, pc.miss_cm, pc.turn
            )
        )
    paths.sort(key=lambda p: p.cost)
    out: list[Path] = []
    for p in paths:
        if len(out) >= top_k:
            break
        if any(abs(p.start - o.start) <= 2 and abs(p.end - o.end) <= 2 and len(p.jumps) == len(o.jumps) for o in out):
            continue
        out.append(p)
    return out


def _path(
    g: Group,
    q,
    sr,
    start: list,
    jumps: tuple,
    e: int,
    cost_a: float,
    cost_b: float,
    align_a: Alignment,
    align_b: Alignment,
) -> Path:
    """A completed walk, scored as the search scores a piece."""
    parts = []
    cur = start[0]
    for ed in jumps:
        parts.append((cur, ed.leave))
        cur = ed.enter
    parts.append((cur, e))
    p = Path(g, parts, list(jumps), cost_a + cost_b + sum(ed.cost + JUMP_COST for ed in jumps), cost_a, cost_b, align_a)
    place = p.placements()[-1]
    p.align_b = place.inverse().then(align_b) if jumps else align_b
    if q.target is not None:
        p.cost += LENGTH_WEIGHT * (np.log(p.length / q.target) / np.log(2.0)) ** 2
    if q.b_fixed:
        root_e = g.positions[e, q.root].astype(float)
        landed = p.align_a.apply(place.apply(root_e))
        b_root = q.b_window[0, q.root]
        p.miss_cm = float(np.hypot(landed[0] - b_root[0], landed[2] - b_root[2]))
        turning = sum(sr.turning[b] - sr.turning[a] for a, b in parts) + sum(float(ed.align.theta) for ed in jumps)
        p.turn = float(abs(turning - wrap(q.b_heading - q.a_heading)))
        p.cost += DISPLACEMENT_WEIGHT * (p.miss_cm**2 + (TURN_RADIUS_CM * p.turn) ** 2)
    return p


def find(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    db: Database | Group,
    length: int | None = None,
    b_fixed: bool = False,
    top_k: int | None = None,
) -> tuple[list[Path], Group | None, list[str], int]:
    """The graph's paths for a transition, the group searched, notes, and the transition's
    length: join.find, looking through the graph."""
    return join.find(a, a_out, b, b_in, db, length, b_fixed, join.TOP_K if top_k is None else top_k, look=find_paths)


def joined(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    db: Database | Group,
    length: int | None = None,
    seams: Seams = Seams(),
    b_fixed: bool = False,
    top_k: int | None = None,
    average_k: int | None = None,
) -> Join:
    """Join A and B through paths of the motion graph (falls back to direct)."""
    join.check_cut(a, a_out, b, b_in)
    average_k = join.AVERAGE if average_k is None else average_k
    paths, g, notes, L = find(a, a_out, b, b_in, db, length, b_fixed, top_k)
    if g is None or not usable(paths, notes):
        return join.direct(a, a_out, b, b_in, length, seams, b_fixed, g, notes)
    return join.from_pieces(a, a_out, b, b_in, paths, L, g, seams, b_fixed, average_k, "graph", notes)
