"""BVH (Biovision Hierarchy) read and write.

The hierarchy is parsed token by token with line numbers; the motion rows, which are
nearly all of the file, go to numpy's C text reader in one call. Only when that fails
(or the row count is off) does a line-by-line pass run, to name the offending line.

Sloppy files that Blender or assimp open are opened too, each with a note on the clip: a
name after `End Site` (Blender ignores it), more rows than `Frames:` (assimp reads the
declared count), and a hierarchy without motion or with `Frames: 0` (the rest pose, one
frame: the T-pose files kept for retargeting).
"""

from __future__ import annotations

import io
import os
import re
import warnings
from collections import Counter

import numpy as np

from .. import quat
from ..clip import Clip
from ..runs import runs
from ..skeleton import CHANNEL_NAMES, Skeleton, channel_layout_problem
from ..units import clip_height, guess_unit
from .atomic import atomic_open
from .errors import FormatError

_CHANNEL_BY_LOWER = {c.lower(): c for c in CHANNEL_NAMES}
_MOTION_RE = re.compile(rb"^[ \t]*MOTION[ \t]*\r?$", re.M | re.I)


def read(path) -> Clip:
    with open(path, "rb") as f:
        data = f.read()
    return parse(data, path)


def _decode(data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _number(tok: str, path, line: int, what: str) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise FormatError(path, line, f"expected a number for {what}, got {tok!r}") from None
    if not np.isfinite(v):
        raise FormatError(path, line, f"{what} is {tok}, expected a finite number")
    return v


class _Tokens:
    """Whitespace tokens of the hierarchy text with their line numbers."""

    def __init__(self, text: str, path, first_line: int = 1, then: str | None = None):
        self.path = path
        self.then = then  # what follows the text (MOTION), for messages at its end
        self.items: list[tuple[str, int]] = []
        for n, line in enumerate(text.splitlines(), start=first_line):
            toks = line.replace("{", " { ").replace("}", " } ").split()
            self.items.extend((t, n) for t in toks)
        self.i = 0
        n_lines = len(text.splitlines())
        # at the end: the line of what follows (MOTION), or the file's last line
        self.last_line = first_line + n_lines if then else max(first_line + n_lines - 1, 1)

    def peek(self) -> tuple[str | None, int]:
        if self.i < len(self.items):
            return self.items[self.i]
        return None, self.last_line

    def ends(self) -> str:
        return f"{self.then} comes" if self.then else "file ends"

    def next(self, what: str) -> tuple[str, int]:
        tok, line = self.peek()
        if tok is None:
            raise FormatError(self.path, line, f"{self.ends()} where {what} was expected")
        self.i += 1
        return tok, line

    def rest_of_line(self, line: int) -> list[str]:
        """Tokens remaining on `line` (consumed)."""
        out = []
        while self.i < len(self.items) and self.items[self.i][1] == line:
            out.append(self.items[self.i][0])
            self.i += 1
        return out


def _parse_hierarchy(text: str, path, then: str | None, notes: list[str]):
    """Joints: names, parents, offsets, channels; what was forgiven goes to `notes`."""
    toks = _Tokens(text, path, then=then)
    end_names: list[tuple[int, str]] = []  # (line, name) of names written after End Site
    head, line = toks.next("HIERARCHY")
    if head.upper() != "HIERARCHY":
        raise FormatError(path, line, f"expected HIERARCHY, got {head[:40]!r}")
    tok: str | None
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[tuple[str, ...]] = []
    first_seen: dict[str, int] = {}
    is_end_site: list[bool] = []

    while True:
        tok, line = toks.peek()
        if tok is None:
            break
        if tok.upper() != "ROOT":
            if tok.upper() == "MOTION":
                break
            raise FormatError(path, line, f"expected ROOT or MOTION, got {tok[:40]!r}")
        # one ROOT block, parsed with an explicit stack (no recursion limit to hit)
        stack: list[tuple[int, int, dict]] = []  # (joint index, line opened, seen keys)
        kind: str | None
        kind, line = toks.next("ROOT")
        parent = -1
        while True:
            if kind is not None:
                if kind.upper() == "END":
                    site, sline = toks.next("Site")
                    if site.upper() != "SITE":  # 'End Site4' too: a name glued on is no name
                        said = f"expected 'End Site', got 'End {site[:40]}'"
                        raise FormatError(path, line, f"{said} (a name after End Site needs a space)")
                    extra = toks.rest_of_line(sline)
                    if extra and extra[-1] == "{":
                        toks.i -= 1
                        extra = extra[:-1]
                    if extra:  # 'End Site Head_end', 'End Site #5': Blender ignores the name
                        end_names.append((sline, " ".join(extra)))
                    base = names[parent] + "_End"
                    name, k = base, 1
                    while name in first_seen:
                        k += 1
                        name = f"{base}{k}"
                    end = True
                else:
                    parts = toks.rest_of_line(line)
                    if parts and parts[-1] == "{":
                        toks.i -= 1
                        parts = parts[:-1]
                    if not parts:
                        raise FormatError(path, line, f"expected a name after {kind}")
                    name = " ".join(parts)
                    if name in first_seen:
                        raise FormatError(
                            path, line, f"duplicate joint name {name!r} (first defined at line {first_seen[name]})"
                        )
                    end = False
                brace, bline = toks.next("'{'")
                if brace != "{":
                    raise FormatError(path, bline, f"expected '{{' after {kind} {name}, got {brace[:40]!r}")
                first_seen[name] = line
                names.append(name)
                parents.append(parent)
                offsets.append([0.0, 0.0, 0.0])
                channels.append(())
                is_end_site.append(end)
                stack.append((len(names) - 1, line, {}))
                kind = None
            # inside the block on top of the stack
            j, opened, seen = stack[-1]
            tok, line = toks.peek()
            if tok is None:
                raise FormatError(
                    path, line, f"{toks.ends()} inside {names[j]!r} (opened at line {opened}): expected '}}'"
                )
            toks.i += 1
            key = tok.upper()
            if key == "OFFSET":
                if "OFFSET" in seen:
                    raise FormatError(path, line, f"second OFFSET in {names[j]!r}")
                vals = toks.rest_of_line(line)
                if len(vals) != 3:
                    raise FormatError(path, line, f"expected OFFSET with 3 numbers, got {len(vals)}")
                offsets[j] = [_number(v, path, line, "OFFSET") for v in vals]
                seen["OFFSET"] = line
            elif key == "CHANNELS":
                if is_end_site[j]:
                    raise FormatError(path, line, "an End Site has no CHANNELS")
                if "CHANNELS" in seen:
                    raise FormatError(path, line, f"second CHANNELS in {names[j]!r}")
                vals = toks.rest_of_line(line)
                if not vals:
                    raise FormatError(path, line, "expected the channel count after CHANNELS")
                try:
                    n = int(vals[0])
                except ValueError:
                    raise FormatError(
                        path, line, f"expected the channel count after CHANNELS, got {vals[0]!r}"
                    ) from None
                listed = vals[1:]
                if n != len(listed):
                    raise FormatError(path, line, f"CHANNELS says {n} but lists {len(listed)} channels")
                chans = tuple(_CHANNEL_BY_LOWER.get(c.lower(), c) for c in listed)  # any case
                problem = channel_layout_problem(chans)
                if problem:
                    raise FormatError(path, line, problem)
                channels[j] = chans
                seen["CHANNELS"] = line
            elif key in ("JOINT", "END"):
                if is_end_site[j]:
                    raise FormatError(path, line, "an End Site cannot have children")
                kind, parent = tok, j
                continue
            elif tok == "}":
                if "OFFSET" not in seen:
                    raise FormatError(path, line, f"{names[j]!r} (line {opened}) has no OFFSET")
                stack.pop()
                if not stack:
                    break
            elif tok == "{":
                raise FormatError(path, line, "unexpected '{'")
            else:
                raise FormatError(
                    path, line, f"expected OFFSET, CHANNELS, JOINT, End Site or '}}' in {names[j]!r}, got {tok[:40]!r}"
                )
    if not names:
        tok, line = toks.peek()
        raise FormatError(path, line, "expected ROOT: the hierarchy has no joints")
    if end_names:
        first_line, first = end_names[0]
        notes.append(
            f"a name after 'End Site' ignored, as Blender does: {len(end_names)} End Site(s), "
            f"the first at line {first_line} ({first[:30]!r})"
        )
    stopped, stop_line = toks.peek()
    return names, parents, offsets, channels, (stop_line if stopped is not None else None)


def _header_value(line: str, key: str, path, n: int) -> str:
    m = re.match(rf"^\s*{key}\s*:\s*(\S+)\s*$", line, re.I)
    if not m:
        raise FormatError(path, n, f"expected '{key}: <value>', got {line.strip()[:60]!r}")
    return m.group(1)


def _diagnose_rows(body, first_line: int, n_channels: int, n_frames: int, path):
    """Line-by-line check of the motion rows, to name what the fast reader refused: the
    first row of another width (and whether every row has it: the writer's bug, or only
    some: damage), the first value that is no finite number, or too few rows."""
    C = n_channels
    widths: Counter = Counter()
    first_bad: tuple[int, int] | None = None  # (line, width) of the first row of another width
    rows = 0
    n = last = first_line - 1
    for n, raw in enumerate(bytes(body).decode("latin-1").splitlines(), start=first_line):
        toks = raw.split()
        if not toks:
            continue
        rows += 1
        last = n
        widths[len(toks)] += 1
        if len(toks) != C:
            if first_bad is None:
                first_bad = (n, len(toks))
            continue
        if first_bad is not None:
            continue  # the width problem comes first in the file: that is what is said
        for col, t in enumerate(toks, start=1):
            try:
                v = float(t)
            except ValueError:
                raise FormatError(path, n, f"value {col} is {t[:30]!r}, expected a number") from None
            if not np.isfinite(v):
                raise FormatError(path, n, f"value {col} is {t}, expected a finite number")
    if first_bad is not None:
        line, w = first_bad
        k = rows - widths[C]
        said = f"row has {w} values, expected {C} (the channels of the hierarchy)"
        if k == 1 and w < C and line == last and rows <= n_frames:
            raise FormatError(
                path, line, f"{said}: the file ends inside motion row {rows} of the {n_frames} declared (truncated?)"
            )
        if len(widths) == 1:
            raise FormatError(
                path,
                line,
                f"{said}: every motion row has {w}, so the program that wrote the file wrote rows "
                "that do not match its hierarchy",
            )
        raise FormatError(
            path,
            line,
            f"{said}; {_rows(k)} of the {rows} {'has' if k == 1 else 'have'} another width: the file is damaged",
        )
    if rows < n_frames:
        raise FormatError(
            path, max(n, first_line), f"'Frames: {n_frames}' but the file has only {rows} motion rows (truncated?)"
        )
    return None


def _rows(n: int) -> str:
    return f"{n} motion row" + ("" if n == 1 else "s")


REST_POSE_FRAME_TIME = 1.0 / 30.0  # for a hierarchy without a Frame Time (Blender: the scene's rate)


def parse(data: bytes, path="<bytes>") -> Clip:
    if not data[:4096].strip() and not data.strip():
        raise FormatError(path, 1, "file is empty: expected HIERARCHY")
    m = _MOTION_RE.search(data)
    head = data[: m.start()] if m else data
    if b"\x00" in head:
        raise FormatError(
            path, head[: head.index(b"\x00")].count(b"\n") + 1, "binary data where BVH text (HIERARCHY) was expected"
        )
    text = _decode(head)
    notes: list[str] = []
    names, parents, offsets, channels, motion_token = _parse_hierarchy(text, path, "MOTION" if m else None, notes)
    n_channels = sum(len(c) for c in channels)
    if m is None:
        if motion_token is not None:
            raise FormatError(path, motion_token, "MOTION must stand on a line of its own, before 'Frames:'")
        if n_channels == 0:
            raise FormatError(path, text.count("\n") + 1, "expected MOTION after the hierarchy")
        notes.append("no MOTION section: the rest pose, as one frame at 30 fps (as Blender imports it)")
        return _clip(_skeleton(names, parents, offsets, channels), None, REST_POSE_FRAME_TIME, path, notes)
    motion_line = head.count(b"\n") + 1

    # Frames: and Frame Time: lines (blank lines allowed between)
    pos = data.index(b"\n", m.start()) + 1 if b"\n" in data[m.start() :] else len(data)
    line_no = motion_line + 1
    header: list[tuple[str, int]] = []
    while len(header) < 2 and pos < len(data):
        end = data.find(b"\n", pos)
        end = len(data) if end < 0 else end
        raw = data[pos:end].decode("latin-1")
        if raw.strip():
            header.append((raw, line_no))
        pos = end + 1
        line_no += 1
    if not header:
        raise FormatError(path, line_no - 1, "file ends where 'Frames:' / 'Frame Time:' was expected")
    frames_txt = _header_value(header[0][0], "Frames", path, header[0][1])
    try:
        n_frames = int(frames_txt)
    except ValueError:
        raise FormatError(path, header[0][1], f"expected a whole number of frames, got {frames_txt!r}") from None
    if n_frames < 0:
        raise FormatError(path, header[0][1], f"expected a number of frames of 0 or more, got {n_frames}")
    if len(header) < 2:
        if n_frames:
            raise FormatError(path, line_no - 1, "file ends where 'Frames:' / 'Frame Time:' was expected")
        frame_time = REST_POSE_FRAME_TIME
    else:
        ft_txt = _header_value(header[1][0], r"Frame\s*Time", path, header[1][1])
        frame_time = _number(ft_txt, path, header[1][1], "Frame Time")
        if frame_time <= 0:
            raise FormatError(path, header[1][1], f"Frame Time must be positive, got {ft_txt}")

    if n_channels == 0:
        raise FormatError(path, motion_line, "the hierarchy has no CHANNELS: nothing to animate")
    skeleton = _skeleton(names, parents, offsets, channels)
    if n_frames == 0:
        rows = sum(1 for raw in data[pos:].splitlines() if raw.strip())
        notes.append(
            "'Frames: 0': the rest pose, as one frame (as Blender imports it)"
            + (f"; the {_rows(rows)} after it are not read" if rows else "")
        )
        return _clip(skeleton, None, frame_time, path, notes)
    motion, extra = _read_motion(data, pos, line_no, n_frames, skeleton, path)
    if extra:
        notes.append(
            f"{_rows(extra)} more than 'Frames: {n_frames}': the declared {n_frames} are read (as assimp does)"
        )
    return _clip(skeleton, motion, frame_time, path, notes)


def _skeleton(names, parents, offsets, channels) -> Skeleton:
    return Skeleton(names, np.asarray(parents), offsets, channels)


def _clip(skeleton: Skeleton, motion, frame_time: float, path, notes: list[str]) -> Clip:
    """The clip of the motion read, or of the rest pose (one frame) when `motion` is None."""
    if motion is None:
        rotations = np.zeros((1, skeleton.n_joints, 4))
        rotations[..., 0] = 1.0
        motion = rotations, skeleton.offsets[None].copy()
    rotations, translations = motion
    name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    clip = Clip(
        skeleton, rotations, translations, frame_time, name=name, source=os.fspath(path), format="bvh", notes=notes
    )
    clip.unit, clip.meters_per_unit = guess_unit(clip_height(clip))
    return clip


_CHUNK_BYTES = 4 << 20  # rows are parsed a few MB at a time ...
_BLOCK_VALUES = 16384  # ... and converted in blocks of about this many angles a column (in cache)


class _MotionLayout:
    """Where each column of a motion row goes: translation axes, and per rotation
    order the joints and their three angle columns."""

    def __init__(self, skeleton: Skeleton):
        self.offsets = skeleton.offsets
        self.n_channels = skeleton.n_channels
        self.positions: list[tuple[int, int, int]] = []  # (joint, axis, column)
        groups: dict[str, tuple[list[int], list[list[int]]]] = {}
        static = []
        col = 0
        for j, chans in enumerate(skeleton.channels):
            rot_cols = []
            for ch in chans:
                if ch.endswith("position"):
                    self.positions.append((j, "XYZ".index(ch[0]), col))
                else:
                    rot_cols.append(col)
                col += 1
            if rot_cols:
                joints, cols = groups.setdefault(skeleton.rotation_order(j) or "", ([], []))
                joints.append(j)
                cols.append(rot_cols)
            else:
                static.append(j)
        self.static = runs(static)
        self.groups = [(order, runs(joints), np.asarray(cols)) for order, (joints, cols) in groups.items()]
        widest = max((len(c) for _, _, c in self.groups), default=1)
        self.block_rows = int(np.clip(_BLOCK_VALUES // widest, 64, 1024))

    def convert(self, values: np.ndarray, rotations: np.ndarray, translations: np.ndarray):
        """Fill rotations (n, J, 4) and translations (n, J, 3) from rows (n, channels),
        a cache-sized block of rows at a time."""
        translations[...] = self.offsets
        for j, axis, col in self.positions:
            translations[:, j, axis] = values[:, col]
        for a, b, _ in self.static:
            rotations[:, a:b] = (1.0, 0.0, 0.0, 0.0)
        n = self.block_rows
        for f0 in range(0, values.shape[0], n):
            block = values[f0 : f0 + n]
            out = rotations[f0 : f0 + n]
            for order, spans, cols in self.groups:
                trig = [_half_angle_trig(np.take(block, cols[:, k], axis=1)) for k in range(3)]
                q = quat.from_half_angle_trig([t[0] for t in trig], [t[1] for t in trig], order)
                if len(spans) == 1:
                    a, b, _ = spans[0]
                    out[:, a:b] = q
                    continue
                for a, b, i in spans:
                    out[:, a:b] = q[:, i : i + b - a]


def _read_motion(data: bytes, pos: int, first_line: int, n_frames: int, skeleton: Skeleton, path):
    layout = _MotionLayout(skeleton)
    C, J = layout.n_channels, skeleton.n_joints
    body = memoryview(data)[pos:]
    # every row takes at least two bytes a value: a 'Frames:' beyond that is a lie,
    # found before anything that size is allocated
    if n_frames > len(body) // (2 * C) + 1:
        _diagnose_rows(body, first_line, C, n_frames, path)
    rotations = np.empty((n_frames, J, 4))
    translations = np.empty((n_frames, J, 3))
    done = 0  # rows converted
    extra = 0  # rows after the declared count: checked, not read
    start = 0
    ok = True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        while start < len(body) and ok:
            stop = min(len(body), start + _CHUNK_BYTES)
            if stop < len(body):
                nl = data.find(b"\n", pos + stop)
                stop = len(body) if nl < 0 else nl - pos + 1
            try:
                values = np.loadtxt(io.BytesIO(body[start:stop]), dtype=np.float64, comments=None, ndmin=2)
            except (ValueError, IndexError):
                ok = False
                break
            n = values.shape[0]
            if n and (values.shape[1] != C or (not np.isfinite(values.sum()) and not np.isfinite(values).all())):
                ok = False
                break
            take = min(n, n_frames - done)
            if take:
                layout.convert(values[:take], rotations[done : done + take], translations[done : done + take])
            done += take
            extra += n - take
            start = stop
    if not ok or done != n_frames:
        _diagnose_rows(body, first_line, C, n_frames, path)
        raise FormatError(path, first_line, "the motion rows could not be read")  # pragma: no cover
    return (rotations, translations), extra


def _half_angle_trig(degrees: np.ndarray):
    """sin and cos of half of every angle, for the Euler conversion. cos comes from
    sqrt(1 - sin^2), right in sign while |angle| <= 180 (nearly all values); the rest
    get np.cos. Saves a third of the trigonometry."""
    k = 0.5 * np.pi / 180.0
    s = np.multiply(degrees, k)
    np.sin(s, out=s)
    c = np.multiply(s, s)
    np.subtract(1.0, c, out=c)
    np.sqrt(c, out=c)
    if degrees.size and (degrees.max() > 180.0 or degrees.min() < -180.0):
        wide = np.abs(degrees) > 180.0
        c[wide] = np.cos(degrees[wide] * k)
    return s, c


def _fmt(v: float) -> str:
    return repr(float(v))


def write(clip: Clip, path) -> None:
    """Write a clip as BVH; atomically (a failed write leaves any old file as it was)."""
    text = dumps(clip)
    with atomic_open(path, "w", newline="\n", encoding="utf-8") as f:
        f.write(text)


def channel_values(clip: Clip) -> np.ndarray:
    """The motion rows (F, channels) for the clip's channel layout, rotations in degrees."""
    sk = clip.skeleton
    F = clip.n_frames
    cols = []
    for j, chans in enumerate(sk.channels):
        if not chans:
            continue
        order = sk.rotation_order(j)
        euler = np.zeros((F, 3))
        if order:
            euler = np.unwrap(quat.to_euler(clip.rotations[:, j], order, degrees=True), period=360.0, axis=0)
        r = 0
        for c in chans:
            if c.endswith("position"):
                cols.append(clip.translations[:, j, "XYZ".index(c[0])])
            else:
                cols.append(euler[:, r])
                r += 1
    return np.stack(cols, axis=1) if cols else np.zeros((F, 0))


def dumps(clip: Clip) -> str:
    sk = clip.skeleton
    out = ["HIERARCHY"]
    children: list[list[int]] = [[] for _ in range(sk.n_joints)]
    for j, p in enumerate(sk.parents):
        if p >= 0:
            children[p].append(j)
    ends = set(int(e) for e in sk.end_sites)

    # depth-first with an explicit stack: a hostile file may nest deeper than Python recurses
    stack: list[tuple[int, int, bool]] = [(r, 0, False) for r in reversed(sk.roots)]
    while stack:
        j, depth, closing = stack.pop()
        pad = "\t" * depth
        if closing:
            out.append(f"{pad}}}")
            continue
        off = " ".join(_fmt(v) for v in sk.offsets[j])
        if j in ends and sk.parents[j] >= 0:
            out.extend([f"{pad}End Site", f"{pad}{{", f"{pad}\tOFFSET {off}", f"{pad}}}"])
            continue
        out.append(f"{pad}{'ROOT' if sk.parents[j] < 0 else 'JOINT'} {sk.names[j]}")
        out.append(f"{pad}{{")
        out.append(f"{pad}\tOFFSET {off}")
        if sk.channels[j] or sk.parents[j] < 0:
            out.append(f"{pad}\tCHANNELS {len(sk.channels[j])} {' '.join(sk.channels[j])}".rstrip())
        stack.append((j, depth, True))
        stack.extend((c, depth + 1, False) for c in reversed(children[j]))
    values = channel_values(clip)
    out.append("MOTION")
    out.append(f"Frames: {clip.n_frames}")
    out.append(f"Frame Time: {_fmt(clip.frame_time)}")
    buf = io.StringIO()
    np.savetxt(buf, values, fmt="%.10g", delimiter=" ")
    return "\n".join(out) + "\n" + buf.getvalue()
