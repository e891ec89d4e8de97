"""Joining A's end to B's start (thesis 5.1). Every mode keeps A's frames up to the cut and
B's frames from its in-point exactly in local rotations, moves B by one rigid yaw and
ground translation (unless B is fixed, as an in-betweening target is), and inserts the
transition frames between them. The output is on A's skeleton, in A's units.

direct   the thesis' direct interpolation done well: cubic Hermite curves of the local
         rotations (on the shortest arc) and of the root, whose end tangents are A's and
         B's own velocities, so neither seam pops.
search   pieces C from the database (search.py), each time-warped to the transition's
         length, aligned onto A's end; the offsets left at the A-C and C-B seams are spread
         over the piece (linearly, by a crossfade over seam lengths chosen from the seam
         distances, or by inertialization, Bollo 2016); the top pieces are averaged.
foot alternation (thesis 5.1 (2)): a leg whose foot must step moves while the other foot
         stays planted, then the other way round; afterwards CCD IK (core.ik) holds every
         planted foot where it is planted, so nothing slides.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .. import contact, fk, ik, quat
from ..clip import Clip
from ..motion_root import body_joint, lift_motion, placement_joint, reference_chain
from ..resample import sample
from ..runs import longest_true_run, true_runs
from .distance import Alignment, distance

SHAPES = ("linear", "smooth", "crossfade", "inertialize")
WINDOW_S = 1.0 / 6.0  # the distance window at a seam (5 frames at 30 fps)
SEAM_MIN_S, SEAM_S_PER_CM = 0.1, 0.03  # crossfade seam length: this, plus this per cm of D
FALLBACK_CM = 30.0  # a best piece this far from A or B is no better than direct
STEP_CM = 5.0  # a foot that must move more than this between A and B steps
STEP_S = 0.25  # the shortest step of foot alternation
STAGGER = ((0.0, 0.55), (0.45, 1.0))  # the legs' windows, first and second, in u
LOW_CM, SLOW_CM_S = 2.0, 30.0  # a foot this low (above its ground) and slower (cm/s) is down
CLEAR_CM = 3.0  # a foot in the air is kept this far above its ground
MIN_PLANT_S = 0.1  # a foot low and still for less than this is not planted
VELOCITY_MATCH_S = 0.25  # A's and B's velocities carried into a piece's ends over this long
EASE_S = 0.1  # a linear spread eases in and out over this long
A_MAX_CM_S2 = 4000.0  # how hard a foot accelerates when the lock moves it (cm/s^2), at most
LOCK_SHARE, SOURCE_S = 0.75, 1.0  # and at most this share of its peak in this long of A and B
A_MIN_CM_S2 = 1500.0  # but may always accelerate this hard (a context of a planted foot shows no peak)
REACH = 0.97  # a foot is held only where the leg reaches, this nearly straight
ROUND_S = 0.025  # a foot's lift is rounded over this long (its corners would pop)
HOLD_CM = 10.0  # a planted foot is not held further than this from where it was
DECAY_S = 1.0  # how long A's and B's own velocities carry on into a direct transition


@dataclass(frozen=True)
class Seams:
    """How the transition is blended. `frames`: seam lengths at the A and B side for the
    crossfade (None: from the seam distance)."""

    shape: str = "linear"
    frames: tuple[int | None, int | None] = (None, None)
    foot_alternating: bool = True
    foot_lock: bool = True

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"seam shape is one of {', '.join(SHAPES)}, not {self.shape!r}")


@dataclass
class Join:
    """A[:first] + transition (length frames) + B moved by b_move (cm)."""

    clip: Clip
    first: int
    length: int
    b_move: Alignment
    mode: str
    pieces: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    planted: dict = field(default_factory=dict)  # foot joint -> (F,) bool used by the lock

    @property
    def transition(self) -> slice:
        return slice(self.first, self.first + self.length)


# --- small tools ------------------------------------------------------------------------------------


def _hermite(u):
    u = np.asarray(u, float)
    u2, u3 = u * u, u * u * u
    return 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def rotvec(q_from, q_to):
    """r with q_to = q_from exp(r / 2), on the shortest arc (radians, body frame)."""
    return 2.0 * quat.log(quat.canonical(quat.inv_mul(q_from, q_to)))


def from_rotvec(q, r):
    return quat.mul(q, quat.exp(0.5 * r))


def descendants(skeleton, j: int) -> list[int]:
    out = [j]
    for k in range(j + 1, skeleton.n_joints):
        if skeleton.parents[k] in out:
            out.append(k)
    return out


@dataclass
class Legs:
    """Per side ('L', 'R'): the leg's joints (thigh down), its foot and toe."""

    joints: dict
    foot: dict
    toe: dict

    @classmethod
    def of(cls, skeleton) -> Legs:
        limbs = contact.find_limbs(skeleton)
        joints, foot, toe = {}, {}, {}
        for side in ("L", "R"):
            f = limbs.foot.get(side)
            if f is None:
                continue
            chain = skeleton.chain(f)
            thigh = chain[-3] if len(chain) >= 3 else chain[-1]
            joints[side] = np.array(descendants(skeleton, thigh), int)
            foot[side] = f
            if side in limbs.toe:
                toe[side] = limbs.toe[side]
        return cls(joints, foot, toe)

    def reach(self, skeleton, side: str) -> float:
        """How far the leg reaches from its thigh joint to the ankle (file units)."""
        chain = skeleton.chain(self.foot[side], int(self.joints[side][0]))
        return float(sum(np.linalg.norm(skeleton.offsets[j]) for j in chain[1:]))

    def effectors(self, side: str) -> list[int]:
        return [self.foot[side]] + ([self.toe[side]] if side in self.toe else [])


