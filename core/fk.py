"""Forward kinematics: world rotations and positions from parent-local motion.

All frames at once loop over depth levels of the skeleton (joints of one level are
independent), never over frames. One frame for scrubbing uses 3x3 matrices, which
are cheaper than quaternion algebra at that size.
"""

from __future__ import annotations

import numpy as np

from . import quat
from .clip import Clip
from .skeleton import Skeleton


def _mul_cm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion product on component-major blocks (k, 4, n)."""
    aw, ax, ay, az = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    bw, bx, by, bz = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    out = np.empty(a.shape)
    out[:, 0] = aw * bw - ax * bx - ay * by - az * bz
    out[:, 1] = aw * bx + ax * bw + ay * bz - az * by
    out[:, 2] = aw * by - ax * bz + ay * bw + az * bx
    out[:, 3] = aw * bz + ax * by - ay * bx + az * bw
    return out


def _rotate_add_cm(q: np.ndarray, v: np.ndarray, base: np.ndarray) -> np.ndarray:
    """base + q v q^-1 on component-major blocks: q (k, 4, n), v and base (k, 3, n)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    tx = y * vz - z * vy  # t = 2 u x v
    tx += tx
    ty = z * vx - x * vz
    ty += ty
    tz = x * vy - y * vx
    tz += tz
    out = np.empty(v.shape)
    out[:, 0] = base[:, 0] + vx + w * tx + y * tz - z * ty
    out[:, 1] = base[:, 1] + vy + w * ty + z * tx - x * tz
    out[:, 2] = base[:, 2] + vz + w * tz + x * ty - y * tx
    return out


