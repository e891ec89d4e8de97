"""The Seam encoder: tracks, their steps chosen against the error bound, and the payload.
The search may be slow; what it writes, the decoder (decoder.py) rebuilds through the same
layout (layout.py)."""

from __future__ import annotations

import math

import numpy as np

from ... import fk, quat
from ...clip import Clip
from ...skeleton import Skeleton
from .. import entropy, metrics
from ..deflate import deflate
from .decoder import Decoder
from .layout import (
    _HEAD,
    _SIDE,
    BLOCK,
    CONSTANT,
    QUAT,
    ROTVEC,
    ROTVEC_LIMIT,
    TRANS,
    XYZ,
    _Layout,
    _left_matrices,
    pack_side,
)

XYZ_MIN_W = 0.5  # the relative quaternion's w stays above this: store x, y, z
SAFETY = 0.999  # the measured error stays below this share of the bound
# the widest step a quaternion component may have: with it an x, y, z track (|v| <= 0.87)
# still rounds inside the unit ball and a whole quaternion (largest component >= 0.5) never
# rounds to zero, however loose the bound
MAX_ROTATION_STEP = 0.1
_SQRT3 = np.sqrt(3.0)


class _Track:
    def __init__(self, kind, joint, signal, ref=None, gain=1.0):
        self.kind, self.joint, self.signal = kind, int(joint), signal
        self.ref = ref if ref is not None else np.array([1.0, 0, 0, 0], np.float32)
        self.gain = gain  # rotation (or translation) error per unit of rounding error


def _tracks(clip: Clip) -> list[_Track]:
    out = []
    for j in clip.skeleton.rotated_joints:
        q = quat.unroll(clip.rotations[:, j])
        mean = q.sum(axis=0)
        ref = (mean / np.linalg.norm(mean) if np.linalg.norm(mean) > 1e-6 else q[0]).astype(np.float32)
        rel = quat.canonical(quat.mul(quat.inv(ref.astype(float)), q))
        w_min = float(rel[:, 0].min())
        if w_min >= XYZ_MIN_W:
            # |rotation error| <= 2 |dq| <= 2 |dv| / w <= sqrt(3) step / w
            out.append(_Track(XYZ, j, rel[:, 1:].copy(), ref, _SQRT3 / w_min))
        elif quat.angle(rel).max() < ROTVEC_LIMIT:
            out.append(_Track(ROTVEC, j, 2.0 * quat.log(rel), ref, _SQRT3 / 2))
        else:
            out.append(_Track(QUAT, j, q, gain=2.0))  # 2 |dq| <= 2 step
    for j in clip.skeleton.translated_joints:
        out.append(_Track(TRANS, j, clip.translations[:, j].copy(), gain=_SQRT3 / 2))
    return sorted(out, key=lambda t: (t.kind, t.joint))  # the payload's order: by kind


def _below(skeleton: Skeleton) -> list[list[int]]:
    """Each joint and the joints under it, parents first."""
    below = [[j] for j in range(skeleton.n_joints)]
    for j in range(skeleton.n_joints - 1, -1, -1):
        p = skeleton.parents[j]
        if p >= 0:
            below[p] = below[p][:1] + below[j] + below[p][1:]
    return [sorted(b) for b in below]  # index order is parents first


def _levers(skeleton, world_pos, shell) -> np.ndarray:
    """Per joint, the longest reach (file units) from it to a virtual vertex at or below it:
    a rotation error theta there moves those vertices by at most theta * lever."""
    lever = np.zeros(skeleton.n_joints)
    for j, below in enumerate(_below(skeleton)):
        k = np.asarray(below)
        d = np.linalg.norm(world_pos[:, k] - world_pos[:, j : j + 1], axis=-1).max(axis=0)
        lever[j] = float((d + shell[k]).max())
    return lever


def _chain_counts(skeleton, tracks) -> np.ndarray:
    """Per joint, the most tracks on one path from a root down through it to a leaf."""
    has = np.zeros(skeleton.n_joints, int)
    for t in tracks:
        has[t.joint] += 1
    down = has.copy()
    for j in range(skeleton.n_joints - 1, -1, -1):
        p = skeleton.parents[j]
        if p >= 0:
            down[p] = max(down[p], has[p] + down[j])
    up = has.copy()
    for j in range(skeleton.n_joints):
        if skeleton.parents[j] >= 0:
            up[j] += up[skeleton.parents[j]]
    return np.maximum(up + down - has, 1)


