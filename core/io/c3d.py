"""C3D (the biomechanics labs' binary format): the 3D points, as markers without a skeleton.

The maintained `c3d` package reads the header and the parameter section (typed
parameters in groups: POINT:LABELS, POINT:UNITS, POINT:SCALE, POINT:RATE, the frame range
in TRIAL and POINT, the processor that wrote the file). The point data of all frames is
then read here at once with numpy, laid out as the package's own frame-by-frame reader
reads it: per frame, four words a point (x, y, z and a word whose sign marks the point
invalid) and then the analog samples; 16-bit integers times POINT:SCALE, or 32-bit floats
when the scale is negative. Invalid points are NaN. The lab's screen axes (POINT:X_SCREEN
and Y_SCREEN, Z up when the file does not say) become Seam's: Y up.
"""

from __future__ import annotations

import io
import math
import os
import warnings

import numpy as np

from ..clip import Markers
from ..units import unit_from_name
from .errors import FormatError

PROCESSORS = {84: "Intel", 85: "DEC", 86: "MIPS"}
AXES = {"X": 0, "Y": 1, "Z": 2}


def is_c3d(data: bytes) -> bool:
    """The C3D signature: byte 2 is 0x50, and the parameter section that byte 1 points to
    names a known processor."""
    if len(data) < 512 or data[1] != 0x50 or data[0] < 2:
        return False
    at = (data[0] - 1) * 512 + 3
    return len(data) > at and data[at] in PROCESSORS


def read(path) -> Markers:
    with open(path, "rb") as f:
        data = f.read()
    return parse(data, path)


def _package():
    try:
        import c3d
    except ImportError:
        return None
    return c3d


class _Layout:
    """What the package read of the header and parameters, checked before any array is made."""

    def __init__(self, reader, data: bytes, path):
        def bad(message: str) -> FormatError:
            return FormatError(path, None, message)

        self.points = int(reader.point_used)
        if self.points < 1:
            raise bad("no 3D points in this C3D file (POINT:USED is 0): nothing to show")
        self.rate = float(reader.point_rate)
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise bad(f"POINT:RATE is {self.rate}, expected a positive frame rate")
        self.scale = float(reader.point_scale)
        if not (self.scale != 0 and math.isfinite(self.scale)):
            raise bad(f"POINT:SCALE is {self.scale}, expected a non-zero number")
        self.first = int(reader.first_frame)
        self.frames = int(reader.last_frame) - self.first + 1
        if self.frames < 1:
            raise bad(f"the frame range {self.first}-{int(reader.last_frame)} has no frames")
        self.processor = str(reader.proc_type)
        self.word = 4 if self.scale < 0 else 2
        analog = int(reader.analog_used) * int(reader.analog_per_frame) if int(reader.analog_used) > 0 else 0
        if analog < 0:
            raise bad(f"{analog} analog samples a frame")
        self.stride = (4 * self.points + analog) * self.word
        self.start = (int(reader.header.data_block) - 1) * 512
        if not 0 < self.start < len(data):
            raise bad(f"the data section (block {int(reader.header.data_block)}) is not in the file")
        whole = (len(data) - self.start) // self.stride
        if whole < self.frames:
            raise bad(f"the file ends in frame {whole + 1} of {self.frames} (truncated?)")


def _points(data: bytes, lay: _Layout) -> np.ndarray:
    """(F, P, 3) float64 coordinates in the file's axes, NaN where a point is invalid."""
    F, P = lay.frames, lay.points
    rows = np.frombuffer(data, np.uint8, count=F * lay.stride, offset=lay.start).reshape(F, lay.stride)
    raw = np.ascontiguousarray(rows[:, : 4 * P * lay.word])
    big = lay.processor.upper() == "MIPS"
    if lay.word == 2:
        words = raw.view(">i2" if big else "<i2").reshape(F, P, 4)
        xyz = words[..., :3] * abs(lay.scale)
        invalid = words[..., 3] < 0
    else:
        if lay.processor.upper() == "DEC":
            from c3d import DEC_to_IEEE_BYTES

            floats = np.asarray(DEC_to_IEEE_BYTES(raw.tobytes()), np.float32).reshape(F, P, 4)
        else:
            floats = raw.view(">f4" if big else "<f4").reshape(F, P, 4)
        xyz = floats[..., :3].astype(np.float64)
        last = floats[..., 3]
        with np.errstate(invalid="ignore"):
            # the fourth word is an integer stored as a float: negative marks the point invalid
            invalid = ~np.isfinite(last) | (np.trunc(last) < 0)
    invalid |= ~np.isfinite(xyz).all(axis=-1)
    xyz[invalid] = np.nan
    return xyz