def forward(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray, joints=None):
    """World rotations (..., J, 4) and positions (..., J, 3) of local motion (..., J, 4/3).
    `joints`: only those (and their ancestors) are computed, the same numbers as for all;
    the other rows are NaN (IK and blending want a few joints of a few frames, often).

    Frames go in blocks, each turned component-major (J, 4, n) so that every operation
    runs on contiguous rows that stay in cache; within a block the loop is over depth
    levels. (Per-joint quaternion calls on the frame-major arrays are several times
    slower: their strided rows miss the cache.)"""
    lead = rotations.shape[:-2]
    J = rotations.shape[-2]
    rot = rotations.reshape(-1, J, 4)
    tr = np.broadcast_to(translations, lead + (J, 3)).reshape(-1, J, 3)
    N = rot.shape[0]
    plan = _plan(skeleton) if joints is None else _plan_for(skeleton, tuple(sorted({int(j) for j in joints})))
    wrot = np.empty((N, J, 4)) if joints is None else np.full((N, J, 4), np.nan)
    wpos = np.empty((N, J, 3)) if joints is None else np.full((N, J, 3), np.nan)
    widest = max((len(lv) for lv, _ in plan), default=1)
    block = int(np.clip(4096 // widest, 64, 2048))  # keep temporaries small (< 128 KiB)
    for f0 in range(0, N, block):
        f1 = min(N, f0 + block)
        R = rot[f0:f1].transpose(1, 2, 0).copy()
        T = tr[f0:f1].transpose(1, 2, 0).copy()
        WR = np.empty_like(R)
        WP = np.empty_like(T)
        for level, p in plan:
            if p is None:
                WR[level] = R[level]
                WP[level] = T[level]
                continue
            prot = WR[p]
            WR[level] = _mul_cm(prot, R[level])
            WP[level] = _rotate_add_cm(prot, T[level], WP[p])
        if joints is None:
            wrot[f0:f1] = WR.transpose(2, 0, 1)
            wpos[f0:f1] = WP.transpose(2, 0, 1)
        else:
            done = np.concatenate([lv for lv, _ in plan]) if plan else np.zeros(0, np.int64)
            wrot[f0:f1, done] = WR[done].transpose(2, 0, 1)
            wpos[f0:f1, done] = WP[done].transpose(2, 0, 1)
    return wrot.reshape(lead + (J, 4)), wpos.reshape(lead + (J, 3))


def _plan_for(skeleton: Skeleton, joints: tuple[int, ...]) -> list:
    """_plan() kept to `joints` and their ancestors."""
    key = (id(skeleton), joints)
    hit = _PLANS.get(key)
    if hit is not None and hit[0] is skeleton:
        return hit[1]
    need = np.zeros(skeleton.n_joints, bool)
    for j in joints:
        need[skeleton.chain(j)] = True
    plan = []
    for level, p in _plan(skeleton):
        keep = need[level]
        if keep.any():
            plan.append((level[keep], None if p is None else p[keep]))
    _PLANS[key] = (skeleton, plan)
    return plan


_PLANS: dict = {}  # id(skeleton) (or it and the joints wanted) -> (skeleton, plan)


def _plan(skeleton: Skeleton) -> list[tuple[np.ndarray, np.ndarray | None]]:
    """(joints, their parents) per depth level; roots as their own step (parents None).
    Made once per skeleton (FK of a few frames runs often: IK, blending)."""
    hit = _PLANS.get(id(skeleton))
    if hit is not None and hit[0] is skeleton:
        return hit[1]
    plan = _make_plan(skeleton)
    if len(_PLANS) > 256:  # skeletons come and go with the clips read; keep the recent ones
        _PLANS.clear()
    _PLANS[id(skeleton)] = (skeleton, plan)
    return plan


def _make_plan(skeleton: Skeleton) -> list[tuple[np.ndarray, np.ndarray | None]]:
    out: list[tuple[np.ndarray, np.ndarray | None]] = []
    for level in skeleton.levels:
        p = skeleton.parents[level]
        if (p < 0).any():
            out.append((level[p < 0], None))
        if (p >= 0).any():
            out.append((level[p >= 0], p[p >= 0]))
    return out


def world(clip: Clip):
    """World rotations (F, J, 4) and positions (F, J, 3) of every frame of a clip."""
    return forward(clip.skeleton, clip.rotations, clip.translations)


def positions(clip: Clip) -> np.ndarray:
    """World positions (F, J, 3) of every joint (End Sites included), file units."""
    return world(clip)[1]


def joint_path(clip: Clip, j: int) -> np.ndarray:
    """World positions (F, 3) of joint j at every frame, through its chain only: the trail
    of one joint over a long take costs its few ancestors, not the whole skeleton."""
    return joint_path_of(clip.skeleton, clip.rotations, clip.translations, j)


def joint_path_of(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray, j: int) -> np.ndarray:
    """joint_path() of local motion (F, J, 4), (F, J, 3)."""
    chain = skeleton.chain(j)
    q = rotations[:, chain[0]]
    p = translations[:, chain[0]].copy()
    for k in chain[1:]:
        p = p + quat.mul_vec(q, translations[:, k])
        q = quat.mul(q, rotations[:, k])
    return p


def frame_positions(skeleton: Skeleton, rotations: np.ndarray, translations: np.ndarray) -> np.ndarray:
    """World positions (J, 3) of one pose: local rotations (J, 4), translations (J, 3)."""
    mats = quat.to_matrix(rotations)
    wmat = np.empty_like(mats)
    wpos = np.empty(translations.shape)
    for level, p in _plan(skeleton):
        if p is None:
            wmat[level] = mats[level]
            wpos[level] = translations[level]
            continue
        pm = wmat[p]
        wmat[level] = pm @ mats[level]
        wpos[level] = wpos[p] + (pm @ translations[level][..., None])[..., 0]
    return wpos


def frame(clip: Clip, f: int) -> np.ndarray:
    """World positions (J, 3) of frame f: the scrubbing path."""
    return frame_positions(clip.skeleton, clip.rotations[f], clip.translations[f])


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """World positions (J, 3) of the rest pose (offsets and rest rotations)."""
    return frame_positions(skeleton, skeleton.rest_rotations, skeleton.offsets)
