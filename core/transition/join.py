"""The modes of a transition from clip A's out-point to clip B's in-point: direct, search
and graph. Each returns a Join (assembly.py): the joined clip, where the transition is, how
B was moved, the mode actually used (search and graph fall back to direct, and say why)
and the pieces chosen with their alternatives.

A mode runs the stages of blend.py's overview in order: the ends of A and B (ends.py),
where B goes (placement.py), the leg schedule (feet.py), the transition's frames
(piece.py, spread by the curves of seams.py), A + frames + B (assembly.py), and the lock
on the planted feet (feet.py); find() and usable() choose the pieces, unless_it_pops()
whether they are better than none."""

from __future__ import annotations

import numpy as np

from .. import fk, quat
from ..clip import Clip
from ..motion_root import body_joints, lift, lower_motion, reference_chain
from . import features, metrics, warnings
from .assembly import Join, assemble
from .database import Database, Group
from .distance import Alignment
from .ends import Ends, Legs, ends_of, finger_joints, velocity, window, window_frames
from .feet import leg_schedule, lock_feet
from .piece import average, bent_joints, correct_many, direct_frames, piece_motions, usable
from .placement import direct_move, pieces_move, place
from .seams import Seams, ease_frames, seam_lengths, smoothstep
from .search import Query, Searcher

TOP_K = 24  # pieces looked at
AVERAGE = 20  # of those, how many are averaged
WARP = (0.7, 1.4)  # a piece may be this much shorter or longer than the transition
AUTO_S = (0.3, 1.5)  # the transition's length in seconds when it is chosen ("auto")
DIRECT_AUTO_S = (0.5, 0.75, 1.0, 1.5)  # a direct transition's length when none is given: the first that does not pop
VOTE = 0.5  # share of the averaged pieces a foot must be planted in
DIRECT_SHARE = 1.0  # the direct interpolation's weight in the average, per unit of the pieces'


def check_cut(a: Clip, a_out: int, b: Clip, b_in: int) -> None:
    """Refuse (ValueError) clips of two skeletons and cut points outside their clips."""
    if a.skeleton.n_joints != b.skeleton.n_joints or not np.array_equal(a.skeleton.parents, b.skeleton.parents):
        raise ValueError(
            f"{a.name or 'A'} and {b.name or 'B'} have different skeletons "
            f"({a.n_joints} and {b.n_joints} joints): a transition joins clips of one skeleton"
        )
    if not 0 <= a_out < a.n_frames:
        raise ValueError(f"A's out-point {a_out} is outside {a.name or 'A'} (frames 0-{a.n_frames - 1})")
    if not 0 <= b_in < b.n_frames:
        raise ValueError(f"B's in-point {b_in} is outside {b.name or 'B'} (frames 0-{b.n_frames - 1})")


def _lock(join_clip: Clip, first: int, length: int, masks: dict, legs: Legs, seams: Seams, ground: dict | None = None):
    """The joined clip with its planted feet held, and the frames each foot joint is held
    (the masks asked for, where the lock is off)."""
    if not seams.foot_lock or length < 1 or not masks:
        return join_clip, masks
    return lock_feet(join_clip, first, first + length, masks, legs, ground)


def direct(*args, **kw) -> Join:
    """_direct() of the clips lifted onto their body joint (core.motion_root), put back."""
    return on_body(_direct, *args, **kw)


def from_pieces(*args, **kw) -> Join:
    """_from_pieces() of the clips lifted onto their body joint (core.motion_root), put back."""
    return on_body(_from_pieces, *args, **kw)


