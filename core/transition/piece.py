"""Stage 4 of a join: the transition's own frames. Takes A's end and B placed (stage 2),
the leg schedule of foot alternation (feet.leg_schedule) and the seams' curves (stage 3);
hands forward local rotations and translations of the frames between A's out-point and
B's in-point: the direct interpolation (direct_frames), or database pieces time-warped to
the transition's length and aligned onto A's end (piece_motions), bent so that they begin
at A's pose and end at B's (correct, correct_many), their velocities made A's and B's at
the seams (match_velocities), and averaged (average). Also whether the best piece is worth
joining through at all (usable).
"""

from __future__ import annotations

import numpy as np

from .. import quat
from ..clip import Clip
from ..motion_root import lift_motion, reference_chain
from .distance import Alignment, cm
from .ends import Legs, finger_joints, from_rotvec, rotvec, velocity
from .seams import decay_from_rest, hermite, quintic_decay, seam_weights, smoothstep

FALLBACK_CM = 30.0  # a best piece this far from A or B is no better than direct
VELOCITY_MATCH_S = 0.25  # A's and B's velocities carried into a piece's ends over this long
DECAY_S = 1.0  # how long A's and B's own velocities carry on into a direct transition


# --- direct ---------------------------------------------------------------------------------------------


def direct_frames(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    length: int,
    schedule: dict | None = None,
    legs: Legs | None = None,
    decay_s: float | None = None,
):
    """Local rotations (L, J, 4) and translations (L, J, 3) between A's frame a_out and B's
    frame b_in (B already where it should be): slerp of the local rotations on the shortest
    arc, turned at each end by an offset that starts at the difference between the clip's
    own angular velocity there and the slerp's and dies out over `decay_s` seconds
    (decay_from_rest); the root on a cubic Hermite curve whose end tangents are A's and B's root
    velocities. A's motion carries on into the transition and arrives in B's: no pop at
    either seam. Where B has no next frame (an in-betweening target) its velocity is not
    known: the chord's is taken. A leg's joints move inside the leg's window of `schedule`
    and hold still outside it."""
    L = length
    T = L + 1
    decay = min(L, max(1, int(round((DECAY_S if decay_s is None else decay_s) * a.fps))))
    q0, q1 = a.rotations[a_out], b.rotations[b_in]
    r = rotvec(q0, q1)
    va = velocity(a, a_out, forward=False)
    vb = velocity(b, b_in, forward=True)
    t = np.arange(1, L + 1, dtype=float)
    u = t / T
    J = a.n_joints
    s = np.broadcast_to(u[:, None], (L, J)).copy()
    free = np.ones(J, bool)  # joints that move over the whole transition
    if schedule and legs:
        for side, ((u0, u1), _, _) in schedule.items():
            if (u0, u1) != (0.0, 1.0):
                js = legs.joints[side]
                s[:, js] = smoothstep((u[:, None] - u0) / (u1 - u0))
                free[js] = False
    chord = r / T
    # the velocity offsets turn the slerp in its own (body) frame, where its angular
    # velocity is the chord all along; added to s r inside the exponential they would be
    # turned by it, and B's velocity would not be met where A's and B's poses differ much
    dv = np.zeros((L,) + r.shape)
    if va is not None:
        dv += decay_from_rest((va[0] - chord) * free[:, None], T, decay)[1:]
    if vb is not None:
        dv += decay_from_rest(-(vb[0] - chord) * free[:, None], T, decay)[::-1][:-1]
    rot = from_rotvec(from_rotvec(q0, s[..., None] * r), dv)
    tr = np.broadcast_to(a.translations[a_out], (L,) + a.translations.shape[1:]).copy()
    roots = a.skeleton.roots
    p0, p1 = a.translations[a_out, roots], b.translations[b_in, roots]
    pc = (p1 - p0) / T
    # the root's path: a cubic whose end tangents are A's and B's root velocities (the chord
    # where B's is not known): a body in motion goes on along a curve
    v0 = va[1] if va is not None else pc
    v1 = vb[1] if vb is not None else pc
    h00, h10, h01, h11 = hermite(u)
    p = h00[:, None, None] * p0 + h10[:, None, None] * T * v0 + h01[:, None, None] * p1 + h11[:, None, None] * T * v1
    tr[:, roots] = p
    return rot, tr