def finger_joints(skeleton) -> np.ndarray:
    """The joints below each hand (fingers, their End Sites): none on a rig without hands."""
    hands = contact.find_limbs(skeleton).hand.values()
    return np.array(sorted({k for h in hands for k in descendants(skeleton, int(h))[1:]}), np.int64)


def place(clip: Clip, move: Alignment) -> Clip:
    """The clip turned and slid on the ground as a whole (cm)."""
    rot, tr = place_motion(clip.rotations, clip.translations, clip.skeleton, move, clip.cm_per_unit)
    return clip.with_motion(rot, tr)


def place_motion(rotations: np.ndarray, translations: np.ndarray, skeleton, move: Alignment, cm_per_unit: float):
    """Frames (F, J, 4) and (F, J, 3) turned and slid on the ground as a whole (`move`, cm):
    copies with the move applied at the roots, or, on a rig whose top joint has no channels
    to hold it, at the first joint below that has (core.motion_root.placement_joint), seen
    from its parents, which stand still."""
    rot = rotations.copy()
    tr = translations.copy()
    j = placement_joint(skeleton)
    p = int(skeleton.parents[j])
    if p < 0:
        roots = skeleton.roots
        rot[:, roots] = quat.mul(move.rotation, rot[:, roots])
        tr[:, roots] = move.apply(tr[:, roots], scale=1.0 / cm_per_unit)
        return rot, tr
    pr, pp = fk.forward(skeleton, rotations[:1], translations[:1], [p])
    pr, pp = pr[0, p], pp[0, p]
    world_r = quat.mul(pr, rot[:, j])
    world_p = quat.mul_vec(pr, tr[:, j]) + pp
    rot[:, j] = quat.mul(quat.inv(pr), quat.mul(move.rotation, world_r))
    tr[:, j] = quat.mul_vec(quat.inv(pr), move.apply(world_p, scale=1.0 / cm_per_unit) - pp)
    return rot, tr


def _positions_cm(clip: Clip, frames, joints=None) -> np.ndarray:
    """World positions (n, J, 3) in cm of those frames (of `joints` only, the rest NaN)."""
    frames = np.asarray(frames)
    return fk.forward(clip.skeleton, clip.rotations[frames], clip.translations[frames], joints)[1] * clip.cm_per_unit


def window_frames(fps: float) -> int:
    """Frames of a seam's distance window at `fps` (WINDOW_S)."""
    return max(2, int(round(WINDOW_S * fps)))


def window(clip: Clip, frame: int, k: int, before: bool, fps: float | None = None) -> np.ndarray:
    """World positions (k', J, 3) in cm of the k frames ending at (before) or starting at
    `frame`, sampled at `fps` (default the clip's), clipped to the frames there are."""
    step = 1.0 if fps is None else clip.fps / fps
    off = (np.arange(-k + 1, 1) if before else np.arange(k)) * step
    t = frame + off
    t = t[(t >= -1e-9) & (t <= clip.n_frames - 1 + 1e-9)]
    if step == 1.0:
        return _positions_cm(clip, np.round(t).astype(int))
    rot, tr = sample(clip.rotations, clip.translations, t)
    return fk.forward(clip.skeleton, rot, tr)[1] * clip.cm_per_unit


def _velocity(clip: Clip, frame: int, forward: bool, steps: int | None = None):
    """Per-frame angular velocities (J, 3) and root velocities (R, 3) at a frame: the mean
    step over the `steps` frames before it (or after it; default one), fewer where the
    clip has fewer; None where it has no other frame. One step is what a seam must carry
    on for C1 in frames; a mean over more lags behind a fast foot (at 120 fps, 4 frames
    popped Xia's feet 1.5x)."""
    steps = 1 if steps is None else steps
    k = min(steps, (clip.n_frames - 1 - frame) if forward else frame)
    if k < 1:
        return None
    a, b = (frame, frame + k) if forward else (frame - k, frame)
    roots = clip.skeleton.roots
    # the angular velocity at the seam's side: the last step's axis, the mean step's size
    # would mix frames; the mean of the k steps' rotation vectors is close enough for a
    # tangent (they are small)
    idx = np.arange(a, b + 1)
    r = rotvec(clip.rotations[idx[:-1]], clip.rotations[idx[1:]]).mean(axis=0)
    return r, (clip.translations[b, roots] - clip.translations[a, roots]) / k


# --- who stands on what ---------------------------------------------------------------------------


