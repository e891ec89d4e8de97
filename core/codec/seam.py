"""The Seam codec: error-bounded, predictive, entropy-coded.

Tracks. Each rotated joint's rotation is taken relative to the track's mean rotation;
the vector part (x, y, z) of that relative quaternion is stored (w rebuilt from unit length)
when the track stays within 74 degrees of its mean, else the rotation vector (within 2.5
rad), else the unrolled quaternion itself (a joint that turns around). Translated joints
keep their translation.

Steps. Each track is quantised with its own step, chosen against the object-space error
down the joint chain (core.codec.metrics): first a step safe by the worst-case sum of lever
arms, then widened by measurement (all steps together, then each track alone, measuring
only the joints below it) while every joint at every frame stays within the bound.

Coding. The integer tracks become prediction residuals and Rice codes (core.codec.entropy),
in blocks of frames that decode on their own. The encoder decodes its own output and
checks the bound before it answers.
"""

from __future__ import annotations

import bisect
import math
import struct

import numpy as np

from .. import fk, quat
from ..clip import Clip
from ..runs import runs
from ..skeleton import Skeleton
from . import entropy, metrics
from .deflate import deflate, inflate

NAME = "seam"
BLOCK = 64
CHUNK_BLOCKS = 32  # blocks decoded together: bounds the temporaries of long clips (no slower, measured)
# fixed tracks are set apart when their values (columns x frames) reach this: it saves ~3.4 ns
# a value and costs ~100 us to set up (measured on beemsoft_60 and animtk_120)
FIXED_TRACKS_PAY = 32768
XYZ, ROTVEC, QUAT, TRANS = 1, 2, 3, 4
WIDTH = {XYZ: 3, ROTVEC: 3, QUAT: 4, TRANS: 3}
XYZ_MIN_W = 0.5  # the relative quaternion's w stays above this: store x, y, z (against
# 0.8: rotation-vector tracks mostly gone, decode 2-6% faster, size
# within -0.9..+1.7% on the corpus clips, measured)
ROTVEC_LIMIT = 2.5  # radians from the mean: beyond it, quaternion components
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


