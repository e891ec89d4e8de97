"""The left/right mirror of a clip, on the same skeleton.

For a skeleton whose rest pose is symmetric under a reflection M of one local axis (the
offset of every left joint is M times its right twin's), the mirrored motion is M R M for
every local rotation (a rotation about n by phi becomes one about -M n: the quaternion
(w, v) becomes (w, -M v)) and M t for every translation, with left and right joints
swapped; world positions are then mirrored by the same M. A database with the mirror of
every clip offers each step with either foot.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..clip import Clip
from ..motion_root import reference_chain
from ..skeleton import Skeleton

_SWAPS = [("Left", "Right"), ("left", "right"), ("LEFT", "RIGHT")]
# a side letter as a prefix or an affix: LHipJoint, lhumerus, CC_Base_L_Thigh, Bip01 L Foot
_AFFIX = [
    (re.compile(r"^([LlRr])(?=[A-Z_a-z])"), 1),
    (re.compile(r"_([LlRr])(?=$|_)"), 1),
    (re.compile(r" ([LR]) "), 1),
]
_OTHER = {"L": "R", "R": "L", "l": "r", "r": "l"}


def _twin_names(name: str) -> list[str]:
    """Names the joint's left/right twin may have, most likely first."""
    out = []
    for a, b in _SWAPS:
        if a in name:
            out.append(name.replace(a, b))
        elif b in name:
            out.append(name.replace(b, a))
    for pattern, g in _AFFIX:
        m = pattern.search(name)
        if m:
            out.append(name[: m.start(g)] + _OTHER[m.group(g)] + name[m.end(g) :])
    return out


@dataclass
class Symmetry:
    """How a skeleton mirrors: each joint's twin and the local axis reflected (0, 1, 2)."""

    twin: np.ndarray
    axis: int

    @property
    def sign(self) -> np.ndarray:
        s = np.ones(3)
        s[self.axis] = -1.0
        return s


def symmetry(skeleton: Skeleton, tolerance: float = 0.1) -> Symmetry | None:
    """The skeleton's left/right symmetry, or None when its joints cannot be paired by name
    or its rest offsets are not mirror images (within `tolerance` of each bone's length
    plus 3% of the longest bone: captured skeletons are a little lopsided, and a mirrored
    piece is played on the query's own bones anyway)."""
    names = skeleton.names
    index = {n: j for j, n in enumerate(names)}
    twin = np.arange(skeleton.n_joints)
    for j, n in enumerate(names):
        for t in _twin_names(n):
            if t in index:
                twin[j] = index[t]
                break
    if np.all(twin == np.arange(len(names))) or np.any(twin[twin] != np.arange(len(names))):
        return None
    p = skeleton.parents
    if np.any(np.where(p >= 0, twin[np.maximum(p, 0)], -1) != p[twin]):
        return None
    # a translated joint's offset is replaced by its motion, and an End Site carries no
    # motion: only the other joints' offsets must mirror
    ends = set(int(e) for e in skeleton.end_sites)
    # (nor the reference chain above the body: mirrored, it only moves the clip on the ground)
    ref = set(reference_chain(skeleton))
    fixed = np.array([not skeleton.has_translation(j) and j not in ends and j not in ref for j in range(len(names))])
    off = skeleton.offsets
    length = np.linalg.norm(off, axis=1)
    scale = max(float(length.max()), 1e-9)
    if skeleton.rest_rotations is not None and not np.allclose(
        skeleton.rest_rotations, [1.0, 0.0, 0.0, 0.0], atol=1e-6
    ):
        return None
    best: tuple[float, int] = (np.inf, 0)
    for axis in range(3):
        s = np.ones(3)
        s[axis] = -1.0
        err = np.linalg.norm(off[twin] - off * s, axis=1)
        worst = float(np.max((err - tolerance * length - 0.03 * scale)[fixed], initial=-1.0))
        if worst < best[0]:
            best = (worst, axis)
    return Symmetry(twin, best[1]) if best[0] <= 0 else None


def rotations(q: np.ndarray, sym: Symmetry) -> np.ndarray:
    """Mirrored local rotations (..., J, 4)."""
    # joint i of the mirror is the mirror of joint twin[i] (twin is its own inverse)
    flip = np.r_[1.0, -sym.sign].astype(q.dtype)
    return np.take(q, sym.twin, axis=-2) * flip


def vectors(v: np.ndarray, sym: Symmetry) -> np.ndarray:
    """Mirrored per-joint vectors (..., J, 3): translations, or world positions."""
    return np.take(v, sym.twin, axis=-2) * sym.sign.astype(v.dtype)


def clip(c: Clip, sym: Symmetry | None = None) -> Clip:
    """The clip's mirror image on its own skeleton."""
    sym = sym or symmetry(c.skeleton)
    if sym is None:
        raise ValueError(f"{c.name or 'clip'}: its skeleton is not left/right symmetric")
    return c.with_motion(rotations(c.rotations, sym), vectors(c.translations, sym), name=f"{c.name} (mirrored)")