def ground_levels(clip: Clip, legs: Legs) -> dict:
    """Each foot and toe joint's height when down (file units), from the whole clip."""
    c = contact.detect(clip, ("foot", "toe"))
    return {int(j): float(g) for j, g in zip(c.joints, c.ground)}


def planted(clip: Clip, legs: Legs, ground: dict) -> dict:
    """Foot and toe joint -> (F,) bool: in contact (height and speed, core.contact)."""
    c = contact.detect(clip, ("foot", "toe"), ground_levels=ground)
    return {int(j): c.mask[:, k].copy() for k, j in enumerate(c.joints)}


def _planted_at(clip: Clip, frame: int, legs: Legs, ground: dict, side: str) -> bool:
    """Is the foot of `side` down at `frame`: its lowest joint near its ground level and,
    where there are neighbours, slow."""
    lo, hi = max(0, frame - 2), min(clip.n_frames, frame + 3)
    m = planted(clip.slice(lo, hi), legs, ground)
    return any(m[j][frame - lo] for j in legs.effectors(side) if j in m)


# --- direct ---------------------------------------------------------------------------------------------


@dataclass
class Ends:
    """What a join needs to know of A's end and B's start whatever the transition's length
    and pieces: the legs, each foot joint's ground level (file units) and, per side, whether
    the foot is down at A's out-point and at B's in-point. Heights and speeds do not change
    where B is placed on the ground, so B is looked at where it is."""

    legs: Legs
    ground_a: dict
    ground_b: dict
    down_a: dict
    down_b: dict

    @classmethod
    def of(cls, a: Clip, a_out: int, b: Clip, b_in: int, ground_a: dict, ground_b: dict, legs: Legs) -> Ends:
        return cls(
            legs,
            ground_a,
            ground_b,
            {s: _planted_at(a, a_out, legs, ground_a, s) for s in legs.foot},
            {s: _planted_at(b, b_in, legs, ground_b, s) for s in legs.foot},
        )