class _Layout:
    """How integer columns become local rotations and translations: the decoder's half,
    shared with the encoder so that both rebuild bit for bit the same motion.

    Tracks come sorted by kind; each kind's columns are component-major (every track's x,
    then every track's y, ...), so that each component is one contiguous slice."""

    def __init__(self, skeleton, kinds: list, joints: list, steps: np.ndarray, refs: np.ndarray):
        """kinds, joints: one per track (lists of ints); steps: one per track; refs: (tracks
        of kind XYZ or ROTVEC, 4), those tracks coming first (they sort first). Worked on
        plain lists where the arrays are a few dozen long (faster than numpy calls)."""
        self.skeleton = skeleton
        if any(y < x for x, y in zip(kinds, kinds[1:])):
            raise ValueError("tracks are not sorted by kind")
        if kinds and (kinds[0] < XYZ or kinds[-1] > TRANS) or bisect.bisect_right(kinds, ROTVEC) != len(refs):
            raise ValueError("a track has an unknown kind, or references are missing")
        steps = np.asarray(steps, np.float32).astype(np.float64)
        refs = np.asarray(refs, np.float32).reshape(-1, 4).astype(np.float64)
        left = _left_matrices(refs)
        self.groups = []
        keys = []
        col = a = 0
        for kind in (XYZ, ROTVEC, QUAT, TRANS):  # each kind's tracks: one slice of the sorted list
            b = bisect.bisect_right(kinds, kind, a)
            if b > a:
                W, R, j = WIDTH[kind], b - a, joints[a:b]
                if any(y <= x for x, y in zip(j, j[1:])):
                    raise ValueError("a kind's tracks are not on distinct joints in order")
                self.groups.append((kind, runs(j), col, W, R, left[a:b] if kind in (XYZ, ROTVEC) else None))
                keys += [4 * t + c for c in range(W) for t in range(a, b)]
                col += W * R
            a = b
        self.columns = col
        self.column_keys = np.array(keys, np.int64)  # 4 track + component, of each column
        self.column_steps = steps[self.column_keys >> 2]

    @staticmethod
    def columns_of(tracks, signals) -> np.ndarray:
        """The (F, columns) values of tracks (sorted by kind) in the layout's column order."""
        out = []
        for kind in (XYZ, ROTVEC, QUAT, TRANS):
            sig = [s for t, s in zip(tracks, signals) if t.kind == kind]
            if sig:
                x = np.stack(sig, axis=-1)  # (F, W, R)
                out.append(x.reshape(x.shape[0], -1))
        return np.concatenate(out, axis=1) if out else np.zeros((len(signals[0]) if signals else 0, 0))

    @staticmethod
    def components(kind, comps):
        """(w, x, y, z) of each relative rotation (XYZ, ROTVEC kinds) from its stored
        components; the components as they are for the other kinds. Elementwise: any shape."""
        if kind == XYZ:
            x, y, z = comps
            w = 1.0 - x * x
            w -= y * y
            w -= z * z
            np.maximum(w, 0.0, out=w)
            np.sqrt(w, out=w)
            return w, x, y, z
        if kind == ROTVEC:  # exp of half the rotation vector v: (cos |v|/2, v sin(|v|/2) / |v|)
            x, y, z = comps
            half = x * x
            half += y * y
            half += z * z
            np.sqrt(half, out=half)
            half *= 0.5
            s = np.sin(half)
            c = s * s  # cos from sin: half an angle below ROTVEC_LIMIT is under pi / 2
            np.subtract(1.0, c, out=c)
            np.sqrt(np.maximum(c, 0.0, out=c), out=c)
            if half.size and half.max() > np.pi / 2:  # only a forged payload
                wide = half > np.pi / 2
                c[wide] = np.cos(half[wide])
            np.divide(s, half, out=s, where=half > 0)  # sin(a) / a, 1 at 0 (np.sinc: 1.7x slower)
            s[half == 0] = 1.0
            s *= 0.5
            return c, x * s, y * s, z * s
        return comps

    @staticmethod
    def group_rows(kind, comps, left):
        """One group's local rotations (R, 4, frames) or translations (R, 3, frames) from
        its component rows (R, frames) each; `left`: the references' product matrices."""
        x = np.stack(_Layout.components(kind, comps), axis=1)
        if kind in (XYZ, ROTVEC):
            return np.matmul(left, x)  # not in place: numpy would copy x first (measured 1.8x slower)
        return _unit(x, axis=1) if kind == QUAT else x

    def motion_of_rows(self, v: np.ndarray, rot: np.ndarray, tr: np.ndarray, pose=None):
        """Local rotations (F, J, 4) and translations (F, J, 3), into `rot` and `tr`, from
        the values as rows (columns, F): each group's components are then contiguous rows.
        Joints without a track take `pose` (rotations (J, 4), translations (J, 3); by
        default the skeleton's rest pose)."""
        rot[...] = self.skeleton.rest_rotations if pose is None else pose[0]
        tr[...] = self.skeleton.offsets if pose is None else pose[1]
        for kind, spans, col, W, R, left in self.groups:
            m = self.group_rows(kind, [v[col + c * R : col + (c + 1) * R] for c in range(W)], left)
            out = tr if kind == TRANS else rot
            for a, b, i in spans:
                out[:, a:b, :] = m[i : i + b - a].transpose(2, 0, 1)


_LEFT_PERM = np.array([[0, 1, 2, 3], [1, 0, 3, 2], [2, 3, 0, 1], [3, 2, 1, 0]])
_LEFT_SIGN = np.array([[1, -1, -1, -1], [1, 1, -1, 1], [1, 1, 1, -1], [1, -1, 1, 1]], float)


def _unit(x: np.ndarray, axis: int) -> np.ndarray:
    """Quaternions along `axis` scaled to unit length."""
    norm = np.sqrt((x * x).sum(axis=axis, keepdims=True))
    if not norm.all():  # only a forged payload rounds a quaternion to zero: the identity
        x = np.moveaxis(x.copy(), axis, -1)
        x[np.moveaxis(norm, axis, -1)[..., 0] == 0] = (1.0, 0.0, 0.0, 0.0)
        x = np.moveaxis(x, -1, axis)
        norm = np.where(norm == 0, 1.0, norm)
    return x / norm


def _left_matrices(q: np.ndarray) -> np.ndarray:
    """(R, 4, 4) matrices L with L @ p = q * p (quaternion product as a matrix)."""
    return q[:, _LEFT_PERM] * _LEFT_SIGN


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
        axes = quat.mul_vec(wrot[..., None, :], np.eye(3) * self.ref.shell[joints, None, None])
        v = wpos[..., None, :] + axes
        d = np.linalg.norm(v - self.ref.vertices[:, joints], axis=-1).max(axis=-1)
        return d * self.clip.cm_per_unit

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


