"""The batch in-betweening interface (`seam inbetween`): a folder of windows to fill.

IN_DIR/windows.json is {"fps", "context", "lengths", "windows": [{"name", "n", "frames",
"transition": [first, last], "target": t}, ...]}; each IN_DIR/<name>.bvh has `frames` frames:
context frames 0..first-1, placeholder frames first..last (any values) and the target frame
t = last + 1. The output BVH is the input file with the placeholder rows replaced and every
other byte as it was. Each window is filled from its context frames, its target frame and
the database only.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import io
from ..clip import Clip, Markers
from ..io.bvh import channel_values

SPEC = "windows.json"
MODES = ("direct", "search", "graph", "learned")


class SpecError(Exception):
    """windows.json, or a file it names, is not what it should be (one line, for a person)."""


@dataclass
class Window:
    name: str
    n: int
    frames: int
    first: int
    last: int
    target: int


@dataclass
class Spec:
    fps: float
    context: int
    lengths: list
    windows: list[Window]


def _int(v, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer():
        raise SpecError(f"{where}: expected a whole number, got {json.dumps(v)}")
    return int(v)


def read_spec(folder) -> Spec:
    path = Path(folder) / SPEC
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SpecError(f"{path}: cannot open: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise SpecError(f"{path}: not UTF-8 text") from None
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise SpecError(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from None
    if not isinstance(d, dict):
        raise SpecError(f"{path}: expected a JSON object with fps, context, lengths and windows")
    for key in ("fps", "context", "lengths", "windows"):
        if key not in d:
            raise SpecError(f"{path}: '{key}' is missing")
    fps = d["fps"]
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (math.isfinite(fps) and fps > 0):
        raise SpecError(f"{path}: fps must be a positive number, got {json.dumps(fps)}")
    context = _int(d["context"], f"{path}: context")
    if not isinstance(d["lengths"], list) or not isinstance(d["windows"], list):
        raise SpecError(f"{path}: 'lengths' and 'windows' must be lists")
    windows = []
    names = set()
    for i, w in enumerate(d["windows"]):
        where = f"{path}: windows[{i}]"
        if not isinstance(w, dict):
            raise SpecError(f"{where}: expected an object")
        for key in ("name", "n", "frames", "transition", "target"):
            if key not in w:
                raise SpecError(f"{where}: '{key}' is missing")
        name = w["name"]
        if not isinstance(name, str) or not re.fullmatch(r"[\w.\-]+", name) or name.startswith("."):
            raise SpecError(f"{where}: name must be a plain file name, got {json.dumps(name)}")
        if name in names:
            raise SpecError(f"{where}: the name {name!r} is used twice")
        names.add(name)
        tr = w["transition"]
        if not isinstance(tr, list) or len(tr) != 2:
            raise SpecError(f"{where}: transition must be [first, last]")
        first, last = _int(tr[0], where + ".transition"), _int(tr[1], where + ".transition")
        n, frames, target = (
            _int(w["n"], where + ".n"),
            _int(w["frames"], where + ".frames"),
            _int(w["target"], where + ".target"),
        )
        if not 1 <= first <= last:
            raise SpecError(
                f"{where}: transition [{first}, {last}] needs at least one context frame before it and first <= last"
            )
        if last - first + 1 != n:
            raise SpecError(f"{where}: n is {n} but transition [{first}, {last}] has {last - first + 1} frames")
        if target != last + 1:
            raise SpecError(f"{where}: target is {target}, expected the frame after the transition ({last + 1})")
        if frames < target + 1:
            raise SpecError(f"{where}: frames is {frames}, too few to hold the target frame {target}")
        windows.append(Window(name, n, frames, first, last, target))
    return Spec(float(fps), context, d["lengths"], windows)


def load_windows(folder, spec: Spec) -> list[tuple[Window, bytes, Clip]]:
    """Every window's file, read and checked against the spec before anything is written."""
    out = []
    for w in spec.windows:
        path = Path(folder) / f"{w.name}.bvh"
        data = io.read_bytes(path)
        clip = io.loads(data, path)
        if isinstance(clip, Markers) or clip.format != "bvh":
            raise SpecError(f"{path}: expected a BVH file")
        if clip.n_frames != w.frames:
            raise SpecError(f"{path}: has {clip.n_frames} frames, windows.json says {w.frames}")
        if abs(clip.fps - spec.fps) > 1e-3 * spec.fps:
            raise SpecError(f"{path}: {clip.fps:.6g} fps, windows.json says {spec.fps:g}")
        out.append((w, data, clip))
    return out