def _leg_schedule(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    ends: Ends,
    alternate: bool,
    length_s: float,
):
    """Per side: the window (u0, u1) of the transition in which the leg moves, and whether
    its foot is planted before (at A's end) and after (at B's start) that window."""
    sched = {}
    legs, down_a, down_b = ends.legs, ends.down_a, ends.down_b
    feet = list(legs.foot.values())
    pa = _positions_cm(a, [a_out], feet)[0]
    pb = _positions_cm(b, [b_in], feet)[0]
    travel = {s: float(np.linalg.norm((pa[legs.foot[s]] - pb[legs.foot[s]])[[0, 2]])) for s in legs.foot}
    for s in legs.foot:
        sched[s] = [(0.0, 1.0), down_a[s], down_b[s]]
    # both feet planted at both ends, and both must get somewhere else: interpolated at once
    # they would slide (or fly) together, so one steps while the other stays, then the
    # other (thesis 5.1 (2)), given time for two steps
    stepping = [s for s in legs.foot if travel[s] > STEP_CM and down_a[s] and down_b[s]]
    if alternate and len(stepping) == 2 and length_s >= 2 * STEP_S:
        first = max(stepping, key=lambda s: travel[s])
        second = "R" if first == "L" else "L"
        sched[first][0] = STAGGER[0]
        sched[second][0] = STAGGER[1]
    return sched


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
    (_decay_from_rest); the root on a cubic Hermite curve whose end tangents are A's and B's root
    velocities. A's motion carries on into the transition and arrives in B's: no pop at
    either seam. Where B has no next frame (an in-betweening target) its velocity is not
    known: the chord's is taken. A leg's joints move inside the leg's window of `schedule`
    and hold still outside it."""
    L = length
    T = L + 1
    decay = min(L, max(1, int(round((DECAY_S if decay_s is None else decay_s) * a.fps))))
    q0, q1 = a.rotations[a_out], b.rotations[b_in]
    r = rotvec(q0, q1)
    va = _velocity(a, a_out, forward=False)
    vb = _velocity(b, b_in, forward=True)
    t = np.arange(1, L + 1, dtype=float)
    u = t / T
    J = a.n_joints
    s = np.broadcast_to(u[:, None], (L, J)).copy()
    free = np.ones(J, bool)  # joints that move over the whole transition
    if schedule and legs:
        for side, ((u0, u1), _, _) in schedule.items():
            if (u0, u1) != (0.0, 1.0):
                js = legs.joints[side]
                s[:, js] = _smoothstep((u[:, None] - u0) / (u1 - u0))
                free[js] = False
    chord = r / T
    # the velocity offsets turn the slerp in its own (body) frame, where its angular
    # velocity is the chord all along; added to s r inside the exponential they would be
    # turned by it, and B's velocity would not be met where A's and B's poses differ much
    dv = np.zeros((L,) + r.shape)
    if va is not None:
        dv += _decay_from_rest((va[0] - chord) * free[:, None], T, decay)[1:]
    if vb is not None:
        dv += _decay_from_rest(-(vb[0] - chord) * free[:, None], T, decay)[::-1][:-1]
    rot = from_rotvec(from_rotvec(q0, s[..., None] * r), dv)
    tr = np.broadcast_to(a.translations[a_out], (L,) + a.translations.shape[1:]).copy()
    roots = a.skeleton.roots
    p0, p1 = a.translations[a_out, roots], b.translations[b_in, roots]
    pc = (p1 - p0) / T
    # the root's path: a cubic whose end tangents are A's and B's root velocities (the chord
    # where B's is not known): a body in motion goes on along a curve
    v0 = va[1] if va is not None else pc
    v1 = vb[1] if vb is not None else pc
    h00, h10, h01, h11 = _hermite(u)
    p = h00[:, None, None] * p0 + h10[:, None, None] * T * v0 + h01[:, None, None] * p1 + h11[:, None, None] * T * v1
    tr[:, roots] = p
    return rot, tr


def direct_move(a: Clip, a_out: int, b: Clip, b_in: int, length: int) -> Alignment:
    """Where B goes for a direct join: turned to face as A's end does (the distance's yaw
    between A's out-window and B's in-window) and slid so that its root arrives where A's
    root would be after the transition, going on at the mean of A's and B's speeds."""
    k = window_frames(a.fps)
    wa = window(a, a_out, k, True)
    wb = window(b, b_in, k, False, a.fps)
    n = min(len(wa), len(wb))  # a cut near a clip's end has fewer frames on that side
    from .distance import joint_weights

    _, al = distance(wa[len(wa) - n :], wb[:n], joint_weights(a.skeleton))
    turn = Alignment(al.theta, np.zeros(()), np.zeros(()))
    # the body's joint, wherever the rig has it (not a static reference above it); on a
    # lifted clip (core.motion_root) it is a root, and its translation is where it is
    root = body_joint(a.skeleton)
    pa = a.translations[a_out, root] * a.cm_per_unit
    pb = turn.apply(b.translations[b_in, root] * b.cm_per_unit)
    k = a.skeleton.roots.index(root)
    va = _velocity(a, a_out, forward=False)
    vb = _velocity(b, b_in, forward=True)
    vel = []
    if va is not None:
        vel.append(va[1][k] * a.cm_per_unit)
    if vb is not None:
        vel.append(turn.apply(vb[1][k] * b.cm_per_unit) * (b.fps / a.fps))
    v = np.mean(vel, axis=0) if vel else np.zeros(3)
    goal = pa + (length + 1) * v
    return Alignment(al.theta, np.asarray(goal[0] - pb[0]), np.asarray(goal[2] - pb[2]))


# --- pieces: placed, time-warped, offset-corrected, averaged -------------------------------------------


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


def eased_ramp(n: int, ease: int) -> np.ndarray:
    """0 at the first of n frames to 1 at the last, at a steady rate but for `ease` frames at
    each end where the rate rises from and falls back to 0 (a trapezoid of speed): linear,
    with no kink where the piece meets A or B."""
    i = np.arange(n, dtype=float)
    last = n - 1
    e = float(min(max(ease, 0), last // 2))
    if e < 1:
        return i / last
    v = np.minimum(1.0, np.minimum(i / e, (last - i) / e))  # speed at each frame
    w = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
    return w / w[-1]


def _seam_weights(
    n: int, J: int, shape: str, lengths: tuple[int, int], legs: Legs | None, order: dict | None, ease: int = 0
):
    """Share (n, J) of the start offset and of the end offset left at each frame, and the
    same for the roots' positions (n,)."""
    i = np.arange(n, dtype=float)
    last = n - 1
    if shape == "linear":
        w1 = eased_ramp(n, ease)
        w0 = 1.0 - w1
    elif shape == "smooth":
        w1 = _smoothstep(i / last)
        w0 = 1.0 - w1
    else:
        l0, l1 = max(lengths[0], 1), max(lengths[1], 1)
        w0 = 1.0 - _smoothstep(i / l0)
        w1 = _smoothstep((i - (last - l1)) / l1)
    W0 = np.repeat(w0[:, None], J, 1)
    W1 = np.repeat(w1[:, None], J, 1)
    if legs and order:  # foot alternation: the first leg's offsets settle in its half first
        for side, (u0, u1) in order.items():
            js = legs.joints[side]
            s = np.clip((i / last - u0) / (u1 - u0), 0.0, 1.0)
            W0[:, js] = (1.0 - s)[:, None] if shape == "linear" else (1.0 - _smoothstep(s))[:, None]
            W1[:, js] = s[:, None] if shape == "linear" else _smoothstep(s)[:, None]
    return W0, W1, w0, w1