def on_body(fn, a: Clip, a_out: int, b: Clip, b_in: int, *args, **kw) -> Join:
    """fn's join where the body carries the motion: on a rig with a static reference chain
    above the body (Bandai's joint_Root), A and B are lifted (the body joint a root holding
    its world transform), joined, and put back: A's and B's frames are their own (B moved
    by one rigid move at its top joint), the reference chain eases from A's to B's over the
    transition, and the body joint's world path is the lifted join's."""
    sk = a.skeleton
    ref = reference_chain(sk)
    if not ref:
        return fn(a, a_out, b, b_in, *args, **kw)
    j = fn(lift(a), a_out, lift(b), b_in, *args, **kw)
    bp = place(b, j.b_move)
    span = j.transition
    L = j.length
    u = smoothstep(np.arange(1, L + 1) / (L + 1))
    q0, q1 = a.rotations[a_out, ref], bp.rotations[b_in, ref]
    ref_rot = quat.slerp(np.broadcast_to(q0, (L,) + q0.shape), np.broadcast_to(q1, (L,) + q1.shape), u[:, None])
    t0, t1 = a.translations[a_out, ref], bp.translations[b_in, ref] * (b.cm_per_unit / a.cm_per_unit)
    ref_tr = t0 + (t1 - t0) * u[:, None, None]
    rot, tr = lower_motion(sk, j.clip.rotations[span], j.clip.translations[span], ref_rot, ref_tr)
    out = assemble(a, a_out, bp, b_in, rot, tr)
    return Join(out, j.first, L, j.b_move, j.mode, j.pieces, j.notes, j.planted)


def _direct(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    length: int | None = None,
    seams: Seams = Seams(),
    b_fixed: bool = False,
    group: Group | None = None,
    notes: list[str] | None = None,
    ends: Ends | None = None,
) -> Join:
    """Direct interpolation from A's frame a_out to B's frame b_in over `length` frames;
    when none is given, the shortest of DIRECT_AUTO_S seconds (from A's out-point to B's
    in-point) whose join pops no joint past metrics.POP against A and B (the sources the
    warnings hold it to), else the one that pops least: two poses far apart need longer
    than two alike to get from one to the other without a jerk. `ends`: ends_of() the same
    cut points, if known."""
    check_cut(a, a_out, b, b_in)
    ends = ends or ends_of(a, a_out, b, b_in, group, short=b_fixed)
    if length is not None:
        return _direct_at(a, a_out, b, b_in, int(length), seams, b_fixed, notes, ends)
    sources = _sources_cm(a, a_out, b, b_in)
    best: tuple[float, Join | None] = (np.inf, None)
    for seconds in DIRECT_AUTO_S:
        L = max(1, int(round(seconds * a.fps)) - 1)
        j = _direct_at(a, a_out, b, b_in, L, seams, b_fixed, notes, ends)
        worst, _ = peak_pop(j, a, sources)
        if worst <= metrics.POP:
            return j
        if worst < best[0]:
            best = (worst, j)
    assert best[1] is not None
    return best[1]


def _sources_cm(a: Clip, a_out: int, b: Clip, b_in: int) -> tuple[np.ndarray, np.ndarray]:
    """World positions (cm) of the frames of A and B a join is held to (metrics.sources)."""
    span_a, span_b = metrics.sources(a.n_frames, a_out, a.fps, b.n_frames, b_in, b.fps)
    return (
        warnings.source_positions_cm(a, span_a.start, span_a.stop),
        warnings.source_positions_cm(b, span_b.start, span_b.stop),
    )


def direct_pop(a: Clip, a_out: int, b: Clip, b_in: int) -> float:
    """The largest pop ratio (peak_pop) of the direct join at this cut, its length chosen as
    direct() chooses it: how well a cut joins without a database."""
    return peak_pop(direct(a, a_out, b, b_in), a, _sources_cm(a, a_out, b, b_in))[0]


def peak_pop(j: Join, a: Clip, sources: tuple[np.ndarray, np.ndarray]) -> tuple[float, int]:
    """The join's largest pop ratio over the body's joints (metrics.pop_ratios against the
    sources' positions, _sources_cm) and the joint."""
    lo, hi = max(0, j.first - 2), min(j.clip.n_frames, j.first + j.length + 2)
    pos = fk.positions(j.clip.slice(lo, hi)) * a.cm_per_unit
    r = metrics.pop_ratios(pos, j.first - lo, j.length, sources[0], sources[1], body_joints(a.skeleton))
    k = int(np.argmax(r))
    return float(r[k]), k