class _Search:
    """The error of a candidate set of steps, measured as core.codec.metrics measures it;
    after the first full measurement, a change to one track is measured on the joints
    below it only (FK of that subtree from the cached world transform above it)."""

    def __init__(self, clip: Clip, tracks, reference: metrics.Reference):
        self.clip, self.tracks, self.ref = clip, tracks, reference
        self.sk = clip.skeleton
        self.below = _below(self.sk)
        self.sub = {}
        for i, t in enumerate(tracks):
            k = self.below[t.joint]
            pos = {j: a for a, j in enumerate(k)}
            parents = [-1] + [pos[int(self.sk.parents[j])] for j in k[1:]]
            self.sub[i] = (
                np.asarray(k),
                Skeleton(
                    [self.sk.names[j] for j in k],
                    np.asarray(parents),
                    self.sk.offsets[k],
                    [self.sk.channels[j] for j in k],
                ),
            )

    def _local(self, t: _Track, step):
        """The track's local rotations (F, 4) or translations (F, 3) at this step, as the
        decoder rebuilds them."""
        s = np.float64(np.float32(step))
        x = np.round(t.signal / s) * s
        left = _left_matrices(t.ref.astype(np.float32).astype(np.float64)[None])
        return _Layout.group_rows(t.kind, [x[None, :, c] for c in range(x.shape[1])], left)[0].T

    def full(self, steps) -> float:
        rot = self.clip.rotations.copy()
        tr = self.clip.translations.copy()
        for t, s in zip(self.tracks, steps):
            v = self._local(t, s)
            if t.kind == TRANS:
                tr[:, t.joint] = v
            else:
                rot[:, t.joint] = v
        self.rot, self.tr = rot, tr
        self.wrot, self.wpos = fk.forward(self.sk, rot, tr)
        err = self._errors(np.arange(self.sk.n_joints), self.wrot, self.wpos)
        self.joint_err = err.max(axis=0)
        return float(self.joint_err.max())

    def _errors(self, joints, wrot, wpos) -> np.ndarray:
        return self.ref.errors_of_world(joints, wrot, wpos)

    def try_track(self, i: int, step):
        """Max error below track i's joint with its step changed, and what to commit."""
        t = self.tracks[i]
        joints, sub = self.sub[i]
        rot = self.rot[:, joints].copy()
        tr = self.tr[:, joints].copy()
        v = self._local(t, step)
        if t.kind == TRANS:
            tr[:, 0] = v
        else:
            rot[:, 0] = v
        p = self.sk.parents[t.joint]
        if p >= 0:  # the subtree's root in world space: from the cached parent
            tr[:, 0] = self.wpos[:, p] + quat.mul_vec(self.wrot[:, p], tr[:, 0])
            rot[:, 0] = quat.mul(self.wrot[:, p], rot[:, 0])
        wrot, wpos = fk.forward(sub, rot, tr)
        err = self._errors(joints, wrot, wpos).max(axis=0)
        return float(err.max()), (joints, v, wrot, wpos, err)

    def commit(self, i: int, state) -> None:
        joints, v, wrot, wpos, err = state
        t = self.tracks[i]
        if t.kind == TRANS:
            self.tr[:, t.joint] = v
        else:
            self.rot[:, t.joint] = v
        self.wrot[:, joints] = wrot
        self.wpos[:, joints] = wpos
        self.joint_err[joints] = err