# --- pieces: time-warped, aligned onto A's end, offset-corrected, averaged -----------------------------


def piece_motion(piece, a: Clip, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A database piece as n frames of A's skeleton (its start and end included), time-
    warped to fit and aligned onto A's end: local rotations (n, J, 4) and translations (n, J, 3)
    in A's units (non-root joints on A's own offsets)."""
    rot, tr = piece_motions([piece], a, n)
    return rot[0], tr[0]


def piece_motions(pieces: list, a: Clip, n: int, joints=None) -> tuple[np.ndarray, np.ndarray]:
    """piece_motion of every piece at once: (P, n, J, 4) and (P, n, J, 3); of `joints` alone
    (their indices, the roots among them) where given."""
    g = pieces[0].group
    roots = a.skeleton.roots
    cols = np.arange(a.n_joints) if joints is None else np.asarray(joints, np.int64)
    sizes, rot_g, tr_g = _source_frames(pieces, cols, roots)
    # every piece's frames one after the other, sampled at once at each one's own times
    first = np.r_[0, np.cumsum(sizes)[:-1]]
    t = np.linspace(0.0, 1.0, n)[None, :] * (sizes[:, None] - 1.0)
    i0 = np.minimum(np.floor(t).astype(np.int64), sizes[:, None] - 1)
    i1 = np.minimum(i0 + 1, sizes[:, None] - 1)
    u = (t - i0).reshape(-1, 1)
    at = {int(j): k for k, j in enumerate(cols)}
    i0, i1 = (first[:, None] + i0).ravel(), (first[:, None] + i1).ravel()
    rot = quat.slerp(rot_g[i0], rot_g[i1], u)
    root_cm = (tr_g[i0] + (tr_g[i1] - tr_g[i0]) * u[..., None]) * g.cm_per_unit
    P = len(pieces)
    rot = rot.reshape((P, n) + rot.shape[1:])
    root_cm = root_cm.reshape((P, n) + root_cm.shape[1:])
    align = Alignment(*(np.array([getattr(p.align_a, k) for p in pieces], float) for k in ("theta", "x", "z")))
    tr = np.broadcast_to(a.translations[-1, cols], (P, n, len(cols), 3)).copy()
    rk = [at[r] for r in roots]
    tr[:, :, rk] = align.apply(root_cm) / a.cm_per_unit
    rot[:, :, rk] = quat.mul(align.rotation[:, None, None], rot[:, :, rk])
    return rot, tr


_SOURCE: list = []  # [(key, pieces, result)]: the last pieces' frames, for the next re-blend


def _source_frames(pieces: list, cols: np.ndarray, roots: list[int]):
    """The pieces' own frames one after the other: their sizes (P,), rotations of `cols`
    (F, C, 4) and translations of the roots (F, R, 3), on A's lifted skeleton where the
    group's has a reference chain. Kept for the same pieces (a drag re-blends them)."""
    key = (tuple(id(p) for p in pieces), cols.tobytes(), tuple(roots))
    hit = _SOURCE[0] if _SOURCE else None  # read once: the editor's worker renders too
    if hit is not None and hit[0] == key and all(x is y for x, y in zip(hit[1], pieces)):
        return hit[2]
    g = pieces[0].group
    motions = [p.motion() for p in pieces]
    rot_g = np.concatenate([r for r, _ in motions])
    tr_g = np.concatenate([x for _, x in motions])
    if reference_chain(g.skeleton):  # on A's lifted skeleton (core.motion_root), as A is
        rot_g, tr_g = lift_motion(g.skeleton, rot_g, tr_g)
    out = (np.array([len(r) for r, _ in motions]), rot_g[:, cols].copy(), tr_g[:, roots].copy())
    _SOURCE[:] = [(key, list(pieces), out)]  # one entry: a list assignment is atomic
    return out