def _screen_axis(text: str | None) -> tuple[int, float] | None:
    t = (text or "").strip().upper()
    if len(t) == 2 and t[0] in "+-" and t[1] in AXES:
        return AXES[t[1]], (1.0 if t[0] == "+" else -1.0)
    return None


def _to_y_up(reader, notes: list[str]) -> np.ndarray:
    """(3, 3) rows: the lab axes that become Seam's x (screen right), y (up) and z (their cross)."""
    read = []
    for key in ("POINT:X_SCREEN", "POINT:Y_SCREEN"):
        p = reader.get(key)
        read.append(_screen_axis(p.string_value) if p is not None and p.bytes_per_element == -1 else None)
    x, y = read
    if x is None or y is None or x[0] == y[0]:
        notes.append("no usable POINT:X_SCREEN / Y_SCREEN: the lab's Z is taken as up")
        x, y = (0, 1.0), (2, 1.0)
    m = np.zeros((3, 3))
    for row, (axis, sign) in enumerate((x, y)):
        m[row, axis] = sign
    m[2] = np.cross(m[0], m[1])
    return m


def _unit(reader, notes: list[str]) -> tuple[str, float]:
    p = reader.get("POINT:UNITS")
    text = p.string_value.strip() if p is not None and p.bytes_per_element == -1 else ""
    if not text:
        notes.append("no POINT:UNITS: taken as mm, the C3D default")
        return "mm", 0.001
    try:
        mpu = unit_from_name(text)
    except ValueError:
        notes.append(f"POINT:UNITS is {text[:20]!r}, not a length unit Seam knows: taken as mm")
        return "mm", 0.001
    return (text.lower() if text.lower() in ("mm", "cm", "m") else text), mpu


def _labels(reader, n: int) -> list[str]:
    """Point names: POINT:LABELS (then LABELS2, ... past 255 points); blank ones numbered,
    repeated ones told apart."""
    names: list[str] = []
    for key in ["POINT:LABELS"] + [f"POINT:LABELS{k}" for k in range(2, 10)]:
        p = reader.get(key)
        if p is None or p.bytes_per_element != -1 or len(names) >= n:
            break
        arr = np.atleast_1d(p.string_array)
        names.extend(str(s).strip() for s in arr.ravel())
    names = (names + [""] * n)[:n]
    seen: dict[str, int] = {}
    out = []
    for k, name in enumerate(names):
        name = name or f"point {k + 1}"
        seen[name] = seen.get(name, 0) + 1
        out.append(name if seen[name] == 1 else f"{name} ({seen[name]})")
    return out


def parse(data: bytes, path="<bytes>") -> Markers:
    package = _package()
    if package is None:
        raise FormatError(path, None, "reading C3D needs the c3d package (pip install c3d)")
    notes: list[str] = []
    try:
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            reader = package.Reader(io.BytesIO(data))
            lay = _Layout(reader, data, path)
            names = _labels(reader, lay.points)
            unit, mpu = _unit(reader, notes)
            axes = _to_y_up(reader, notes)
    except FormatError:
        raise
    except Exception as e:  # the package's refusal of a file it cannot parse, whatever its type
        kind = type(e).__name__ if type(e).__module__ == "builtins" else f"{type(e).__module__}.{type(e).__name__}"
        raise FormatError(path, None, f"not a readable C3D file ({kind}: {e})"[:300]) from None
    for w in said:
        text = " ".join(str(w.message).split())
        if "No analog data" not in text:  # markers only: the analog channels are not read
            notes.append(f"the c3d package: {text}"[:200])
    positions = _points(data, lay) @ axes.T
    frames = np.arange(lay.frames)
    name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    return Markers(
        names,
        positions,
        1.0 / lay.rate,
        name=name,
        source=os.fspath(path),
        format="c3d",
        unit=unit,
        meters_per_unit=mpu,
        frame_numbers=(lay.first + frames).astype(float),
        times=frames / lay.rate,
        notes=notes,
    )
