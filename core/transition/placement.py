"""Stage 2 of a join: where B goes. Takes A's end and B's start (and, for a join through
pieces, the pieces chosen); hands forward an Alignment: the one yaw and ground translation
(cm) that moves B as a whole onto A's path (direct_move, pieces_move), and B so moved
(place, place_motion). B's frames are otherwise its own.
"""

from __future__ import annotations

import numpy as np

from .. import fk, quat
from ..clip import Clip
from ..motion_root import body_joint, placement_joint
from .distance import Alignment, distance, joint_weights
from .ends import velocity, window, window_frames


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


def direct_move(a: Clip, a_out: int, b: Clip, b_in: int, length: int) -> Alignment:
    """Where B goes for a direct join: turned to face as A's end does (the distance's yaw
    between A's out-window and B's in-window) and slid so that its root arrives where A's
    root would be after the transition, going on at the mean of A's and B's speeds."""
    k = window_frames(a.fps)
    wa = window(a, a_out, k, True)
    wb = window(b, b_in, k, False, a.fps)
    n = min(len(wa), len(wb))  # a cut near a clip's end has fewer frames on that side
    _, al = distance(wa[len(wa) - n :], wb[:n], joint_weights(a.skeleton))
    turn = Alignment(al.theta, np.zeros(()), np.zeros(()))
    # the body's joint, wherever the rig has it (not a static reference above it); on a
    # lifted clip (core.motion_root) it is a root, and its translation is where it is
    root = body_joint(a.skeleton)
    pa = a.translations[a_out, root] * a.cm_per_unit
    pb = turn.apply(b.translations[b_in, root] * b.cm_per_unit)
    k = a.skeleton.roots.index(root)
    va = velocity(a, a_out, forward=False)
    vb = velocity(b, b_in, forward=True)
    vel = []
    if va is not None:
        vel.append(va[1][k] * a.cm_per_unit)
    if vb is not None:
        vel.append(turn.apply(vb[1][k] * b.cm_per_unit) * (b.fps / a.fps))
    v = np.mean(vel, axis=0) if vel else np.zeros(3)
    goal = pa + (length + 1) * v
    return Alignment(al.theta, np.asarray(goal[0] - pb[0]), np.asarray(goal[2] - pb[2]))


def pieces_move(use: list, b: Clip, b_in: int) -> Alignment:
    """B goes where the pieces end: each piece's end aligned onto B, inverted, after the
    piece's own alignment onto A; the mean of those."""
    ms = [p.align_b.inverse().then(p.align_a) for p in use]
    th = np.angle(np.mean([np.exp(1j * float(m.theta)) for m in ms]))
    root_b = b.translations[b_in, body_joint(b.skeleton)] * b.cm_per_unit  # a root: B is lifted
    land = np.mean([m.apply(root_b) for m in ms], axis=0)
    at = Alignment(np.asarray(th), np.zeros(()), np.zeros(())).apply(root_b)
    return Alignment(np.asarray(th), np.asarray(land[0] - at[0]), np.asarray(land[2] - at[2]))