def fill(clip: Clip, w: Window, db, mode: str, seams=None, model=None):
    """The placeholder frames filled from the window's context, target and the database (or,
    in mode "learned", the model): local rotations (n, J, 4), translations (n, J, 3), and
    the Join made. A model not made for the clip joins directly and says why."""
    from . import graph, join, learned
    from .seams import Seams

    seams = seams or Seams()
    a = clip.slice(0, w.first)
    a.name = f"{w.name} context"
    b = clip.slice(w.target, w.target + 1)
    b.name = f"{w.name} target"
    group = db.group_for(clip.skeleton, clip) if db is not None else None
    notes: list[str] = []
    if mode == "learned" and (model is None or not learned.usable(model, clip, w.n, notes)):
        mode = "direct"
        if model is None:
            notes.append("no in-betweening model: joined directly")
    if mode == "learned":
        j = learned.joined(a, w.first - 1, b, 0, model, w.n, seams, b_fixed=True, group=group)
    elif mode == "direct":
        j = join.direct(
            a,
            w.first - 1,
            b,
            0,
            w.n,
            seams,
            b_fixed=True,
            group=group,
            notes=notes,
        )
    elif mode == "search":
        j = join.searched(a, w.first - 1, b, 0, db, w.n, seams, b_fixed=True)
    elif mode == "graph":
        j = graph.joined(a, w.first - 1, b, 0, db, w.n, seams, b_fixed=True)
    else:
        raise ValueError(f"mode is one of {', '.join(MODES)}, not {mode!r}")
    j.notes = notes + [n for n in j.notes if n not in notes]
    return j.clip.rotations[j.transition], j.clip.translations[j.transition], j


def warnings_of(clip: Clip, w: Window, j) -> list:
    """The warnings (core.transition.warnings) of a window filled by fill(): frames in the
    window's own numbering (its file's rows)."""
    from .warnings import check

    a = clip.slice(0, w.first)
    b = clip.slice(w.target, w.target + 1)
    return check(j.clip, j.first, j.length, a, w.first - 1, b, 0)


def _row_spans(data: bytes) -> list[tuple[int, int]]:
    """(start, end) byte offsets of each motion row (end before the line break)."""
    m = re.search(rb"^[ \t]*MOTION[ \t]*\r?$", data, re.M | re.I)
    if m is None:
        raise SpecError("not a BVH file: no MOTION")
    pos = data.index(b"\n", m.start()) + 1
    seen = 0
    while seen < 2:  # Frames: and Frame Time:
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        if data[pos:end].strip():
            seen += 1
        pos = end + 1
    spans = []
    for line in re.finditer(rb"[^\n]*", data[pos:]):
        a, b = pos + line.start(), pos + line.end()
        if a >= len(data):
            break
        text = data[a:b]
        if text.strip():
            spans.append((a, b - (1 if text.endswith(b"\r") else 0)))
    return spans


def rewrite(data: bytes, clip: Clip, first: int, last: int, rot: np.ndarray, tr: np.ndarray) -> bytes:
    """The file's bytes with the rows of frames first..last replaced by the motion given;
    every other byte unchanged. Angles are put within 180 degrees of the row before."""
    full = clip.with_motion(clip.rotations.copy(), clip.translations.copy())
    full.rotations[first : last + 1] = rot
    full.translations[first : last + 1] = tr
    part = full.slice(first - 1, last + 1)
    values = channel_values(part)
    spans = _row_spans(data)
    before = np.array(data[spans[first - 1][0] : spans[first - 1][1]].split(), float)
    rot_cols = np.array([c.endswith("rotation") for ch in clip.skeleton.channels for c in ch])
    prev = before
    rows = []
    for v in values[1:]:
        v = v.copy()
        v[rot_cols] = v[rot_cols] - 360.0 * np.round((v[rot_cols] - prev[rot_cols]) / 360.0)
        rows.append(" ".join(f"{x:.10g}" for x in v).encode())
        prev = v
    out = bytearray()
    cur = 0
    for f, row in zip(range(first, last + 1), rows):
        a, b = spans[f]
        out += data[cur:a] + row
        cur = b
    out += data[cur:]
    return bytes(out)


def write(out_dir, name: str, data: bytes) -> Path:
    from ..io.atomic import write_bytes

    os.makedirs(out_dir, exist_ok=True)
    path = Path(out_dir) / f"{name}.bvh"
    write_bytes(path, data)
    return path
