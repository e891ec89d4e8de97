"""The .seamz container: magic, version, header (skeleton, timing, codec and its
parameters), payload, checksum. A damaged file is refused with a clear FormatError.

    offset  size  what
    0       8     magic b"SEAMZ\\r\\n\\x1a"
    8       2     format version (little-endian u16)
    10      4     header length H (u32)
    14      H     header: JSON, raw-deflated with HEADER_DICTIONARY preset (version 3: zlib, none)
    14+H    8     payload length P (u64)
    22+H    P     payload (the codec's bytes)
    22+H+P  4     planted-contacts length C (u32; 0 when there are none)
    26+H+P  C     planted contacts, raw-deflated (version 3: zlib): for n contacts, joints (n u16),
                  starts (n u32), stops (n u32), then the joint's position at the first
                  and at the last contact frame as six rows of n f32 (x, y, z, x, y, z);
                  each array byte-shuffled (every value's first byte, then every second
                  byte, ...): 38% smaller than rows deflated on lafan1's 547 contacts
    26+H+P+C 4    checksum: CRC-32 (little-endian u32) of every byte before it
"""

from __future__ import annotations

import json
import math
import os
import struct
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..clip import Clip
from ..io import read_bytes
from ..io.atomic import write_bytes
from ..io.errors import FormatError
from ..skeleton import Skeleton, channel_layout_problem
from .codecs import CODECS
from .deflate import RAW, ZLIB, deflate, inflate

MAGIC = b"SEAMZ\r\n\x1a"
VERSION = 4  # 2: CRC-32 checksum, the Seam payload's side information may be deflated;
# 3: that side information as arrays; 4: the header and the contacts raw-deflated
# (the file's CRC-32 guards them: no zlib wrapper, 6 bytes each), the header
# against HEADER_DICTIONARY
READS = (3, 4)
_HEAD = struct.Struct("<8sHI")
_CHECK = 4
_HEADER_MOST = 64 << 20  # an inflated header no larger: 1,000 joints take about 100 KB

# Version 4's preset dictionary for the header: the text most headers share (their keys, the
# channel layouts, common joint names, frame times and units, the rest rotation every ASE
# node gets), so that the header of a short clip, most of its file, costs only what is its
# own (a short clip's header shrinks to less than half). Part of the format: changing a
# byte of it needs a new version (a test pins it).
# The most common text goes last, where a match is the cheapest to point at.
_ROTATIONS = [
    "Zrotation Xrotation Yrotation",
    "Zrotation Yrotation Xrotation",
    "Xrotation Yrotation Zrotation",
    "Yrotation Xrotation Zrotation",
    "Xrotation Zrotation Yrotation",
    "Yrotation Zrotation Xrotation",
]
_JOINTS = [
    "LHipJoint",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "LeftToe",
    "LeftToeBase_End",
    "LeftToe_End",
    "RHipJoint",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
    "RightToe",
    "RightToeBase_End",
    "RightToe_End",
    "LowerBack",
    "Spine",
    "Spine1",
    "Spine2",
    "Chest",
    "Neck",
    "Neck1",
    "Head",
    "Head_End",
    "LeftCollar",
    "LeftShoulder",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "LeftHand_End",
    "LeftFingerBase",
    "LeftHandIndex1",
    "LeftHandIndex1_End",
    "LThumb",
    "LThumb_End",
    "RightCollar",
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "RightHand_End",
    "RightFingerBase",
    "RightHandIndex1",
    "RightHandIndex1_End",
    "RThumb",
    "RThumb_End",
]
HEADER_DICTIONARY = "".join(
    [
        '"Bip01","Bip01 Pelvis","Bip01 Spine","Bip01 L Thigh","Bip01 R Thigh","Bip01 Head",',
        ",".join(json.dumps(n) for n in _JOINTS),
        ",",
        '"frame_time":0.008333333333333333,"frame_time":0.016666666666666666,"frame_time":0.041666666666666664,',
        '"frame_time":0.0083333,"frame_time":0.016667,"frame_time":0.033333,',
        '"unit":"inch","meters_per_unit":0.0254}',
        '"unit":"m","meters_per_unit":1.0}',
        '"unit":"CMU","meters_per_unit":0.05644444444444444}',
        '"rest_rotations":[0.7071067811865476,-0.7071067811865475,0.0,0.0,',
        '"channels":[',
        ",".join(json.dumps("Xposition Yposition Zposition " + r) for r in _ROTATIONS),
        ",",
        ",".join(json.dumps(r) for r in _ROTATIONS),
        ',""],',
        '{"codec":"seed","params":{"frames":,"big_tracks":[0,0,1,1],"int16":false},',
        '{"codec":"seam","params":{"max_error_cm":0.01,"shell_cm":3.0,"root_shell_cm":null,"block":64,'
        '"measured_max_error_cm":0.00',
        '},"skeleton":{"names":["Hips",',
        '],"parents":[-1,0,1,2,3,4,0,6,7,8,9,0,11,12,13,14,15,',
        '],"offsets":[0.0,0.0,0.0,',
        '"frame_time":0.03333333333333333,"frames":',
        ',"name":"',
        '","unit":"cm","meters_per_unit":0.01}',
    ]
).encode()


