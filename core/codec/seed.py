"""The seed's codec, exactly as the thesis (sections 3.3 and 3.5): the baseline.

Keep the first and last 6 frames and every frame whose index is a multiple of 4. Decode
the frames at multiples of 2 by Squad (eq. 3.1-3.2) from the kept ones, then the odd
frames from those; translations by cubic spline from the kept frames. The kept floats are
quantised to 16 bits by Algorithm 3.1, the integer part kept apart where |x| >= 1.
No error bound: the error it makes is measured (core.codec.metrics).
"""

from __future__ import annotations

import io

import numpy as np

from .. import quat
from ..clip import Clip

NAME = "seed"
EDGE = 6


def kept_frames(n: int) -> np.ndarray:
    f = np.arange(n)
    return f[(f % 4 == 0) | (f < EDGE) | (f >= n - EDGE)]


def quantize(x: np.ndarray) -> np.ndarray:
    """Algorithm 3.1: n = int(x * 32768) (towards zero); n += 32768; res = n & 65535."""
    n = np.trunc(np.asarray(x, float) * 32768.0).astype(np.int64) + 32768
    return (n & 65535).astype(np.uint16)


def dequantize(res: np.ndarray) -> np.ndarray:
    return (res.astype(np.float64) - 32768.0) / 32768.0


def _tracks(clip: Clip):
    sk = clip.skeleton
    return sk.rotated_joints, sk.translated_joints


def encode(clip: Clip) -> tuple[bytes, dict]:
    rj, tj = _tracks(clip)
    keep = kept_frames(clip.n_frames)
    rot = quat.unroll(clip.rotations[keep][:, rj], axis=0)  # (K, R, 4): neighbours on one hemisphere
    tr = clip.translations[keep][:, tj]  # (K, T, 3)
    ints = np.trunc(tr)
    big = (np.abs(tr) >= 1.0).any(axis=0)  # (T, 3): tracks whose integer part is kept apart
    frac = np.where(big[None], tr - ints, tr)
    buf = io.BytesIO()
    buf.write(quantize(rot).tobytes())
    buf.write(quantize(frac).tobytes())
    wide = False
    if big.any():
        ip = ints[:, big]
        if np.abs(ip).max(initial=0) >= 32768:
            raise ValueError("a translation's integer part does not fit 16 bits")
        wide = bool(np.abs(ip).max(initial=0) >= 128)  # the integer parts in 8 bits when they fit
        buf.write(ip.astype("<i2" if wide else "i1").tobytes())
    params = {"frames": clip.n_frames, "big_tracks": big.astype(int).ravel().tolist(), "int16": wide}
    return buf.getvalue(), params


def _unpack(payload: bytes, params: dict, R: int, T: int):
    n = int(params["frames"])
    if n < 1 or (n > 16 * len(payload) + 64):  # every kept frame takes bytes: refuse before allocating
        raise ValueError(f"{n} frames do not fit a payload of {len(payload)} bytes")
    keep = kept_frames(n)
    K = len(keep)
    big = np.asarray(params["big_tracks"], bool).reshape(T, 3) if T else np.zeros((0, 3), bool)
    isize = 2 if params.get("int16", True) else 1
    need = K * R * 4 * 2 + K * T * 3 * 2 + K * int(big.sum()) * isize
    if len(payload) != need:
        raise ValueError(f"seed payload has {len(payload)} bytes, expected {need}")
    off = 0
    rot = dequantize(np.frombuffer(payload, "<u2", K * R * 4, off)).reshape(K, R, 4)
    off += K * R * 8
    tr = dequantize(np.frombuffer(payload, "<u2", K * T * 3, off)).reshape(K, T, 3)
    off += K * T * 6
    if big.any():
        ip = np.frombuffer(payload, "<i2" if isize == 2 else "i1", K * int(big.sum()), off).reshape(K, -1).astype(float)
        tr[:, big] += ip
    return keep, quat.normalize(rot), tr


