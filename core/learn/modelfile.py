"""The model file (.seamnn): versioned and checked like a .seamz, refused in one line
(a FormatError naming the file) when it is not whole; `check` refuses a clip the model was
not trained for.

    offset  size  what
    0       8     magic b"SEAMNN\\r\\n" (a model) or b"SEAMNC\\r\\n" (a training checkpoint)
    8       2     format version (little-endian u16)
    10      4     header length H (u32)
    14      H     header: JSON (utf-8): what the model is for and how it was trained, and
                  "arrays": [[name, shape], ...], the order of the arrays that follow
    14+H    ...   the arrays, little-endian float32, each in C order, one after the other
    end-4   4     checksum: CRC-32 (little-endian u32) of every byte before it

The header records the skeleton the model was trained for (joint names, parents, offsets,
channels, and a hash of names and parents), the frame rate, the window sizes (frames and
seconds), the network's architecture, the facing axis and the root's position scale, a
hash of the training data and the training figures (steps, minutes, losses, the curve).
A checkpoint holds the optimiser's state beside a model, and the hash of the model's
weights it belongs to.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import struct
import zlib

import numpy as np

from ..clip import Clip
from ..io import read_bytes
from ..io.atomic import write_bytes
from ..io.errors import FormatError
from ..skeleton import Skeleton, channel_layout_problem
from .model import Architecture, Model, parameter_shapes
from .windows import Rig, Sizes, model_joints

MAGIC = b"SEAMNN\r\n"
CHECKPOINT_MAGIC = b"SEAMNC\r\n"
VERSION = 1
EXTENSION = ".seamnn"
_HEAD = struct.Struct("<8sHI")
_HEADER_MOST = 16 << 20
_ARRAY_MOST = 1 << 28  # float32 values in one file: far above any model here


def skeleton_hash(sk: Skeleton) -> str:
    """What a clip must share with the model's skeleton: joint names and parents."""
    text = json.dumps([sk.names, [int(p) for p in sk.parents]])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def weights_hash(weights: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(weights):
        h.update(k.encode())
        h.update(np.ascontiguousarray(weights[k], "<f4").tobytes())
    return h.hexdigest()[:32]


def dumps(magic: bytes, header: dict, arrays: dict[str, np.ndarray]) -> bytes:
    header = dict(header, arrays=[[k, list(v.shape)] for k, v in arrays.items()])
    h = json.dumps(header, separators=(",", ":")).encode()
    body = b"".join(
        [_HEAD.pack(magic, VERSION, len(h)), h, *(np.ascontiguousarray(v, "<f4").tobytes() for v in arrays.values())]
    )
    return body + struct.pack("<I", zlib.crc32(body))


def loads(data: bytes, path, magic: bytes = MAGIC) -> tuple[dict, dict[str, np.ndarray]]:
    """The header and the arrays of a file; a FormatError naming the file if it is not whole."""
    path = os.fspath(path)
    what = "model" if magic == MAGIC else "training checkpoint"
    if len(data) < len(magic) or data[: len(magic)] != magic:
        raise FormatError(path, None, f"not a Seam {what} file: it starts with {bytes(data[:8])!r}, expected {magic!r}")
    if len(data) < _HEAD.size + 4:
        raise FormatError(path, None, f"truncated: {len(data)} bytes")
    _, version, hlen = _HEAD.unpack_from(data)
    if version != VERSION:
        raise FormatError(path, None, f"format version {version}; this Seam reads version {VERSION}")
    if hlen > _HEADER_MOST or len(data) < _HEAD.size + hlen + 4:
        raise FormatError(
            path, None, f"truncated in the header: {len(data)} bytes, the header ends at {_HEAD.size + hlen}"
        )
    if struct.pack("<I", zlib.crc32(memoryview(data)[:-4])) != data[-4:]:
        raise FormatError(path, None, "checksum mismatch: the file is damaged or truncated")
    try:
        header = json.loads(bytes(data[_HEAD.size : _HEAD.size + hlen]))
        if type(header) is not dict:
            raise ValueError("the header is not an object")
        offset = _HEAD.size + hlen
        arrays = {}
        for name, shape in header.pop("arrays"):
            count = math.prod(int(s) for s in shape)
            if type(name) is not str or any(int(s) < 0 for s in shape) or count > _ARRAY_MOST:
                raise ValueError(f"array {name!r} of shape {shape}")
            end = offset + 4 * count
            if end > len(data) - 4:
                raise ValueError(f"array {name!r} runs past the end of the file")
            arrays[name] = np.frombuffer(data, "<f4", count, offset).reshape([int(s) for s in shape]).astype(np.float32)
            offset = end
        if offset != len(data) - 4:
            raise ValueError(f"{len(data) - 4 - offset} bytes after the arrays")
    except (ValueError, KeyError, TypeError, OverflowError, UnicodeDecodeError) as e:
        raise FormatError(path, None, f"the header cannot be read ({type(e).__name__}: {e})") from e
    return header, arrays


# --- a model ------------------------------------------------------------------------------


def _skeleton_json(sk: Skeleton) -> dict:
    return {
        "names": sk.names,
        "parents": sk.parents.tolist(),
        "offsets": sk.offsets.tolist(),
        "channels": [" ".join(c) for c in sk.channels],
        "rest_rotations": sk.rest_rotations.tolist(),
        "hash": skeleton_hash(sk),
    }


def _skeleton_from(d: dict) -> Skeleton:
    names = d["names"]
    if not all(type(n) is str for n in names):
        raise ValueError("a joint name is not a string")
    channels = [tuple(str(c).split()) for c in d["channels"]]
    for c in channels:
        problem = channel_layout_problem(c)
        if problem:
            raise ValueError(problem)
    n = len(names)
    offsets = np.asarray(d["offsets"], float).reshape(n, 3)
    rest = np.asarray(d["rest_rotations"], float).reshape(n, 4)
    if not (np.isfinite(offsets).all() and np.isfinite(rest).all()):
        raise ValueError("the skeleton has values that are not finite")
    return Skeleton(list(names), np.asarray(d["parents"], np.int64), offsets, channels, rest)


def header_of(model: Model) -> dict:
    return {
        "kind": "seam in-betweening model",
        "skeleton": _skeleton_json(model.rig.skeleton),
        "facing": model.rig.facing.tolist(),
        "sizes": model.sizes.as_json(),
        "architecture": model.arch.as_json(),
        "pos_scale": np.asarray(model.pos_scale, float).tolist(),
        "parameters": model.n_parameters,
        **model.info,
    }


_OWN = {"kind", "skeleton", "facing", "sizes", "architecture", "pos_scale", "parameters"}


def model_dumps(model: Model) -> bytes:
    return dumps(MAGIC, header_of(model), model.weights)


def save(path, model: Model) -> None:
    """Write the model file (atomically: a reader never sees half of it)."""
    write_bytes(path, model_dumps(model))


def model_loads(data: bytes, path="<bytes>") -> Model:
    header, arrays = loads(data, path)
    path = os.fspath(path)
    try:
        sk = _skeleton_from(header["skeleton"])
        f = header["sizes"]["frames"]
        sizes = Sizes(float(header["sizes"]["fps"]), int(f["context"]), int(f["min_missing"]), int(f["max_missing"]))
        if not (
            sizes.fps > 0
            and math.isfinite(sizes.fps)
            and sizes.context >= 1
            and 1 <= sizes.min_missing <= sizes.max_missing
        ):
            raise ValueError(f"window sizes {f} at {sizes.fps} fps")
        a = header["architecture"]
        arch = Architecture(int(a["d_model"]), int(a["layers"]), int(a["heads"]), int(a["ff"]))
        if arch.heads < 1 or arch.d_model % arch.heads:
            raise ValueError(f"{arch.d_model} model dimensions do not split into {arch.heads} heads")
        facing = np.asarray(header["facing"], float).reshape(3)
        pos_scale = np.asarray(header["pos_scale"], float).reshape(3)
        if not (np.isfinite(facing).all() and np.isfinite(pos_scale).all() and (pos_scale > 0).all()):
            raise ValueError("facing axis or position scale")
        want = parameter_shapes(arch, len(model_joints(sk)))
        got = {k: tuple(v.shape) for k, v in arrays.items()}
        if got != want:
            missing = sorted(set(want) - set(got)) or sorted(k for k in got if got[k] != want.get(k))
            raise ValueError(f"the weights do not fit the architecture (e.g. {missing[:2]})")
        if not all(np.isfinite(v).all() for v in arrays.values()):
            raise ValueError("a weight is not finite")
    except (ValueError, KeyError, TypeError, IndexError) as e:
        raise FormatError(path, None, f"not a model this Seam can use ({type(e).__name__}: {e})") from e
    info = {k: v for k, v in header.items() if k not in _OWN}
    return Model(Rig(sk, facing), sizes, arch, pos_scale, arrays, info, path)


def load(path) -> Model:
    return model_loads(read_bytes(path), path)


class Mismatch(ValueError):
    """A clip the model was not trained for: one line saying why."""


def check(model: Model, clip: Clip) -> None:
    """Raise Mismatch (one line) unless the clip is of the model's skeleton (joint names and
    parents) and frame rate (within 0.1%)."""
    sk, own = clip.skeleton, model.rig.skeleton
    name = clip.name or clip.source or "the clip"
    if skeleton_hash(sk) != skeleton_hash(own):
        if sk.n_joints != own.n_joints or sk.names != own.names:
            mine, its = ", ".join(sk.names[:3]), ", ".join(own.names[:3])
            why = f"{sk.n_joints} joints ({mine}...), the model's {own.n_joints} ({its}...)"
        else:
            why = "the same joints under other parents"
        raise Mismatch(f"{name}: not the skeleton {model.source} was trained for: {why}")
    if abs(clip.fps - model.sizes.fps) > 1e-3 * model.sizes.fps:
        raise Mismatch(
            f"{name}: {clip.fps:g} fps, {model.source} was trained at {model.sizes.fps:g} fps (resample the clip)"
        )


# --- a training checkpoint ---------------------------------------------------------------


def checkpoint_path(model_path) -> str:
    return os.fspath(model_path) + ".ckpt"


def save_checkpoint(path, header: dict, arrays: dict[str, np.ndarray]) -> None:
    write_bytes(path, dumps(CHECKPOINT_MAGIC, header, arrays))


def load_checkpoint(path) -> tuple[dict, dict[str, np.ndarray]]:
    return loads(read_bytes(path), path, CHECKPOINT_MAGIC)