def _deflate(data: bytes, zdict: bytes | None = None) -> bytes:
    return deflate(data, RAW, zdict)


def _inflate(data, most: int, version: int, zdict: bytes | None = None) -> bytes:
    """A compressed section of a file of this version (4: raw deflate, against `zdict` if
    given; 3: zlib, never a dictionary), inflated to no more than `most` bytes."""
    return inflate(data, most, ZLIB) if version == 3 else inflate(data, most, RAW, zdict)


def _checksum(data) -> bytes:
    # CRC-32 catches every burst of damage up to 32 bits and all but 1 in 2^32 others, at a
    # fraction of the cost of BLAKE2b-64 (version 1's checksum) on files of our sizes
    return struct.pack("<I", zlib.crc32(data))


def _skeleton_json(sk: Skeleton) -> dict:
    d = {
        "names": sk.names,
        "parents": sk.parents.tolist(),
        "offsets": sk.offsets.ravel().tolist(),
        "channels": [" ".join(c) for c in sk.channels],
    }
    if not np.allclose(sk.rest_rotations, [1.0, 0.0, 0.0, 0.0], atol=0, rtol=0):
        d["rest_rotations"] = sk.rest_rotations.ravel().tolist()
    return d


_channel_tuples: dict[str, tuple[str, ...]] = {}  # "Xposition Yposition ..." -> its tuple


def _channels(c: str) -> tuple[str, ...]:
    """A joint's channels from the header's string, held to the rules a BVH file's are;
    split and checked once for each of the few layouts files have (only valid layouts are
    kept, so the cache stays small)."""
    t = _channel_tuples.get(c) if type(c) is str else None
    if t is None:
        if type(c) is not str:
            raise ValueError(f"a joint's channels are {c!r}, not a string")
        t = tuple(c.split())
        problem = channel_layout_problem(t)
        if problem:
            raise ValueError(f"a joint's channels are {c!r}: {problem}")
        _channel_tuples[c] = t
    return t


def _skeleton_from(d: dict) -> Skeleton:
    """The header's skeleton, held to what a BVH reader accepts: a forged header must not
    make a skeleton that breaks the editor later."""
    names, rest = d["names"], d.get("rest_rotations")
    n = len(names)
    if not all(type(x) is str for x in names):
        raise ValueError("a joint name is not a string")
    raw = d["offsets"]
    offsets = np.asarray(raw, float).reshape(n, 3)
    # (checked on the JSON's flat lists, in Python: faster than numpy calls on a few dozen
    # joints; a sum is finite only when every term is, and when it is not, look closer)
    if not math.isfinite(sum(raw)) and not all(map(math.isfinite, raw)):
        raise ValueError("a joint offset is not finite")
    if rest is not None:
        q = np.asarray(rest, float).reshape(n, 4)
        if not all(
            abs(w * w + x * x + y * y + z * z - 1.0) < 1e-6  # (NaN fails it too)
            for w, x, y, z in zip(rest[0::4], rest[1::4], rest[2::4], rest[3::4])
        ):
            raise ValueError("a rest rotation is not a unit quaternion")
        rest = q
    return Skeleton(
        list(names),
        np.asarray(d["parents"], np.int64),
        offsets,
        [_channels(c) for c in d["channels"]],
        rest_rotations=np.zeros((0, 4)) if rest is None else rest,
    )