# --- the payload ----------------------------------------------------------------------------
#   head: b"SEAM", block u16, tracks u16, frames u32
#   side information: deflated u8 (0 or 1), stored length u32, then (inflated):
#   tracks, as arrays (parsed by np.frombuffer, no loop): kinds u8, joints u16, steps f32,
#     then the reference quaternions (4 f32) of the XYZ and ROTVEC tracks, which sort first
#   columns: predictor order u8 (3: constant, not coded), base i32; k (3 per coded column) u8
#   block starts: (blocks + 1) x 2 u32 (each block's first unary bit and first escape)
#   stream lengths: 3 u32
#   then the streams: unary bytes; low-bit bytes; escaped values (u32)

_HEAD = struct.Struct("<4sHHI")
CONSTANT = 3  # a column's code: its predictor order (0, 1, 2), or this: constant, not coded
_SIDE = struct.Struct("<BI")  # side information: 0 as is, 1 deflated; its stored length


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
    out = [
        np.array([t.kind for t in tracks], np.uint8).tobytes(),  # the side information
        np.array([t.joint for t in tracks], "<u2").tobytes(),
        np.asarray(steps, "<f4").tobytes(),
        np.asarray(refs, "<f4").tobytes(),
        code.tobytes(),
        base.astype("<i4").tobytes(),
        k3.astype(np.uint8).tobytes(),
        starts.astype("<u4").tobytes(),
        struct.pack("<III", len(ubytes), len(lbytes), len(escaped)),
    ]
    side = b"".join(out)
    # deflated where it pays: on short clips the side information is most of the payload
    packed = deflate(side)
    flag, side = (1, packed) if len(packed) < len(side) else (0, side)
    return b"".join(
        [_HEAD.pack(b"SEAM", BLOCK, len(tracks), F), _SIDE.pack(flag, len(side)), side, ubytes, lbytes, escaped]
    )