def unless_it_pops(
    j: Join, a: Clip, a_out: int, b: Clip, b_in: int, direct_join, what: str = "the pieces found"
) -> tuple[Join, list]:
    """A searched join and its warnings (warnings.check against the clips a and b), or the
    direct join (`direct_join()`, made only if needed) and its, where the pieces pop a joint
    past metrics.POP and the direct join pops less: the pieces of a database that has
    nothing like this pair are worse than none. Says so in the notes."""
    rep: dict = {}
    found = warnings.check(j.clip, j.first, j.length, a, a_out, b, b_in, report=rep)
    pop = rep.get("pop", np.zeros(1))
    worst = float(pop.max()) if len(pop) else 0.0
    if worst <= metrics.POP:
        return j, found
    d = direct_join()
    rep_d: dict = {}
    found_d = warnings.check(d.clip, d.first, d.length, a, a_out, b, b_in, report=rep_d)
    pop_d = rep_d.get("pop", np.zeros(1))
    got = float(pop_d.max()) if len(pop_d) else 0.0
    if got >= worst:
        return j, found
    name = a.skeleton.names[int(np.argmax(pop))]
    d.notes.append(f"{what} popped {name} {worst:.1f}x its peak in A and B: joined directly ({got:.1f}x)")
    return d, found_d


def _direct_at(a: Clip, a_out: int, b: Clip, b_in: int, L: int, seams: Seams, b_fixed: bool, notes, ends: Ends) -> Join:
    legs, ga = ends.legs, ends.ground_a
    move = Alignment.identity() if b_fixed else direct_move(a, a_out, b, b_in, L)
    bp = place(b, move) if not b_fixed else b
    sched = leg_schedule(a, a_out, bp, b_in, ends, seams.foot_alternating, L / a.fps) if legs.foot else {}
    rot, tr = direct_frames(a, a_out, bp, b_in, L, sched, legs)
    out = assemble(a, a_out, bp, b_in, rot, tr)
    first = a_out + 1
    masks = {}
    u = np.arange(1, L + 1) / (L + 1)
    for side, ((u0, u1), down_a, down_b) in sched.items():
        stay = (u0, u1) == (0.0, 1.0) and down_a and down_b
        for j in legs.effectors(side):
            m = np.zeros(out.n_frames, bool)
            m[first - 1] = down_a
            m[first + L] = down_b
            if stay:
                m[first : first + L] = True
            else:
                m[first : first + L] = (down_a & (u <= u0)) | (down_b & (u >= u1))
            masks[j] = m
    out, masks = _lock(out, first, L, masks, legs, seams, ga)
    return Join(out, first, L, move, "direct", [], list(notes or []), masks)


def _query(a: Clip, a_out: int, b: Clip, b_in: int, g: Group, lengths, target, b_fixed: bool, weights=None) -> Query:
    k = window_frames(g.fps)
    wa = window(a, a_out, k, True, g.fps)
    wb = window(b, b_in, 1 if b_fixed else k, False, g.fps)
    return Query(
        wa,
        wb,
        lengths,
        target,
        b_fixed,
        float(features.heading(wa[-1], g.body)),
        float(features.heading(wb[0], g.body)),
        g.body.root,
        weights,
    )


def searcher(g: Group) -> Searcher:
    """The group's searcher, made once."""
    return g.derived(Searcher)


def group_of(a: Clip, db: Database | Group, notes: list[str]) -> Group | None:
    """The group holding clips of A's skeleton; what is not searched, and why, in `notes`."""
    g = db if isinstance(db, Group) else db.group_for(a.skeleton, a)
    if isinstance(db, Database):
        other = db.others(a.skeleton)
        if other:
            notes.append(other)
    if g is None:
        notes.append(f"the database holds no clip of {a.name or 'A'}'s skeleton")
    return g


