"""Which joint carries the body.

Most rigs move their top joint (CMU's and LAFAN1's `Hips`). Some put a static joint above
it: Bandai Namco's `joint_Root` with six channels at zero on every frame, MotionBuilder's
`Reference`, a root that only holds an offset; the motion is then on a joint below. Two
answers, one per question:

motion_root(clip)   the joint whose channels carry the motion in this clip: the top joint
                    when it moves, else the first joint below it on the top chain that
                    does (`seam info` prints it, with the reason).
body_joint(skel)    the joint whose world transform a blend carries, whatever the take:
                    the first joint of the top chain with more than one child (the
                    pelvis, where legs and spine part). The joints above it are the
                    reference chain: no part of the body, never weighed in a distance,
                    and not counted when a join is measured. For most rigs it is the top
                    joint, and lifting (below) changes nothing.

Lifting re-expresses a motion so that the body joint is a root holding its world transform
and the reference chain stands at rest; lowering puts a lifted motion back under the
reference chain. Both are exact: the world pose of every body joint is the same.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import fk, quat
from .skeleton import POSITION_CHANNELS, Skeleton

MOVES_CM = 0.01  # a joint whose translation channels move less than this over a clip is still
MOVES_RAD = 1e-4  # and whose rotation changes less than this


@dataclass(frozen=True)
class MotionRoot:
    joint: int
    name: str
    reason: str


def top_chain(skeleton: Skeleton) -> list[int]:
    """The first root and its only children, down to (and with) the first joint that has
    more than one child; only the root where no joint branches (a plain chain)."""
    if not skeleton.roots:
        return []
    # the root with children (a lifted skeleton's reference joints are roots without)
    chain = [next((r for r in skeleton.roots if skeleton.children(r)), skeleton.roots[0])]
    while True:
        kids = skeleton.children(chain[-1])
        if len(kids) > 1:
            return chain
        if not kids:
            return chain[:1]
        chain.append(kids[0])


def body_joint(skeleton: Skeleton) -> int:
    chain = top_chain(skeleton)
    return chain[-1] if chain else 0


def reference_chain(skeleton: Skeleton) -> list[int]:
    """The joints above the body joint (none on most rigs)."""
    return top_chain(skeleton)[:-1]


def body_joints(skeleton: Skeleton) -> list[int]:
    """Every joint of the body: all but the reference chain (and, on a lifted skeleton, the
    roots it left without children). What a join is measured on."""
    off = set(reference_chain(skeleton)) | {r for r in skeleton.roots if not skeleton.children(r)}
    return [j for j in range(skeleton.n_joints) if j not in off]


def _moves(clip, j: int) -> bool:
    sk = clip.skeleton
    if sk.has_translation(j):
        span = np.ptp(clip.translations[:, j], axis=0).max() * clip.cm_per_unit
        if span > MOVES_CM:
            return True
    if sk.has_rotation(j) and clip.n_frames > 1:
        q = clip.rotations[:, j]
        if float(quat.angle_between(q[:1], q).max()) > MOVES_RAD:
            return True
    return False


def motion_root(clip) -> MotionRoot:
    """The joint carrying the clip's motion (see the module's doc), and why it is that one."""
    sk = clip.skeleton
    chain = top_chain(sk)
    if not chain:
        return MotionRoot(0, sk.names[0] if sk.names else "", "the skeleton has no root")
    top = chain[0]
    for k, j in enumerate(chain):
        if sk.has_translation(j) or sk.has_rotation(j):
            if _moves(clip, j):
                if k == 0:
                    return MotionRoot(j, sk.names[j], "the top joint, and it moves")
                above = ", ".join(sk.names[i] for i in chain[:k])
                return MotionRoot(j, sk.names[j], f"{above} above it never moves")
    last = chain[-1]
    if last == top:
        return MotionRoot(top, sk.names[top], "the top joint (nothing moves in this clip)")
    return MotionRoot(last, sk.names[last], "no joint of the top chain moves: the first that branches")


def placement_joint(skeleton: Skeleton) -> int:
    """The joint a rigid move of the whole clip is applied at: the top joint, or where it has
    no channels to hold one (a root that only holds an offset), the first joint below it on
    the top chain that has."""
    chain = top_chain(skeleton)
    for j in chain:
        if skeleton.channels[j]:
            return j
    return chain[0] if chain else 0


def lifted_skeleton(skeleton: Skeleton) -> Skeleton:
    """The skeleton with its body joint made a root (six channels) and the reference chain
    at rest in the origin; the same skeleton when there is no reference chain."""
    ref = reference_chain(skeleton)
    if not ref:
        return skeleton
    m = body_joint(skeleton)
    parents = skeleton.parents.copy()
    parents[m] = -1
    offsets = skeleton.offsets.copy()
    offsets[ref] = 0.0
    channels = list(skeleton.channels)
    rot_ch = tuple(c for c in channels[m] if c.endswith("rotation")) or ("Zrotation", "Xrotation", "Yrotation")
    channels[m] = POSITION_CHANNELS + rot_ch
    rest = skeleton.rest_rotations.copy()
    rest[ref] = [1.0, 0.0, 0.0, 0.0]
    return replace(skeleton, parents=parents, offsets=offsets, channels=channels, rest_rotations=rest)


def lift_motion(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray):
    """Local motion (..., J, 4) / (..., J, 3) re-expressed on lifted_skeleton(): the body
    joint holds its world transform, the reference chain identity and zero."""
    ref = reference_chain(skeleton)
    if not ref:
        return rotations, translations
    m = body_joint(skeleton)
    wr, wp = fk.forward(skeleton, rotations, translations, [m])
    rot = rotations.copy()
    tr = translations.copy()
    rot[..., m, :] = wr[..., m, :]
    tr[..., m, :] = wp[..., m, :]
    rot[..., ref, :] = [1.0, 0.0, 0.0, 0.0]
    tr[..., ref, :] = 0.0
    return rot, tr


def lift(clip):
    """The clip on lifted_skeleton() (itself when there is no reference chain)."""
    sk = clip.skeleton
    if not reference_chain(sk):
        return clip
    rot, tr = lift_motion(sk, clip.rotations, clip.translations)
    return clip.with_motion(rot, tr, skeleton=lifted_skeleton(sk))


def lower_motion(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray, ref_rot, ref_tr):
    """Lifted motion (n, J, .) put back on `skeleton`, its reference chain given (n, R, 4)
    and (n, R, 3): the body joint's local transform is its world one seen from its parent."""
    ref = reference_chain(skeleton)
    if not ref:
        return rotations, translations
    m = body_joint(skeleton)
    rot = rotations.copy()
    tr = translations.copy()
    rot[:, ref] = ref_rot
    tr[:, ref] = ref_tr
    p = int(skeleton.parents[m])
    pr, pp = fk.forward(skeleton, rot, tr, [p])
    pr, pp = pr[:, p], pp[:, p]
    rot[:, m] = quat.mul(quat.inv(pr), rotations[:, m])
    tr[:, m] = quat.mul_vec(quat.inv(pr), translations[:, m] - pp)
    return rot, tr