class Decoder:
    """A Seam payload: parsed once; then every frame, or one frame (its block only)."""

    # Whatever the payload, every decoded value is finite: the integers have 32 bits, the
    # steps are finite float32 (checked below), so values stay under 2**31 * 3.4e38; the
    # references are unit quaternions (checked) and rotations are rebuilt by sqrt of a
    # clamped value, sin, and a normalisation that maps zero to the identity. (The tests
    # corrupt payloads and check it.) So the container skips its finiteness pass.
    finite = True

    def __init__(self, payload: bytes, params: dict, skeleton):
        pv = memoryview(payload)
        tag, self.block, nt, self.n = _HEAD.unpack_from(pv, 0)
        if tag != b"SEAM" or self.block < 1:
            raise ValueError("not a Seam payload")
        flag, stored = _SIDE.unpack_from(pv, _HEAD.size)
        s0 = _HEAD.size + _SIDE.size
        if flag not in (0, 1) or s0 + stored > len(payload):
            raise ValueError("the side information is damaged")
        mv = pv[s0 : s0 + stored]
        if flag:  # inflated no further than the most that nt tracks and n frames can need
            most = 23 * nt + 8 * 4 * nt + 8 * (self.n // self.block + 2) + 12  # columns <= 4 nt
            mv = memoryview(inflate(mv, most))
        kinds = list(mv[:nt])  # (a few dozen tracks: plain lists, faster than numpy calls)
        joints = list(struct.unpack_from(f"<{nt}H", mv, nt))
        steps = np.frombuffer(mv, "<f4", nt, 3 * nt)
        n_ref = sum(k <= ROTVEC for k in kinds)
        refs = np.frombuffer(mv, "<f4", 4 * n_ref, 7 * nt).reshape(n_ref, 4)
        off = 7 * nt + 16 * n_ref
        if nt and max(joints) >= skeleton.n_joints:
            raise ValueError("a track is on a joint the skeleton lacks")
        if not all(map(math.isfinite, steps.tolist())):
            raise ValueError("a track's step is not finite")
        if not all(abs(w * w + x * x + y * y + z * z - 1.0) < 2e-3 for w, x, y, z in refs.tolist()):
            raise ValueError("a track's reference is not a unit quaternion")
        self.layout = _Layout(skeleton, kinds, joints, steps, refs)
        self.skeleton_like = skeleton
        C = self.columns = self.layout.columns
        code = np.frombuffer(mv, np.uint8, C, off)
        # the stream's columns sorted by predictor order, the constant ones (code 3) last
        order = np.argsort(code, kind="stable")
        a1, a2, cc, bad = np.searchsorted(code[order], [1, 2, CONSTANT, CONSTANT + 1]).tolist()
        if bad != C:
            raise ValueError("bad coding parameters")
        self.order_starts = a1, a2
        self.coded, self.const_cols = order[:cc], order[cc:]
        self.source = np.argsort(order)  # layout column -> its place in [coded..., constant...]
        self.base = np.frombuffer(mv, "<i4", C, off + C)
        self.coded_base = self.base[self.coded]
        off += 5 * C
        self.k3 = np.frombuffer(mv, np.uint8, 3 * cc, off).reshape(3, cc).astype(np.int32)
        off += 3 * cc
        nb = (self.n + self.block - 1) // self.block
        if 8 * (nb + 1) > len(mv) - off:  # before any allocation the frame count drives
            raise ValueError(f"{self.n} frames do not fit the payload")
        starts = np.frombuffer(mv, "<u4", 2 * (nb + 1), off).reshape(nb + 1, 2)
        off += 8 * (nb + 1)
        nu, nl, ne = struct.unpack_from("<III", mv, off)
        off += 12
        if off != len(mv):
            raise ValueError("the side information is longer than its contents")
        off = s0 + stored
        if off + nu + nl + ne != len(payload) or ne % 4:
            raise ValueError("the streams do not fill the payload")
        self.ubytes = np.frombuffer(pv, np.uint8, nu, off)
        self.lbytes = np.frombuffer(pv, np.uint8, nl, off + nu)
        self.escaped = np.frombuffer(pv, "<u4", ne // 4, off + nu + nl)
        self.starts = starts.tolist()  # [first unary bit, first escape] of each block
        if not (starts[1:] >= starts[:-1]).all() or self.starts[-1][0] > 8 * nu or self.starts[-1][1] > ne // 4:
            raise ValueError("the block table does not match the streams")
        if cc and int(self.k3.max()) > entropy.MAX_K:
            raise ValueError("bad coding parameters")
        self.tables = entropy.block_tables(self.k3, self.block)
        self.row_widths = self.k3.sum(axis=1).tolist()
        self._split_fixed_tracks(skeleton, kinds, joints, steps, refs, code == CONSTANT)

    def _split_fixed_tracks(self, skeleton, kinds, joints, steps, refs, constant):
        """A track whose every column is constant (a joint that never moves, or the offset
        that every joint of some BVH files carries as channels) is decoded once, into the
        pose the other tracks are written over; the rest go through `varying`, a layout of
        theirs alone (beemsoft_60: 26 of 44 tracks fixed). Where that would save less than
        it costs, `varying` is the whole layout and the pose the rest pose."""
        full = self.layout
        steps_c = full.column_steps
        self.coded_steps = steps_c[self.coded]
        fixed_columns = 0
        if len(self.const_cols) * self.n >= FIXED_TRACKS_PAY:  # (else too few, whichever they are)
            moving = np.zeros(len(kinds), bool)
            moving[full.column_keys[~constant] >> 2] = True
            fixed_columns = full.columns - int(np.count_nonzero(moving[full.column_keys >> 2]))
        if fixed_columns * self.n < FIXED_TRACKS_PAY:
            self.varying, self.pose = full, None
            self.coded_rows, self.const_rows = self.coded, self.const_cols
            self.const_values = (self.base[self.const_cols] * steps_c[self.const_cols])[:, None]
            self.var_source, self.var_steps = self.source, steps_c
            return
        keep = np.flatnonzero(moving)
        self.varying = _Layout(
            skeleton, [kinds[t] for t in keep], [joints[t] for t in keep], steps[keep], refs[keep[keep < len(refs)]]
        )
        # each varying column's place in the full layout, by its key (4 track + component)
        var_keys = keep[self.varying.column_keys >> 2] * 4 + (self.varying.column_keys & 3)
        where = np.empty(4 * len(kinds), np.int64)
        where[full.column_keys] = np.arange(full.columns)
        var_columns = where[var_keys]
        self.var_source = self.source[var_columns]  # (frame(): each varying column in its x)
        self.var_steps = steps_c[var_columns]
        row = np.full(full.columns, -1, np.int64)
        row[var_columns] = np.arange(len(var_keys))
        self.coded_rows = row[self.coded]  # (a coded column is never on a fixed track)
        held = self.const_cols[row[self.const_cols] >= 0]  # constant columns of varying tracks
        self.const_rows = row[held]
        self.const_values = (self.base[held] * steps_c[held])[:, None]
        # the pose: every track at its base value (the varying ones are written over it)
        rot, tr = np.empty((1, skeleton.n_joints, 4)), np.empty((1, skeleton.n_joints, 3))
        full.motion_of_rows((self.base * steps_c)[:, None], rot, tr)
        self.pose = rot[0], tr[0]

    def _low_start(self, f: int) -> int:
        """The first bit of frame f's low bits: rows have a fixed width per position class."""
        b, t = divmod(f, self.block)
        w0, w1, w2 = self.row_widths
        return b * self.tables[4] + (0 if t == 0 else w0 + w1 * (t > 1) + w2 * max(t - 2, 0))

    def _residuals(self, f0: int, f1: int, whole_blocks: bool = False) -> np.ndarray:
        """Residuals of the coded columns for frames f0..f1-1, f0 on a block start (with
        `whole_blocks`, padded to a whole number of blocks)."""
        b0, b1 = f0 // self.block, (f1 + self.block - 1) // self.block
        u0, e0 = self.starts[b0]
        u1, e1 = self.starts[b1]
        l0, l1 = self._low_start(f0), self._low_start(f1)
        ub = self.ubytes[u0 >> 3 : (u1 + 7) >> 3]
        lb = self.lbytes[l0 >> 3 : (l1 + 7) >> 3]
        return entropy.decode(
            ub,
            lb,
            self.escaped[e0:e1],
            int(u0 & 7),
            l0 & 7,
            f0,
            f1 - f0,
            self.k3,
            len(self.coded),
            self.block,
            self.tables,
            whole_blocks,
        )

    def _rows(self, f0: int, f1: int) -> np.ndarray:
        """Values (columns, f1 - f0) of the varying tracks in their layout's order, integers
        times their steps, one row a column (each group's components are then contiguous:
        measured 1.2x faster than frames as rows); f0 on a block start."""
        v = np.empty((self.varying.columns, f1 - f0))
        if len(self.coded):
            r = self._residuals(f0, f1, whole_blocks=True)  # one (blocks, B, coded) array
            entropy.integrate(r.reshape(-1, self.block, r.shape[1]), self.coded_base, self.order_starts)
            v[self.coded_rows] = (r[: f1 - f0] * self.coded_steps).T
        if len(self.const_rows):
            v[self.const_rows] = self.const_values
        return v

    def all(self):
        """Local rotations (F, J, 4) and translations (F, J, 3) of every frame, decoded
        CHUNK_BLOCKS blocks at a time (the temporaries stay small on long clips)."""
        J = self.skeleton_like.n_joints
        rot, tr = np.empty((self.n, J, 4)), np.empty((self.n, J, 3))
        rows = CHUNK_BLOCKS * self.block
        for f0 in range(0, self.n, rows):
            f1 = min(self.n, f0 + rows)
            self.varying.motion_of_rows(self._rows(f0, f1), rot[f0:f1], tr[f0:f1], self.pose)
        return rot, tr

    def frame(self, f: int):
        b0 = (f // self.block) * self.block
        r = self._residuals(b0, f + 1)  # (t + 1, coded) for the frame's block, up to it
        t = f - b0
        # the integration's last row alone: order 1 sums, order 2 weighs r_u by t - u + 1
        a1, a2 = self.order_starts
        x = np.empty(len(self.coded) + len(self.const_cols), np.int64)
        cc = len(self.coded)
        x[:a1] = r[t, :a1]
        x[a1:a2] = r[:, a1:a2].sum(axis=0)
        x[a2:cc] = r[0, a2:] + (np.arange(t, 0, -1) @ r[1:, a2:] if t else 0)
        x[:cc] += self.coded_base
        x[cc:] = self.base[self.const_cols]
        J = self.skeleton_like.n_joints
        rot, tr = np.empty((1, J, 4)), np.empty((1, J, 3))
        self.varying.motion_of_rows((x[self.var_source] * self.var_steps)[:, None], rot, tr, self.pose)
        return rot[0], tr[0]