def _quintic_decay(x0, v0, n_frames: int, length: int):
    """Bollo's inertialization: an offset x0 (...) moving at v0 per frame decays to rest over
    `length` frames by a quintic with zero velocity and acceleration at its end; (n, ...)."""
    x0 = np.asarray(x0, float)
    v0 = np.asarray(v0, float)
    # do not overshoot: a velocity towards zero shortens the decay (Bollo 2016)
    toward = (x0 * v0) < 0
    full = float(max(length, 1))
    t1 = np.where(toward, np.minimum(full, np.abs(-5.0 * x0 / np.where(toward, v0, 1.0))), full)
    t1 = np.maximum(t1, 1.0)
    a0 = (-8.0 * v0 * t1 - 20.0 * x0) / (t1 * t1)
    A = -(a0 * t1 * t1 + 6.0 * v0 * t1 + 12.0 * x0) / (2.0 * t1**5)
    B = (3.0 * a0 * t1 * t1 + 16.0 * v0 * t1 + 30.0 * x0) / (2.0 * t1**4)
    C = -(3.0 * a0 * t1 * t1 + 12.0 * v0 * t1 + 20.0 * x0) / (2.0 * t1**3)
    t = np.arange(n_frames, dtype=float).reshape((-1,) + (1,) * x0.ndim)
    x = A * t**5 + B * t**4 + C * t**3 + 0.5 * a0 * t * t + v0 * t + x0
    return np.where(t < t1, x, 0.0)


def _decay_from_rest(v0, n_frames: int, length: int):
    """An offset that starts at zero moving at v0 (...) and comes to rest at zero at t1 =
    length: x(t) = v0 t (1 - t / t1)^2, the cubic Hermite's tangent term, then 0; (n, ...).
    It changes the velocity by v0 with the least peak acceleration a C1 curve can, 4 v0 /
    t1: Bollo's quintic from rest, t (1 - t / t1)^4, takes twice that, and on the seams
    bench (bench/seams.py) popped on 12 joins of 36 against this one's 5, while LAFAN1's
    in-betweening figures held. One curve scales every joint's v0."""
    v0 = np.asarray(v0, float)
    t1 = float(max(length, 1))
    t = np.arange(n_frames, dtype=float)
    f = np.where(t < t1, t * (1.0 - t / t1) ** 2, 0.0)
    return f.reshape((-1,) + (1,) * v0.ndim) * v0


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
        D0 = _quintic_decay(d0, sv0, n, lengths[0])
        D1 = _quintic_decay(d1, sv1, n, lengths[1])[::-1]
        out_r = from_rotvec(rot, D0 + D1)
        tv0 = start_vel[1] - (tr[1, roots] - tr[0, roots]) if start_vel is not None else np.zeros_like(p0)
        tv1 = -(end_vel[1] - (tr[-1, roots] - tr[-2, roots])) if end_vel is not None else np.zeros_like(p1)
        out_t[:, roots] = (
            tr[:, roots] + _quintic_decay(p0, tv0, n, lengths[0]) + _quintic_decay(p1, tv1, n, lengths[1])[::-1]
        )
        out_r[0], out_r[-1] = start_rot, end_rot
        out_t[0, roots], out_t[-1, roots] = start_root, end_root
        return out_r, out_t
    W0, W1, w0, w1 = _seam_weights(n, J, shape, lengths, legs, order, ease)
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
        extra += _decay_from_rest(dv, n, k)
        extra_t += _decay_from_rest(start_vel[1] - (tr[1, roots] - tr[0, roots]), n, k)
    if end_vel is not None:
        dv = -(end_vel[0] - rotvec(rot[-2], rot[-1]))
        extra += _decay_from_rest(dv, n, k)[::-1]
        dt = -(end_vel[1] - (tr[-1, roots] - tr[-2, roots]))
        extra_t += _decay_from_rest(dt, n, k)[::-1]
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


# --- the foot lock -----------------------------------------------------------------------------------


def _runs_at_least(m: np.ndarray, k: int) -> np.ndarray:
    """m with its runs of True shorter than k frames cleared."""
    out = m.copy()
    for s, e in true_runs(m):
        if e - s < k:
            out[s:e] = False
    return out