def bent_joints(skeleton, fingers_elsewhere: bool) -> np.ndarray:
    """The joints whose motion a bent average computes: those with channels (the others hold
    their rest pose in every piece), but fingers' rotations where they come from elsewhere
    (`fingers_elsewhere`)."""
    rotated = set(int(j) for j in skeleton.rotated_joints)
    if fingers_elsewhere:
        rotated -= set(int(j) for j in finger_joints(skeleton))
    keep = rotated | set(int(j) for j in skeleton.translated_joints) | set(skeleton.roots)
    return np.array(sorted(keep), np.int64)


def correct(
    rot: np.ndarray,
    tr: np.ndarray,
    start_rot,
    start_root,
    end_rot,
    end_root,
    roots,
    shape: str,
    lengths: tuple[int, int],
    legs: Legs | None = None,
    order: dict | None = None,
    start_vel=None,
    end_vel=None,
    ease: int = 0,
    fps: float = 30.0,
):
    """A piece (n frames, start and end included) bent so that it begins at A's pose and
    ends at B's: the offsets at both seams spread over it by `shape`."""
    n, J = rot.shape[:2]
    d0 = rotvec(rot[0], start_rot)  # start offset, in each joint's frame
    d1 = rotvec(rot[-1], end_rot)
    p0 = start_root - tr[0, roots]
    p1 = end_root - tr[-1, roots]
    out_t = tr.copy()
    if shape == "inertialize":
        # offsets at each seam decay from the seam inwards, matching velocities there
        pv0 = rotvec(rot[0], rot[1])
        pv1 = rotvec(rot[-2], rot[-1])
        sv0 = start_vel[0] - pv0 if start_vel is not None else np.zeros_like(d0)
        sv1 = -(end_vel[0] - pv1) if end_vel is not None else np.zeros_like(d1)
        D0 = quintic_decay(d0, sv0, n, lengths[0])
        D1 = quintic_decay(d1, sv1, n, lengths[1])[::-1]
        out_r = from_rotvec(rot, D0 + D1)
        tv0 = start_vel[1] - (tr[1, roots] - tr[0, roots]) if start_vel is not None else np.zeros_like(p0)
        tv1 = -(end_vel[1] - (tr[-1, roots] - tr[-2, roots])) if end_vel is not None else np.zeros_like(p1)
        out_t[:, roots] = (
            tr[:, roots] + quintic_decay(p0, tv0, n, lengths[0]) + quintic_decay(p1, tv1, n, lengths[1])[::-1]
        )
        out_r[0], out_r[-1] = start_rot, end_rot
        out_t[0, roots], out_t[-1, roots] = start_root, end_root
        return out_r, out_t
    W0, W1, w0, w1 = seam_weights(n, J, shape, lengths, legs, order, ease)
    out_r = from_rotvec(rot, W0[..., None] * d0 + W1[..., None] * d1)
    out_t = tr.copy()
    out_t[:, roots] = tr[:, roots] + w0[:, None, None] * p0 + w1[:, None, None] * p1
    return match_velocities(out_r, out_t, roots, start_vel, end_vel, fps)


def correct_many(
    rot: np.ndarray, tr: np.ndarray, start_rot, start_root, end_rot, end_root, roots, legs, order, vel, **kw
):
    """correct() of P pieces at once, (P, n, J, 4) and (P, n, J, 3): the pieces side by side
    as P times J joints of one motion, which is what correct() does joint by joint."""
    P, n, J = rot.shape[:3]
    R = len(roots)
    fold_r = rot.transpose(1, 0, 2, 3).reshape(n, P * J, 4)
    fold_t = tr.transpose(1, 0, 2, 3).reshape(n, P * J, 3)
    shift = (np.arange(P)[:, None] * J).ravel()

    def joints(js):
        return (np.arange(P)[:, None] * J + np.asarray(js)[None, :]).ravel()

    legs_f = Legs({s: joints(js) for s, js in legs.joints.items()}, legs.foot, legs.toe) if legs else None
    tile_v = None
    if vel is not None:
        tile_v = tuple(None if v is None else (np.tile(v[0], (P, 1)), np.tile(v[1], (P, 1))) for v in vel)
    r, t = correct(
        fold_r,
        fold_t,
        np.tile(start_rot, (P, 1)),
        np.tile(start_root, (P, 1)),
        np.tile(end_rot, (P, 1)),
        np.tile(end_root, (P, 1)),
        joints(roots) if R else shift,
        legs=legs_f,
        order=order,
        start_vel=tile_v[0] if tile_v else None,
        end_vel=tile_v[1] if tile_v else None,
        **kw,
    )
    return r.reshape(n, P, J, 4).transpose(1, 0, 2, 3), t.reshape(n, P, J, 3).transpose(1, 0, 2, 3)


