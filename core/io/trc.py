"""TRC (Motion Analysis / OpenSim marker trajectories): points without a skeleton.

The value rows are trusted over the header's NumFrames, as OpenSim does (with a note on
the markers when they differ)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..clip import Markers
from ..units import unit_from_name
from .errors import FormatError


def read(path) -> Markers:
    with open(path, "rb") as f:
        data = f.read()
    return parse(data, path)


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _row_values(line: str, expected: int, n: int, path) -> list[str]:
    """The fields of a value row. Empty fields are missing values; a row may end in a
    tab and may separate with runs of tabs or spaces where no value is missing."""
    fields = [f.strip() for f in line.rstrip("\r\n").split("\t")]
    while len(fields) > expected and fields[-1] == "":
        fields.pop()
    if len(fields) == expected:
        return fields
    toks = line.split()
    if len(toks) == expected:
        return toks
    got = max(len(toks), len(fields))
    raise FormatError(path, n, f"row has {got} values, expected {expected} (frame, time and x, y, z of each marker)")


def parse(data: bytes, path="<bytes>") -> Markers:
    if not data.strip():
        raise FormatError(path, 1, "file is empty: expected PathFileType")
    if b"\x00" in data:
        raise FormatError(path, data[: data.index(b"\x00")].count(b"\n") + 1, "binary data in TRC text")
    lines = _decode(data).splitlines()
    if not lines[0].startswith("PathFileType"):
        raise FormatError(path, 1, f"expected PathFileType, got {lines[0][:30]!r}")
    if len(lines) < 5:
        raise FormatError(path, len(lines), "the header ends early: expected 5 header lines")
    # header values may be separated by runs of tabs (OpenSim's walk files): none is empty
    keys = lines[1].split()
    vals = lines[2].split()
    header = dict(zip(keys, vals))
    for k in ("DataRate", "NumFrames", "NumMarkers"):
        if k not in header or not header[k]:
            raise FormatError(path, 3, f"the header has no {k}")
    try:
        rate = float(header["DataRate"])
        n_frames = int(float(header["NumFrames"]))
        n_markers = int(float(header["NumMarkers"]))
    except ValueError:
        raise FormatError(path, 3, "DataRate, NumFrames and NumMarkers must be numbers") from None
    if not (rate > 0 and math.isfinite(rate)) or n_frames < 0 or n_markers < 1:
        raise FormatError(path, 3, f"bad header values: DataRate {rate}, NumFrames {n_frames}, NumMarkers {n_markers}")
    unit = header.get("Units", "mm") or "mm"
    try:
        mpu = unit_from_name(unit)
    except ValueError:
        raise FormatError(path, 3, f"unknown Units {unit!r}; expected mm, cm or m") from None

    names_fields = [f.strip() for f in lines[3].split("\t")]
    if len(names_fields) < 2 or names_fields[0] != "Frame#":
        raise FormatError(path, 4, "expected 'Frame#<TAB>Time<TAB>markers...'")
    names = [f for f in names_fields[2:] if f]
    if len(names) != n_markers:
        raise FormatError(path, 4, f"NumMarkers says {n_markers} but {len(names)} marker names are listed")
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise FormatError(path, 4, f"marker name {dup!r} is listed twice")
    expected = 2 + 3 * n_markers
    rows: list[list[float]] = []
    frame_no: list[float] = []
    times: list[float] = []
    last = 5
    for n, line in enumerate(lines[5:], start=6):
        if not line.strip():
            continue
        last = n
        fields = _row_values(line, expected, n, path)
        try:
            frame_no.append(float(fields[0]))
            times.append(float(fields[1]))
            rows.append([float(f) if f else math.nan for f in fields[2:]])
        except ValueError:
            if not (fields[0] and fields[1]):
                raise FormatError(path, n, "expected a frame number and a time, got an empty field") from None
            bad = next((f for f in fields if f and not _is_number(f)), "")
            raise FormatError(path, n, f"expected a number, got {bad[:30]!r}") from None
        if any(math.isinf(v) for v in rows[-1]):
            raise FormatError(path, n, "infinite coordinate")
    if not rows:
        raise FormatError(path, last, "the file has no value rows: expected 'Frame#<TAB>Time<TAB>x<TAB>y<TAB>z...'")
    notes = []
    if len(rows) != n_frames:
        notes.append(f"NumFrames says {n_frames} but the file has {len(rows)} rows: the rows are read, as OpenSim does")
    positions = np.asarray(rows, dtype=float).reshape(len(rows), n_markers, 3)
    name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    return Markers(
        names,
        positions,
        1.0 / rate,
        name=name,
        source=os.fspath(path),
        unit=unit,
        meters_per_unit=mpu,
        frame_numbers=np.asarray(frame_no),
        times=np.asarray(times),
        notes=notes,
    )


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False