def _plants(m: np.ndarray, from_a: bool, into_b: bool, step_far: np.ndarray, fps: float):
    """The contact runs [(s, e, anchor)] of a stretch of frames whose first is A's last (when
    from_a) and whose last is B's first (when into_b); anchor 'a' holds the foot where A has
    it, 'b' where B has it, 'land' where it lands. A run going on from A into B with the foot
    elsewhere in B (step_far) is a step: held at A, lifted, then held at B."""
    n = len(m)
    out = []
    for s, e in true_runs(m):
        touches_a, touches_b = from_a and s == 0, into_b and e == n
        if touches_a and touches_b:
            if step_far:
                swing = max(int(round(STEP_S * fps)), int(e - s) // 3)
                h = max(0, (int(e - s) - swing) // 2)
                if h:
                    out += [(s, s + h, "a"), (e - h, e, "b")]
            else:
                out.append((s, e, "ab"))
        elif touches_a:
            out.append((s, e, "a"))
        elif touches_b:
            out.append((s, e, "b"))
        else:
            out.append((s, e, "land"))
    return out


def _longest_run(m: np.ndarray) -> np.ndarray:
    """m with only its longest run of True left."""
    out = np.zeros_like(m)
    s, e = longest_true_run(m)
    out[s:e] = True
    return out


def _time_to_move(off: np.ndarray, cm_per_unit: float, fps: float, a_max_cm_s2: float = A_MAX_CM_S2, breaks=()) -> None:
    """Between two held stretches of `off` (NaN: not held), leave time for the change of
    offset to happen at no more than A_MAX_CM_S2: a smoothstep over g frames peaks at 6 d / g^2.
    Held frames next to a gap too short are let go (never the stretch's two ends)."""
    n = len(off)
    a_max = a_max_cm_s2 / fps**2
    known = ~np.isnan(off[:, 0])
    runs = [[s, e] for s, e in true_runs(known)]
    for k in breaks:  # known frames that are not one held stretch with their neighbours
        for i, (s, e) in enumerate(runs):
            if s < k < e:
                runs[i : i + 1] = [[s, k], [k, e]]
                break
    for r1, r2 in zip(runs[:-1], runs[1:]):
        while True:
            gap = r2[0] - (r1[1] - 1)
            delta = float(np.linalg.norm(off[r2[0]] - off[r1[1] - 1])) * cm_per_unit
            if gap >= np.sqrt(6.0 * delta / a_max) or delta < 1e-6:
                break
            can1 = r1[1] - r1[0] > 1 and r1[0] > 0 or (r1[0] == 0 and r1[1] - 1 > 0)
            can2 = r2[1] - r2[0] > 1 and r2[1] < n or (r2[1] == n and r2[0] < n - 1)
            if can1 and (not can2 or r1[1] - r1[0] >= r2[1] - r2[0]):
                r1[1] -= 1
                off[r1[1]] = np.nan
            elif can2:
                off[r2[0]] = np.nan
                r2[0] += 1
            else:
                break


def foot_offsets(
    ankle: np.ndarray,
    toe: np.ndarray | None,
    plants_: list,
    planted_toe: np.ndarray | None,
    cm_per_unit: float,
    ground_ankle=None,
    ground_toe=None,
    fps: float = 30.0,
    hip: np.ndarray | None = None,
    reach: float = 0.0,
    a_max_cm_s2: float = A_MAX_CM_S2,
):
    """How far (n, 3) the ankle must move at each frame of a stretch (its first and last
    frames fixed: A's last and B's first) so that the foot stays put while planted, moves
    smoothly between its plants, and clears the floor while it moves. While planted, the
    offset takes the ankle (or, with only the toe down, the toe) to its plant; between two
    plants the offset goes from the one's last to the other's first by a smoothstep; the
    stretch's ends have none. A plant is held only while that is within HOLD_CM."""
    n = len(ankle)
    hold = HOLD_CM / cm_per_unit
    off = np.full((n, 3), np.nan)
    off[0] = 0.0
    off[-1] = 0.0
    # the frame whose foot orientation a held frame keeps (-1: its own); a foot flat on the
    # ground does not roll, one on its toe does
    facing = np.full(n, -1, np.int64)
    for s, e, anchor in plants_:
        by_toe = toe is not None and planted_toe is not None and planted_toe[s:e].all() and anchor != "ab"
        pts = toe if by_toe and toe is not None else ankle
        if anchor == "a":
            goal = np.repeat(pts[0][None], e - s, 0)
        elif anchor == "b":
            goal = np.repeat(pts[-1][None], e - s, 0)
        elif anchor == "ab":
            u = np.linspace(0.0, 1.0, e - s)[:, None]
            goal = pts[s] + (pts[e - 1] - pts[s]) * u
        else:
            # a landing where the blend has none (the pieces' vote): where the foot is on
            # average over it, and none at all where the blended foot travels too far to
            # be standing there (catching it would pop the leg; the skate warning tells)
            goal = np.repeat(pts[s:e].mean(axis=0)[None], e - s, 0)
        o = goal - pts[s:e]
        far = np.hypot(o[:, 0], o[:, 2]) > hold
        if hip is not None:
            # a plant is held as long as the leg reaches it (not only HOLD_CM)
            far = np.linalg.norm(ankle[s:e] + o - hip[s:e], axis=-1) > REACH * reach
        if anchor == "land":
            # held where the blended foot comes within HOLD_CM of it (the longest such run)
            keep = _longest_run(~far & (np.hypot(o[:, 0], o[:, 2]) <= hold))
        elif anchor == "b":
            keep = np.ones(e - s, bool)
            bad = np.flatnonzero(far[::-1])
            if len(bad):
                keep[: e - s - int(bad[0])] = False
        else:
            keep = np.ones(e - s, bool)
            bad = np.flatnonzero(far)
            if len(bad) and anchor != "ab":
                keep[int(bad[0]) :] = False
        idx = np.arange(s, e)[keep]
        off[idx] = o[keep]
        if not by_toe and anchor != "ab":
            facing[idx] = {"a": 0, "b": n - 1}.get(anchor, s)
    # the stretch's fixed ends are stretches of their own unless a plant holds through them
    breaks = [
        k
        for k, through in ((1, any(s == 0 for s, _, _ in plants_)), (n - 1, any(e == n for _, e, _ in plants_)))
        if not through
    ]
    _time_to_move(off, cm_per_unit, fps, A_MAX_CM_S2, breaks)
    free = np.isnan(off[:, 0])  # not held: between plants, or a plant let go of
    held = ~free
    held[0] = held[-1] = False
    for s, e, _ in plants_:  # the stretch's ends count as held where a plant is
        held[s:e] |= ~free[s:e]
    facing[free] = -1
    free[0] = free[-1] = False
    _bridge(off)
    if ground_ankle is not None and CLEAR_CM > 0 and free.any():
        # a foot that moves clears the floor; the lift comes and goes with the swing
        clear = CLEAR_CM / cm_per_unit
        need = np.maximum(0.0, ground_ankle + clear - (ankle[:, 1] + off[:, 1]))
        if toe is not None and ground_toe is not None:
            need = np.maximum(need, ground_toe + clear - (toe[:, 1] + off[:, 1]))
        need = np.where(free, need, 0.0)
        a = a_max_cm_s2 / fps**2 / cm_per_unit  # the lift's largest acceleration, per frame^2
        for s, e in true_runs(free):
            if not need[s:e].any():
                continue
            # the lowest lift at least the need at every frame that accelerates no more than
            # a: the need dilated by a parabola, and rising from (and falling back to) the
            # ground at rest at the swing's ends
            t = np.arange(s, e, dtype=float)
            env = (need[s:e][None, :] - 0.5 * a * (t[:, None] - t[None, :]) ** 2).max(axis=1)
            # the corners where the pieces meet are rounded over ROUND_S; the lift starts and
            # ends that much inside the swing so that the rounding leaves it at rest there
            sigma = max(0.7, ROUND_S * fps)
            m = min(2.0 * sigma, (e - s) / 4.0)
            up = np.maximum(t - s + 1 - m, 0.0)
            down = np.maximum(e - t - m, 0.0)
            env = np.minimum(env, np.minimum(0.5 * a * up**2, 0.5 * a * down**2))
            env = np.clip(env, 0.0, 2.0 * clear)
            if len(env) > 2:
                env = gaussian_filter1d(env, sigma, mode="constant", cval=0.0)
            off[s:e, 1] += env
    return off, facing, held


def _bridge(off: np.ndarray) -> None:
    """Fill the NaN gaps of offsets (n, d) between known frames by cubic Hermite curves whose
    end tangents carry on the known runs' own rates (0 at the stretch's ends, where the
    offset stays 0): a planted foot lets go, and lands, with a continuous velocity (C1)
    rather than at once."""
    n = len(off)
    known = ~np.isnan(off[:, 0])
    k = np.flatnonzero(known)
    for k0, k1 in zip(k[:-1], k[1:]):
        if k1 - k0 < 2:
            continue
        m0 = off[k0] - off[k0 - 1] if 0 < k0 and known[k0 - 1] else np.zeros(off.shape[1])
        m1 = off[k1 + 1] - off[k1] if k1 < n - 1 and known[k1 + 1] else np.zeros(off.shape[1])
        T = float(k1 - k0)
        h00, h10, h01, h11 = _hermite((np.arange(k0 + 1, k1) - k0) / T)
        off[k0 + 1 : k1] = (
            h00[:, None] * off[k0] + h10[:, None] * T * m0 + h01[:, None] * off[k1] + h11[:, None] * T * m1
        )


def foot_turns(world: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """World rotations (n, 4) of a foot that keeps the orientation of frame facing[t] where
    that is given; between, the offsets from its own orientation slerp from one held frame
    to the next (none at the stretch's ends)."""
    n = len(world)
    off = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    known = np.zeros(n, bool)
    known[0] = known[-1] = True
    held = facing >= 0
    off[held] = quat.mul_inv(world[facing[held]], world[held])
    known |= held
    # between held frames, the offsets' rotation vectors on C1 curves (_bridge)
    r = quat.log(quat.canonical(off)) * 2.0
    r[~known] = np.nan
    _bridge(r)
    return quat.mul(quat.exp(0.5 * r), world)


def _feet_accel_cm_s2(clip: Clip, lo: int, hi: int, feet: list[int]) -> dict:
    """How hard the lock may move each foot over frames [lo, hi) (cm/s^2): at most
    A_MAX_CM_S2, and no harder than LOCK_SHARE of the foot's own peak in the SOURCE_S around
    them (A's and B's frames), so that the lock never accelerates a leg more than its clips
    do (but always A_MIN_CM_S2). One FK of both stretches for all the feet."""
    k = max(3, int(round(SOURCE_S * clip.fps)))
    parts = [(f0, f1) for f0, f1 in ((max(0, lo - k), lo), (hi, min(clip.n_frames, hi + k))) if f1 - f0 >= 3]
    if not parts:
        return {f: A_MAX_CM_S2 for f in feet}
    pos = _positions_cm(clip, np.concatenate([np.arange(f0, f1) for f0, f1 in parts]), feet)
    out = {}
    for f in feet:
        peak, at = 0.0, 0
        for f0, f1 in parts:
            p = pos[at : at + f1 - f0, f]
            peak = max(peak, float(np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max()) * clip.fps**2)
            at += f1 - f0
        out[f] = float(min(A_MAX_CM_S2, max(LOCK_SHARE * peak, A_MIN_CM_S2)))
    return out


def lock_feet(
    clip: Clip, lo: int, hi: int, planted_: dict, legs: Legs, ground: dict | None = None
) -> tuple[Clip, dict]:
    """Hold planted feet still over frames [lo, hi) of `clip` (the transition), the frames
    around them untouched (foot_offsets says where each ankle goes). A foot that is low and
    all but still is planted too, whatever `planted_` says. The leg (thigh, knee) takes the
    ankle there by CCD IK; the foot keeps the way it faced in the world (no twisting a foot to
    reach a toe). Returns the clip and, per foot and toe joint, the frames (F,) it is held."""
    a0, a1 = max(lo - 1, 0), min(hi + 1, clip.n_frames)
    sub = clip.slice(a0, a1)
    used = [j for side in legs.foot for j in legs.effectors(side) + [int(legs.joints[side][0])]]
    wrot, pos = fk.forward(sub.skeleton, sub.rotations, sub.translations, used)
    inner = slice(lo - a0, hi - a0)
    cm_ = clip.cm_per_unit
    targets = {}
    turned = {}
    held: dict = {}
    a_max = _feet_accel_cm_s2(clip, lo, hi, list(legs.foot.values()))
    for side, foot in legs.foot.items():
        toe = legs.toe.get(side)
        masks = {}
        for j in [x for x in (foot, toe) if x is not None]:
            m = planted_[j][a0:a1].copy() if j in planted_ else np.zeros(a1 - a0, bool)
            if ground is not None and j in ground:
                h = (pos[:, j, 1] - ground[j]) * cm_
                step = np.r_[np.inf, np.hypot(*np.diff(pos[:, j][:, [0, 2]], axis=0).T) * cm_]
                low = (h < LOW_CM) & (step < SLOW_CM_S / clip.fps)
                m[inner] |= _runs_at_least(low, max(2, int(round(MIN_PLANT_S * clip.fps))))[inner]
            masks[j] = m
        down = masks[foot] | (masks[toe] if toe is not None else False)
        far = np.hypot(*(pos[-1, foot] - pos[0, foot])[[0, 2]]) * cm_ > STEP_CM
        pl = _plants(down, a0 < lo, a1 > hi, far, clip.fps)
        off, facing, held_ = foot_offsets(
            pos[:, foot],
            pos[:, toe] if toe is not None else None,
            pl,
            masks[toe] & ~masks[foot] if toe is not None else None,
            cm_,
            ground.get(foot) if ground else None,
            ground.get(toe) if ground and toe is not None else None,
            clip.fps,
            pos[:, legs.joints[side][0]],
            legs.reach(clip.skeleton, side),
            a_max[foot],
        )
        turned[foot] = foot_turns(wrot[:, foot], facing)
        for j in [x for x in (foot, toe) if x is not None]:
            m = np.zeros(clip.n_frames, bool)
            m[a0:a1] = held_ & (masks[j] | (facing >= 0))
            held[j] = m
        f = np.arange(inner.start, inner.stop)
        f = f[np.linalg.norm(off[f], axis=-1) * cm_ > 1e-3]
        if len(f):
            targets[foot] = (f, pos[f, foot] + off[f])
    if targets:
        sub, _ = ik.lock(sub, targets, ramp=0, chain_length=3)  # the offsets ramp already
    # the feet face the world as foot_turns says (a held foot does not roll); the legs above
    # them took the ankles where they go
    parents = [int(clip.skeleton.parents[foot]) for foot in turned]
    new_rot = fk.forward(sub.skeleton, sub.rotations, sub.translations, parents)[0]
    rot = sub.rotations.copy()
    for foot, w in turned.items():
        p = int(clip.skeleton.parents[foot])
        rot[inner, foot] = quat.mul(quat.inv(new_rot[inner, p]), w[inner])
    sub = sub.with_motion(rot, sub.translations)
    rot = clip.rotations.copy()
    tr = clip.translations.copy()
    rot[lo:hi] = sub.rotations[inner]
    tr[lo:hi] = sub.translations[inner]
    return clip.with_motion(rot, tr), held


def assemble(a: Clip, a_out: int, b: Clip, b_in: int, rot: np.ndarray, tr: np.ndarray) -> Clip:
    """A[:a_out + 1] + the transition frames + B[b_in:], on A's skeleton and in A's units
    (B's root translations converted)."""
    brot = b.rotations[b_in:]
    btr = np.broadcast_to(a.translations[a_out], (b.n_frames - b_in,) + a.translations.shape[1:]).copy()
    tj = [j for j in range(a.n_joints) if b.skeleton.has_translation(j)]
    btr[:, tj] = b.translations[b_in:, tj] * (b.cm_per_unit / a.cm_per_unit)
    R = np.concatenate([a.rotations[: a_out + 1], rot, brot])
    T = np.concatenate([a.translations[: a_out + 1], tr, btr])
    return a.with_motion(R, T, name=f"{a.name}+{b.name}")