def _squad_fill(
    q: np.ndarray, known: np.ndarray, targets: np.ndarray, h: int, lo: int = 0, n: int | None = None
) -> None:
    """Fill q[targets - lo] (halfway between frames target -+ h, both known) by Squad, the
    controls from the known frames another 2h out, clamped at the clip's ends (frames 0
    and n - 1). q and known hold frames lo .. lo + len(q) - 1."""
    n = len(q) if n is None else n
    hi = lo + len(q) - 1
    targets = targets[(targets - h >= lo) & (targets + h <= hi)]  # a window's edges: not needed
    if not len(targets):
        return
    a, b = targets - h, targets + h
    pa = np.where(a - 2 * h >= 0, a - 2 * h, a)
    nb = np.where(b + 2 * h <= n - 1, b + 2 * h, b)
    # in a window, frames near its edges lack keys: they are not asked for, leave them
    ok = (pa >= lo) & (nb <= hi)
    ok[ok] = known[a[ok] - lo] & known[b[ok] - lo] & known[pa[ok] - lo] & known[nb[ok] - lo]
    targets, a, b, pa, nb = targets[ok], a[ok], b[ok], pa[ok], nb[ok]
    if not len(targets):
        return
    qa, qb, qpa, qnb = q[a - lo], q[b - lo], q[pa - lo], q[nb - lo]
    # one hemisphere for the four keys of each segment
    qb = np.where((quat.dot(qa, qb) < 0)[..., None], -qb, qb)
    qpa = np.where((quat.dot(qa, qpa) < 0)[..., None], -qpa, qpa)
    qnb = np.where((quat.dot(qb, qnb) < 0)[..., None], -qnb, qnb)
    s0 = quat.squad_control(qpa, qa, qb)  # eq. 3.1
    s1 = quat.squad_control(qa, qb, qnb)  # eq. 3.2
    q[targets - lo] = quat.squad(qa, qb, s0, s1, 0.5)
    known[targets - lo] = True


class Decoder:
    """A seed payload unpacked once; then all frames, or one frame (scrubbing)."""

    def __init__(self, payload: bytes, params: dict, skeleton):
        self.skeleton = skeleton
        self.rj, self.tj = skeleton.rotated_joints, skeleton.translated_joints
        self.n = params["frames"]
        self.keep, self.rot_k, tr_k = _unpack(payload, params, len(self.rj), len(self.tj))
        self.kept = np.zeros(self.n, bool)
        self.kept[self.keep] = True
        self.slot = np.full(self.n, -1)
        self.slot[self.keep] = np.arange(len(self.keep))
        self.spline = None
        self.tr_k = tr_k
        if len(self.tj) and len(self.keep) >= 2:
            # imported here: scipy.interpolate takes 0.5 s to load, and every codec command
            # loads this module (the codecs' registry), most of them never to decode with it
            from scipy.interpolate import CubicSpline

            self.spline = CubicSpline(self.keep, tr_k.reshape(len(self.keep), -1), axis=0)

    def _rotations(self, lo: int, hi: int) -> np.ndarray:
        """Rotations of the rotated joints for frames lo .. hi - 1 (global indices)."""
        q = np.zeros((hi - lo, len(self.rj), 4))
        known = self.kept[lo:hi].copy()
        q[known] = self.rot_k[self.slot[lo:hi][known]]
        f = np.arange(lo, hi)
        _squad_fill(q, known, f[(f % 2 == 0) & ~known], 2, lo, self.n)  # level 1: from the kept frames
        _squad_fill(q, known, f[(f % 2 == 1) & ~known], 1, lo, self.n)  # level 2: from those
        return quat.normalize(q)

    def _translations(self, frames: np.ndarray) -> np.ndarray:
        if self.spline is not None:
            return self.spline(frames).reshape(len(frames), len(self.tj), 3)
        return np.broadcast_to(self.tr_k[0], (len(frames), len(self.tj), 3))

    def all(self) -> tuple[np.ndarray, np.ndarray]:
        sk, n = self.skeleton, self.n
        rotations = np.empty((n, sk.n_joints, 4))
        rotations[:] = sk.rest_rotations
        translations = np.empty((n, sk.n_joints, 3))
        translations[:] = sk.offsets
        if len(self.rj):
            rotations[:, self.rj] = self._rotations(0, n)
        if len(self.tj):
            translations[:, self.tj] = self._translations(np.arange(n))
        return rotations, translations

    def frame(self, f: int) -> tuple[np.ndarray, np.ndarray]:
        sk = self.skeleton
        rot = sk.rest_rotations.copy()
        tr = sk.offsets.copy()
        if len(self.rj):
            lo, hi = max(0, f - 12), min(self.n, f + 13)  # level 2 at f reaches 9 frames out
            rot[self.rj] = self._rotations(lo, hi)[f - lo]
        if len(self.tj):
            tr[self.tj] = self._translations(np.array([f]))[0]
        return rot, tr