@dataclass
class Compressed:
    """A compressed clip: what the container holds, and its decoder (made on first use)."""

    skeleton: Skeleton
    frame_time: float
    n_frames: int
    codec: str
    params: dict
    payload: bytes | memoryview  # a view of the file's bytes when read from one
    name: str = ""
    unit: str = "cm"
    meters_per_unit: float = 0.01
    source: str | None = None
    plants: Sequence = field(default_factory=list)  # core.ik.Plant: where the original's feet were planted
    _decoder: object = field(default=None, repr=False)

    @property
    def decoder(self):
        if self._decoder is None:
            dec = self._guard(lambda: CODECS[self.codec].Decoder(self.payload, self.params, self.skeleton))
            if getattr(dec, "n", self.n_frames) != self.n_frames:
                raise FormatError(
                    self.source,
                    None,
                    f"the payload holds {dec.n} frames, the header {self.n_frames}: the file is damaged",
                )
            self._decoder = dec
        return self._decoder

    def _guard(self, fn):
        """Run a decoding step; anything a damaged payload makes it raise becomes a FormatError."""
        try:
            return fn()
        except FormatError:
            raise
        except (
            ValueError,
            KeyError,
            IndexError,
            TypeError,
            OverflowError,
            MemoryError,
            struct.error,
            zlib.error,
            FloatingPointError,
        ) as e:
            raise FormatError(
                self.source, None, f"the {self.codec} payload is damaged ({type(e).__name__}: {e})"
            ) from e

    def clip(self) -> Clip:
        rot, tr = self._guard(self.decoder.all)
        # a decoder that cannot make a non-finite value says so (`finite`); for the others, a
        # sum is finite when every value is (one pass); only when it is not, look closer
        if (
            not getattr(self.decoder, "finite", False)
            and not (np.isfinite(rot.sum()) and np.isfinite(tr.sum()))
            and not (np.isfinite(rot).all() and np.isfinite(tr).all())
        ):
            raise FormatError(self.source, None, f"the {self.codec} payload decodes to non-finite values")
        return Clip(
            self.skeleton,
            rot,
            tr,
            self.frame_time,
            name=self.name,
            source=self.source,
            format="seamz",
            unit=self.unit,
            meters_per_unit=self.meters_per_unit,
        )

    def frame(self, f: int):
        """Local rotations (J, 4) and translations (J, 3) of frame f alone."""
        if not 0 <= f < self.n_frames:
            raise IndexError(f"frame {f} is outside 0..{self.n_frames - 1}")
        return self._guard(lambda: self.decoder.frame(int(f)))


_PLANT_BYTES = 2 + 4 + 4 + 6 * 4  # a contact's share of the inflated section


def _shuffled(a: np.ndarray) -> bytes:
    """A little-endian array's bytes, byte-shuffled: byte 0 of every value, then byte 1..."""
    return np.ascontiguousarray(a).view(np.uint8).reshape(-1, a.dtype.itemsize).T.tobytes()


def _unshuffled(buf, offset: int, n: int, dtype: str) -> np.ndarray:
    size = np.dtype(dtype).itemsize
    return np.frombuffer(buf, np.uint8, n * size, offset).reshape(size, n).T.copy().view(dtype).ravel()


def _pack_plants(plants) -> bytes:
    if not len(plants):
        return b""
    xyz = np.array([np.r_[p.first, p.last] for p in plants], "<f4").T  # (6, n): x y z x y z
    return _deflate(
        b"".join(
            [
                _shuffled(np.array([p.joint for p in plants], "<u2")),
                _shuffled(np.array([p.start for p in plants], "<u4")),
                _shuffled(np.array([p.stop for p in plants], "<u4")),
                _shuffled(xyz.ravel()),
            ]
        )
    )


class _Plants(Sequence):
    """The planted contacts of a file: checked when it is read, made into core.ik.Plant
    objects on first use (building them was a large share of reading the header)."""

    def __init__(self, joint, start, stop, xyz):
        self._rows = (joint, start, stop, xyz)
        self._items = None

    def _list(self) -> list:
        if self._items is None:
            from ..ik import Plant

            joint, start, stop, xyz = self._rows
            self._items = [
                Plant(int(j), int(a), int(b), p[:3], p[3:])
                for j, a, b, p in zip(joint.tolist(), start.tolist(), stop.tolist(), xyz)
            ]
        return self._items

    def __getitem__(self, i):
        return self._list()[i]

    def __len__(self) -> int:
        return len(self._rows[0])


_NO_PLANTS = _Plants(np.zeros(0, "<u2"), np.zeros(0, "<u4"), np.zeros(0, "<u4"), np.zeros((0, 6)))


def _unpack_plants(data: bytes, n_joints: int, n_frames: int, path, version: int = VERSION) -> _Plants:
    if not data:  # most short clips have no plants; on them this parse is a visible share of `loads`
        return _NO_PLANTS
    try:  # inflated no further than one contact a frame for every joint can need
        raw = _inflate(data, _PLANT_BYTES * n_joints * n_frames, version)
    except zlib.error as e:
        raise FormatError(path, None, f"the planted-contacts section is damaged ({e})") from e
    if len(raw) % _PLANT_BYTES or not raw:
        raise FormatError(path, None, "the planted-contacts section is damaged")
    n = len(raw) // _PLANT_BYTES
    joint = _unshuffled(raw, 0, n, "<u2")
    start = _unshuffled(raw, 2 * n, n, "<u4")
    stop = _unshuffled(raw, 6 * n, n, "<u4")
    xyz = _unshuffled(raw, 10 * n, 6 * n, "<f4").reshape(6, n).T.astype(float)
    if (
        int(joint.max()) >= n_joints
        or (start >= stop).any()
        or int(stop.max()) > n_frames
        or not np.isfinite(xyz).all()
    ):
        raise FormatError(path, None, "a planted contact lies outside the clip")
    return _Plants(joint, start, stop, xyz)