def match_velocities(rot: np.ndarray, tr: np.ndarray, roots, start_vel, end_vel, fps: float):
    """A motion (n frames, its first and last fixed) whose velocity at either end is made
    A's (start_vel) and B's (end_vel), where given: the difference added as an offset that
    starts at zero with that velocity and dies out over VELOCITY_MATCH_S (a quintic, Bollo
    2016), so that nothing pops at the seams."""
    n = len(rot)
    if n < 3:
        return rot, tr
    k = max(1, min(n - 1, int(round(VELOCITY_MATCH_S * fps))))
    extra = np.zeros(rot.shape[:-1] + (3,))
    extra_t = np.zeros(tr[:, roots].shape)
    if start_vel is not None:
        dv = start_vel[0] - rotvec(rot[0], rot[1])
        extra += decay_from_rest(dv, n, k)
        extra_t += decay_from_rest(start_vel[1] - (tr[1, roots] - tr[0, roots]), n, k)
    if end_vel is not None:
        dv = -(end_vel[0] - rotvec(rot[-2], rot[-1]))
        extra += decay_from_rest(dv, n, k)[::-1]
        dt = -(end_vel[1] - (tr[-1, roots] - tr[-2, roots]))
        extra_t += decay_from_rest(dt, n, k)[::-1]
    # the offsets are zero but for k frames at either end: the frames between stay as they are
    out_r = rot.copy()
    ends = np.r_[0 : min(k, n), max(n - k, k) : n] if 2 * k < n else slice(None)
    out_r[ends] = from_rotvec(rot[ends], extra[ends])
    out_t = tr.copy()
    out_t[:, roots] = tr[:, roots] + extra_t
    return out_r, out_t


def average(rots: np.ndarray, trs: np.ndarray, weights: np.ndarray):
    """Weighted mean of K motions (K, n, J, 4) / (K, n, J, 3) that all begin at one pose.
    Each motion's quaternions are made continuous in time and put on the hemisphere of the
    first motion at the start; a joint of a motion that then ends on the other hemisphere
    than the first motion's (it turned the other way round, by more than half a turn) is
    left out of that joint's mean, which would otherwise cancel out."""
    w = np.asarray(weights, float)
    q = quat.unroll(np.asarray(rots, float), axis=1)
    q = q * np.where(np.sum(q[:, :1] * q[:1, :1], axis=-1, keepdims=True) < 0, -1.0, 1.0)
    same = np.sum(q[:, -1] * q[:1, -1], axis=-1) >= 0  # (K, J)
    wj = w[:, None] * same  # (K, J)
    wj = wj / wj.sum(axis=0, keepdims=True)
    mean_q = quat.normalize(np.einsum("kj,knjc->njc", wj, q))
    wt = w / w.sum()
    return mean_q, np.einsum("k,k...->...", wt, trs)


def usable(pieces: list, notes: list[str]) -> bool:
    """Whether a join goes through `pieces` (best first): there are some, and the best is
    within FALLBACK_CM of A and of B; if not, why not in `notes`."""
    if not pieces:
        notes.append("no piece of the database fits: joined directly")
        return False
    best = pieces[0]
    worst_seam = max(cm(best.cost_a), cm(best.cost_b))
    if worst_seam > FALLBACK_CM:
        notes.append(f"the best piece is {worst_seam:.1f} cm from A or B (more than {FALLBACK_CM:g}): joined directly")
        return False
    return True
