"""The Seam payload's layout: the kinds of track, how integer columns become local motion
(shared by the encoder and the decoder, so that both rebuild bit for bit the same motion),
and the payload's byte layout, with one declared table of its side information that drives
packing, parsing and the bound on inflating it.

head: b"SEAM", block u16, tracks u16, frames u32
side information: deflated u8 (0 or 1), stored length u32, then (inflated):
tracks, as arrays (parsed by np.frombuffer, no loop): kinds u8, joints u16, steps f32,
  then the reference quaternions (4 f32) of the XYZ and ROTVEC tracks, which sort first
columns: predictor order u8 (3: constant, not coded), base i32; k (3 per coded column) u8
block starts: (blocks + 1) x 2 u32 (each block's first unary bit and first escape)
stream lengths: 3 u32
then the streams: unary bytes; low-bit bytes; escaped values (u32)
"""

from __future__ import annotations

import bisect
import struct
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...runs import runs

NAME = "seam"
BLOCK = 64
XYZ, ROTVEC, QUAT, TRANS = 1, 2, 3, 4
WIDTH = {XYZ: 3, ROTVEC: 3, QUAT: 4, TRANS: 3}
ROTVEC_LIMIT = 2.5  # radians from the mean: beyond it, quaternion components
CONSTANT = 3  # a column's code: its predictor order (0, 1, 2), or this: constant, not coded

_HEAD = struct.Struct("<4sHHI")  # b"SEAM", block, tracks, frames
_SIDE = struct.Struct("<BI")  # side information: 0 as is, 1 deflated; its stored length


@dataclass(frozen=True)
class SideField:
    """One array of the side information: its dtype and how many values it has, from the
    sizes known when it is reached (`tracks`, `blocks` from the head; `refs`, `columns`,
    `coded` from the fields before it)."""

    name: str
    dtype: str
    count: Callable[[dict], int]

    @property
    def itemsize(self) -> int:
        return _ITEMSIZE[self.dtype]


_ITEMSIZE = {"u1": 1, "<u2": 2, "<f4": 4, "<i4": 4, "<u4": 4}


SIDE_FIELDS = (
    SideField("kinds", "u1", lambda n: n["tracks"]),
    SideField("joints", "<u2", lambda n: n["tracks"]),
    SideField("steps", "<f4", lambda n: n["tracks"]),
    SideField("refs", "<f4", lambda n: 4 * n["refs"]),  # the XYZ and ROTVEC tracks' (they sort first)
    SideField("code", "u1", lambda n: n["columns"]),
    SideField("base", "<i4", lambda n: n["columns"]),
    SideField("k3", "u1", lambda n: 3 * n["coded"]),
    SideField("starts", "<u4", lambda n: 2 * (n["blocks"] + 1)),
    SideField("lengths", "<u4", lambda n: 3),  # unary bytes, low-bit bytes, escaped bytes
)


def pack_side(values: dict, sizes: dict) -> bytes:
    """The side information's bytes: every field of SIDE_FIELDS in order, each as long as
    the table says for `sizes`."""
    out = []
    for f in SIDE_FIELDS:
        a = np.ascontiguousarray(np.asarray(values[f.name]).reshape(-1), f.dtype)
        if len(a) != f.count(sizes):
            raise ValueError(f"side information field {f.name}: {len(a)} values, the layout says {f.count(sizes)}")
        out.append(a.tobytes())
    return b"".join(out)


def parse_side(mv, sizes: dict, derive: Callable[[str, np.ndarray, dict], None]) -> dict:
    """The side information's fields as arrays (views of `mv`), in table order; after each
    field, `derive(name, value, sizes)` may add the sizes the later fields need. The fields
    must fill `mv` exactly."""
    out = {}
    off = 0
    for f in SIDE_FIELDS:
        n = f.count(sizes)
        size = n * _ITEMSIZE[f.dtype]
        if n < 0 or off + size > len(mv):
            raise ValueError(f"the side information ends inside its {f.name}")
        out[f.name] = np.frombuffer(mv, f.dtype, n, off)
        off += size
        derive(f.name, out[f.name], sizes)
    if off != len(mv):
        raise ValueError("the side information is longer than its contents")
    return out


def side_bound(tracks: int, frames: int, block: int) -> int:
    """The most bytes the side information of `tracks` tracks and `frames` frames can take
    (a track has at most 4 columns): how far inflating it may go."""
    most = {
        "tracks": tracks,
        "refs": tracks,
        "columns": 4 * tracks,
        "coded": 4 * tracks,
        "blocks": frames // max(block, 1) + 1,
    }
    return sum(f.count(most) * f.itemsize for f in SIDE_FIELDS)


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
            np.divide(s, half, out=s, where=half > 0)  # sin(a) / a, 1 at 0 (np.sinc is slower)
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
            return np.matmul(left, x)  # not in place: numpy would copy x first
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