def dumps(clip: Clip, codec: str, params: dict, payload: bytes, plants=()) -> bytes:
    header = {
        "codec": codec,
        "params": params,
        "skeleton": _skeleton_json(clip.skeleton),
        "frame_time": clip.frame_time,
        "frames": clip.n_frames,
        "name": clip.name,
        "unit": clip.unit,
        "meters_per_unit": clip.meters_per_unit,
    }
    h = _deflate(json.dumps(header, separators=(",", ":")).encode(), HEADER_DICTIONARY)
    extra = _pack_plants(plants)
    body = (
        _HEAD.pack(MAGIC, VERSION, len(h))
        + h
        + struct.pack("<Q", len(payload))
        + payload
        + struct.pack("<I", len(extra))
        + extra
    )
    return body + _checksum(body)


def loads(data: bytes, path="<bytes>") -> Compressed:
    path = os.fspath(path)
    if len(data) < len(MAGIC) or data[: len(MAGIC)] != MAGIC:
        raise FormatError(path, None, f"not a .seamz file: it starts with {bytes(data[:8])!r}, expected {MAGIC!r}")
    if len(data) < _HEAD.size:
        raise FormatError(path, None, f"truncated: {len(data)} bytes, the fixed header alone is {_HEAD.size}")
    _, version, hlen = _HEAD.unpack_from(data)
    if version not in READS:
        raise FormatError(
            path, None, f"format version {version}; this Seam reads versions {', '.join(map(str, READS))}"
        )
    end_h = _HEAD.size + hlen
    if len(data) < end_h + 8:
        raise FormatError(
            path, None, f"truncated in the header: {len(data)} bytes, the header ends at byte {end_h + 8}"
        )
    (plen,) = struct.unpack_from("<Q", data, end_h)
    end_p = end_h + 8 + plen
    if len(data) < end_p + 4 + _CHECK:
        raise FormatError(
            path,
            None,
            f"truncated payload: {len(data)} bytes, expected at least {end_p + 4 + _CHECK} (payload {plen} bytes)",
        )
    (clen,) = struct.unpack_from("<I", data, end_p)
    end_c = end_p + 4 + clen
    if len(data) < end_c + _CHECK:
        raise FormatError(path, None, f"truncated: {len(data)} bytes, expected {end_c + _CHECK}")
    if len(data) > end_c + _CHECK:
        raise FormatError(path, None, f"{len(data) - end_c - _CHECK} unexpected bytes after the checksum")
    if _checksum(memoryview(data)[:end_c]) != data[end_c : end_c + _CHECK]:
        raise FormatError(path, None, "checksum mismatch: the file is damaged")
    try:
        header = json.loads(_inflate(data[_HEAD.size : end_h], _HEADER_MOST, version, HEADER_DICTIONARY))
        if header["codec"] not in CODECS:
            raise FormatError(path, None, f"unknown codec {header['codec']!r}")
        frame_time, frames = float(header["frame_time"]), int(header["frames"])
        if not (frame_time > 0 and np.isfinite(frame_time)) or frames < 1:
            raise FormatError(path, None, f"bad timing in the header: {frames} frames of {frame_time} s")
        name, unit, mpu = header.get("name", ""), header.get("unit", "cm"), float(header.get("meters_per_unit", 0.01))
        if (
            type(name) is not str
            or type(unit) is not str
            or not (0 < mpu < float("inf"))
            or type(header["params"]) is not dict
        ):
            raise FormatError(path, None, "bad name, unit, scale or codec parameters in the header")
        skeleton = _skeleton_from(header["skeleton"])
        return Compressed(
            skeleton,
            frame_time,
            frames,
            header["codec"],
            header["params"],
            memoryview(data)[end_h + 8 : end_p],
            name=name,
            unit=unit,
            meters_per_unit=mpu,  # no copy
            source=path,
            plants=_unpack_plants(bytes(data[end_p + 4 : end_c]), skeleton.n_joints, frames, path, version),
        )
    except FormatError:
        raise
    except (ValueError, KeyError, TypeError, OverflowError, zlib.error) as e:
        raise FormatError(path, None, f"the header cannot be read ({type(e).__name__}: {e})") from e


def save(path, data: bytes) -> None:
    write_bytes(path, data)


def load(path) -> Compressed:
    return loads(read_bytes(path), path)