def lengths_of(a: Clip, g: Group, length: int | None) -> tuple[tuple[int, int], float | None]:
    """Frame counts (in the group's frames) a piece may have from its start to its end, and
    the one asked for: the transition's length, time-warped by up to WARP, or, when the
    length is chosen ("auto"), anything in AUTO_S."""
    if length is not None:
        target = (length + 1) * g.fps / a.fps
        return (max(2, int(np.floor(WARP[0] * target))), max(3, int(np.ceil(WARP[1] * target)))), target
    return (max(2, int(round(AUTO_S[0] * g.fps))), max(3, int(round(AUTO_S[1] * g.fps)))), None


def length_of(a: Clip, g: Group, piece) -> int:
    """The transition's frames when the best piece chooses them."""
    return max(1, int(round(piece.length * a.fps / g.fps)) - 1)


def find(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    db: Database | Group,
    length: int | None = None,
    b_fixed: bool = False,
    top_k: int = TOP_K,
    weights=None,
    look=None,
) -> tuple[list, Group | None, list[str], int]:
    """The pieces for a transition, the group searched, notes, and the transition length.
    `look(group, query, top_k)` finds them (default: the search; graph.find_paths for paths)."""
    notes: list[str] = []
    g = group_of(a, db, notes)
    if g is None:
        return [], None, notes, length or 0
    lengths, target = lengths_of(a, g, length)
    q = _query(a, a_out, b, b_in, g, lengths, target, b_fixed, weights)
    pieces = look(g, q, top_k) if look is not None else searcher(g).search(q, top_k)
    if length is None and pieces:
        length = length_of(a, g, pieces[0])
    return pieces, g, notes, length or 0


def _from_pieces(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    pieces: list,
    length: int,
    g: Group,
    seams: Seams,
    b_fixed: bool,
    average_k: int = AVERAGE,
    mode: str = "search",
    notes: list[str] | None = None,
    ends: Ends | None = None,
) -> Join:
    """Join A and B through pieces (each a search.Piece, or a graph path with the same
    fields): every piece time-warped to `length` frames, aligned onto A's end, bent onto
    A's and B's poses, and the first `average_k` averaged, with the direct interpolation
    as one more candidate of weight DIRECT_SHARE. `ends`: ends_of() the same cut points."""
    L = length
    n = L + 2
    use = pieces[: max(1, average_k)]
    roots = a.skeleton.roots
    move = Alignment.identity() if b_fixed else pieces_move(use, b, b_in)
    bp = place(b, move) if not b_fixed else b
    ends = ends or ends_of(a, a_out, b, b_in, g, short=b_fixed)
    legs, ga = ends.legs, ends.ground_a
    order = None
    if seams.foot_alternating and len(legs.foot) == 2:
        sched = leg_schedule(a, a_out, bp, b_in, ends, True, L / a.fps)
        if any(w != (0.0, 1.0) for w, _, _ in sched.values()):
            order = {s: w for s, (w, _, _) in sched.items()}
    poses = (
        a.rotations[a_out],
        a.translations[a_out, roots],
        bp.rotations[b_in],
        bp.translations[b_in, roots] * (bp.cm_per_unit / a.cm_per_unit),
    )
    lengths = seam_lengths(seams, use[0], a.fps, n)
    vel = (velocity(a, a_out, forward=False), velocity(bp, b_in, forward=True))
    direct = direct_frames(a, a_out, bp, b_in, L) if DIRECT_SHARE > 0 else None
    rot, tr = _bent_average(a, use, n, poses, seams.shape, lengths, legs, order, vel, direct)
    if direct is not None:
        # fingers: small, fast, and not what the pieces were chosen for; an average of
        # many pieces' fingers (or a piece with other hands) pops, A's and B's own do not
        fingers = finger_joints(a.skeleton)
        rot[1:-1, fingers] = direct[0][:, fingers]
    out = assemble(a, a_out, bp, b_in, rot[1:-1], tr[1:-1])
    first = a_out + 1
    masks = _piece_contacts(use, g, first, L, ends, out.n_frames)
    out, masks = _lock(out, first, L, masks, legs, seams, ga)
    return Join(out, first, L, move, mode, list(pieces), list(notes or []), masks)