def encode(
    clip: Clip,
    max_error_cm: float = 0.01,
    shell_cm: float = metrics.DEFAULT_SHELL_CM,
    root_shell_cm: float | None = None,
    progress=None,
) -> tuple[bytes, dict]:
    if not max_error_cm > 0:
        raise ValueError("max_error_cm must be positive")
    tracks = _tracks(clip)
    ref = metrics.Reference(clip, shell_cm, root_shell_cm)
    target = max_error_cm * SAFETY
    steps = np.zeros(len(tracks))
    if tracks:
        bound = max_error_cm / clip.cm_per_unit
        lever = _levers(clip.skeleton, fk.positions(clip), ref.shell)
        count = _chain_counts(clip.skeleton, tracks)
        for i, t in enumerate(tracks):
            reach = 1.0 if t.kind == TRANS else lever[t.joint]
            steps[i] = bound / count[t.joint] / (t.gain * reach)
        cap = np.array([MAX_ROTATION_STEP if t.kind in (XYZ, QUAT) else np.inf for t in tracks])
        steps = np.minimum(steps, cap)
        search = _Search(clip, tracks, ref)
        while search.full(steps) > target:  # safe by the bound; this guards rounding
            steps = steps * 0.5
        # 1. widen every step together while the measured error allows
        lo, hi = 0.0, 6.0  # log2 of the factor
        for _ in range(8):
            mid = (lo + hi) / 2
            if search.full(np.minimum(steps * 2**mid, cap)) <= target:
                lo = mid
            else:
                hi = mid
        steps = np.minimum(steps * 2**lo, cap)
        search.full(steps)
        if progress:
            progress(0.3)
        # 2. then each track alone, the widest signal first (they cost the most bits)
        order = np.argsort([-np.log2(np.ptp(t.signal) / s + 1) for t, s in zip(tracks, steps)])
        for k, factor in enumerate((2**0.5, 2**0.25, 2**0.125)):
            for i in order:
                wider = min(steps[i] * factor, cap[i])
                if wider <= steps[i]:
                    continue
                err, state = search.try_track(int(i), wider)
                if err <= target:
                    steps[i] = wider
                    search.commit(int(i), state)
            if progress:
                progress(0.3 + 0.2 * (k + 1))
    payload = _pack(clip, tracks, np.asarray(steps, np.float32))
    # the encoder's own check, on what the decoder makes of the payload
    rot, tr = Decoder(payload, {}, clip.skeleton).all()
    err = float(ref.joint_errors(rot, tr).max()) if clip.n_frames else 0.0
    if err > max_error_cm:
        raise AssertionError(f"Seam codec: decoded error {err} cm exceeds the bound {max_error_cm} cm")
    if progress:
        progress(1.0)
    return payload, {
        "max_error_cm": max_error_cm,
        "shell_cm": shell_cm,
        "root_shell_cm": root_shell_cm,
        "block": BLOCK,
        "measured_max_error_cm": rounded_up(err),
    }


def rounded_up(x: float, digits: int = 3) -> float:
    """x to `digits` significant digits, never below x: the header's record of the measured
    error stays a true bound and costs 7 bytes, not 20 (a short clip's file is 1.5% smaller)."""
    if not x > 0:
        return 0.0
    r = float(f"{x:.{digits - 1}e}")
    return r if r >= x else float(f"{r + 10.0 ** (math.floor(math.log10(r)) - digits + 1):.{digits - 1}e}")


def _pack(clip: Clip, tracks, steps) -> bytes:
    F = clip.n_frames
    n = (
        _Layout.columns_of(tracks, [np.round(t.signal / np.float64(s)) for t, s in zip(tracks, steps)]).astype(np.int64)
        if tracks
        else np.zeros((F, 0), np.int64)
    )
    if np.abs(n).max(initial=0) >= 2**30:  # the decoder integrates in 32-bit integers
        raise ValueError("a track's values do not fit 31 bits at this step")
    constant = (n == n[:1]).all(axis=0) if F else np.ones(n.shape[1], bool)
    coded = ~constant
    orders = entropy.best_orders(n[:, coded])
    base = n[0].copy()
    base[coded] = np.round(np.median(n[:, coded], axis=0)).astype(np.int64)
    # the coded columns go into the stream sorted by predictor order (integration by slices)
    stream = np.argsort(orders, kind="stable")
    r = entropy.residuals(n[:, coded][:, stream], base[coded][stream], orders[stream], BLOCK)
    k3 = entropy.rice_parameters(r, BLOCK)
    ubytes, lbytes, escaped, starts = entropy.encode(r, k3, BLOCK)
    code = np.full(n.shape[1], CONSTANT, np.uint8)
    code[coded] = orders
    refs = [t.ref for t in tracks if t.kind in (XYZ, ROTVEC)]
    values = {
        "kinds": [t.kind for t in tracks],
        "joints": [t.joint for t in tracks],
        "steps": steps,
        "refs": np.asarray(refs, np.float32).reshape(-1),
        "code": code,
        "base": base,
        "k3": k3,
        "starts": starts,
        "lengths": [len(ubytes), len(lbytes), len(escaped)],
    }
    sizes = {
        "tracks": len(tracks),
        "refs": len(refs),
        "columns": n.shape[1],
        "coded": int(coded.sum()),
        "blocks": (F + BLOCK - 1) // BLOCK,
    }
    side = pack_side(values, sizes)
    # deflated where it pays: on short clips the side information is most of the payload
    packed = deflate(side)
    flag, side = (1, packed) if len(packed) < len(side) else (0, side)
    return b"".join(
        [_HEAD.pack(b"SEAM", BLOCK, len(tracks), F), _SIDE.pack(flag, len(side)), side, ubytes, lbytes, escaped]
    )
