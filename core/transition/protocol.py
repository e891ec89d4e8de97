"""The LAFAN1 in-betweening protocol (Harvey et al. 2020) on clips of one skeleton: windows
of 65 frames, one every 40; each window's root X/Z centred on its mean and turned about +Y
so that the root's local Y axis, projected on the ground, points along +X at the last
context frame (9); frames 0-9 are context, 10 .. 9+n are generated, 10+n is the target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fk, quat
from ..clip import Clip
from ..skeleton import Skeleton

WINDOW, OFFSET, CONTEXT = 65, 40, 10
LENGTHS = (5, 15, 30, 45)


@dataclass
class Windows:
    """Normalised windows of one or more clips: local rotations (B, T, J, 4), translations
    (B, T, J, 3), where each came from (clip name, first frame)."""

    rotations: np.ndarray
    translations: np.ndarray
    origin: list[tuple[str, int]]

    def __len__(self) -> int:
        return len(self.rotations)


def ground_yaw(v: np.ndarray) -> np.ndarray:
    """The yaw quaternions taking +X onto the ground projections of v (..., 3)."""
    f = v * np.array([1.0, 0.0, 1.0])
    f /= np.maximum(np.linalg.norm(f, axis=-1, keepdims=True), 1e-12)
    return quat.normalize(quat.between(np.broadcast_to([1.0, 0.0, 0.0], f.shape), f))


def windows(clip: Clip, window: int = WINDOW, offset: int = OFFSET, context: int = CONTEXT) -> Windows:
    """The protocol's windows of a clip (local quaternions sign-continuous over the clip)."""
    rot = quat.unroll(clip.rotations)
    root = clip.skeleton.roots[0]
    starts = list(range(0, clip.n_frames - window, offset))
    R, T = [], []
    for s in starts:
        r = rot[s : s + window].copy()
        t = clip.translations[s : s + window].copy()
        t[:, root, [0, 2]] -= t[:, root, [0, 2]].mean(axis=0)
        yaw = ground_yaw(quat.mul_vec(r[context - 1, root], np.array([0.0, 1.0, 0.0])))
        inv = quat.inv(yaw)
        r[:, root] = quat.mul(inv, r[:, root])
        t[:, root] = quat.mul_vec(inv, t[:, root])
        R.append(r)
        T.append(t)
    J = clip.n_joints
    return Windows(
        np.array(R).reshape(-1, window, J, 4), np.array(T).reshape(-1, window, J, 3), [(clip.name, s) for s in starts]
    )


def join(ws: list[Windows]) -> Windows:
    return Windows(
        np.concatenate([w.rotations for w in ws]),
        np.concatenate([w.translations for w in ws]),
        [o for w in ws for o in w.origin],
    )


def global_motion(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray, joints):
    """Global quaternions (sign-continuous along time) and positions of `joints`, with
    translations of non-root joints taken from `skeleton`'s offsets (the database's bones)."""
    tr = np.broadcast_to(skeleton.offsets, translations.shape).copy()
    roots = skeleton.roots
    tr[..., roots, :] = translations[..., roots, :]
    wr, wp = fk.forward(skeleton, rotations, tr)
    wr = quat.unroll(wr[..., joints, :], axis=-3)
    return wr, wp[..., joints, :]


def zero_velocity(rot: np.ndarray, tr: np.ndarray, n: int, context: int = CONTEXT):
    """The last context frame held for the n generated frames (B, n, J, .)."""
    return (np.repeat(rot[:, context - 1 : context], n, axis=1), np.repeat(tr[:, context - 1 : context], n, axis=1))


def interpolation(rot: np.ndarray, tr: np.ndarray, n: int, context: int = CONTEXT):
    """Slerp of local rotations and lerp of the root between the last context frame and the
    target (the benchmark's interpolation baseline)."""
    a, b = rot[:, context - 1], rot[:, context + n]
    u = (np.arange(1, n + 1) / (n + 1))[None, :, None]
    r = quat.slerp(a[:, None], b[:, None], u)
    t0, t1 = tr[:, context - 1], tr[:, context + n]
    t = t0[:, None] + (t1 - t0)[:, None] * u[..., None]
    return r, t