def _bent_average(a: Clip, use: list, n: int, poses, shape: str, lengths, legs: Legs, order, vel, direct):
    """The pieces' motions bent onto A's and B's poses and averaged (n frames, both ends
    included), the direct interpolation `direct` counted as one more."""
    ease = ease_frames(a.fps, n)
    start_rot, start_root, end_rot, end_root = poses
    # joints without channels hold their rest pose in every piece, and fingers come from
    # the direct path: only the others are bent and averaged (a fifth of LAFAN1's joints
    # are End Sites, two thirds of a rig with fingers are fingers)
    J = a.n_joints
    keep = bent_joints(a.skeleton, direct is not None)
    at = np.full(J, -1)
    at[keep] = np.arange(len(keep))
    legs_k = Legs({s: at[js][at[js] >= 0] for s, js in legs.joints.items()}, legs.foot, legs.toe)
    vel_k = tuple(None if v is None else (v[0][keep], v[1]) for v in vel) if vel is not None else None
    rot, tr = piece_motions(use, a, n, keep)
    rots, trs = correct_many(
        rot,
        tr,
        start_rot[keep],
        start_root,
        end_rot[keep],
        end_root,
        [int(at[r]) for r in a.skeleton.roots],
        legs_k,
        order,
        vel_k,
        shape=shape,
        lengths=lengths,
        ease=ease,
        fps=a.fps,
    )
    w = np.ones(len(use))
    if direct is not None:
        # where the pieces disagree with each other, the plain path between A and B
        dr, dt = direct
        rots = np.concatenate([rots, np.concatenate([start_rot[None, keep], dr[:, keep], end_rot[None, keep]])[None]])
        trs = np.concatenate([trs, np.concatenate([trs[0, :1], dt[:, keep], trs[0, -1:]])[None]])
        w = np.r_[w, DIRECT_SHARE * w.sum()]
    mean_r, mean_t = average(rots, trs, w)
    out_r = np.broadcast_to(start_rot, (n, J, 4)).copy()
    out_t = np.broadcast_to(a.translations[-1], (n, J, 3)).copy()
    out_r[:, keep], out_t[:, keep] = mean_r, mean_t
    return out_r, out_t


def _piece_contacts(pieces, g: Group, first: int, L: int, ends: Ends, n_out: int) -> dict:
    """Planted feet over the joined clip's transition (frames first..first + L - 1): a vote
    of the pieces' own contacts (each time-warped as its motion was), and A's and B's at
    the seams."""
    cols = {int(j): k for k, j in enumerate(g.contact_joints)}
    legs = ends.legs
    masks = {}
    votes_all = None
    if cols:
        contacts = [p.contacts() for p in pieces]
        votes_all = np.sum(
            [c[np.round(np.linspace(0, len(c) - 1, L + 2)[1:-1]).astype(int)] for c in contacts], axis=0
        )  # (L, K)
    for side in legs.foot:
        for j in legs.effectors(side):
            m = np.zeros(n_out, bool)
            m[first - 1] = ends.down_a[side]
            m[first + L] = ends.down_b[side]
            if j in cols and votes_all is not None:
                m[first : first + L] = votes_all[:, cols[j]] >= VOTE * len(pieces)
            masks[j] = m
    return masks


def searched(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    db: Database | Group,
    length: int | None = None,
    seams: Seams = Seams(),
    b_fixed: bool = False,
    top_k: int = TOP_K,
    average_k: int = AVERAGE,
) -> Join:
    """Join A and B through the best pieces of the database (falls back to direct)."""
    check_cut(a, a_out, b, b_in)
    pieces, g, notes, L = find(a, a_out, b, b_in, db, length, b_fixed, top_k)
    if g is None or not usable(pieces, notes):
        return direct(a, a_out, b, b_in, length, seams, b_fixed, g, notes)
    j = from_pieces(a, a_out, b, b_in, pieces, L, g, seams, b_fixed, average_k, "search", notes)
    if b_fixed:  # an in-betweening target is one frame: no motion of B's to hold a pop to
        return j
    return unless_it_pops(
        j, a, a_out, b, b_in, lambda: direct(a, a_out, b, b_in, length, seams, b_fixed, g, list(notes))
    )[0]
