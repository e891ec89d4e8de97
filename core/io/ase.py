"""ASE (3ds Max ASCII Scene Export): the node hierarchy and its animation.

What the keys mean is in ../shared/docs/FORMATS.md and data/ase/ASE_SEMANTICS.md:
*NODE_TM is the world transform (rows are the images of the axes), tracks are
parent-local, *CONTROL_POS_SAMPLE is absolute, *CONTROL_ROT_SAMPLE (version > 110) is a
delta on the previous written sample, R_k = Rod(axis_k, -angle_k) R_(k-1), time is in
ticks, and a sample equal to the previous one is not written. Z-up becomes Y-up.
"""

from __future__ import annotations

import math
import os
import re

import numpy as np

from .. import quat
from ..clip import Clip
from ..skeleton import Skeleton
from ..units import clip_height, guess_unit
from .errors import FormatError

OBJECT_KEYS = {"*GEOMOBJECT", "*HELPEROBJECT", "*SHAPEOBJECT", "*CAMERAOBJECT", "*LIGHTOBJECT"}
# blocks whose content we never read: skipped by counting braces only
SKIP_KEYS = {
    "*MESH",
    "*MATERIAL_LIST",
    "*MESH_ANIMATION",
    "*SHAPE_LINE",
    "*CAMERA_SETTINGS",
    "*LIGHT_SETTINGS",
    "*MAP_DIFFUSE",
    "*MATERIAL",
}
POS_KEYS = {
    "*CONTROL_POS_SAMPLE": False,
    "*CONTROL_POS_KEY": True,
    "*CONTROL_TCB_POS_KEY": True,
    "*CONTROL_BEZIER_POS_KEY": True,
}
ROT_KEYS = {
    "*CONTROL_ROT_SAMPLE": False,
    "*CONTROL_ROT_KEY": True,
    "*CONTROL_TCB_ROT_KEY": True,
    "*CONTROL_BEZIER_ROT_KEY": True,
}
SCALE_KEYS = {"*CONTROL_SCALE_SAMPLE", "*CONTROL_SCALE_KEY", "*CONTROL_TCB_SCALE_KEY", "*CONTROL_BEZIER_SCALE_KEY"}
_ANCHOR_RAD = np.radians(0.05)  # print precision of 4 decimals, with margin
MAX_SAMPLES = 50_000_000  # frames x nodes beyond this is not a scene, it is an attack

_TOKEN_RE = re.compile(r'"[^"]*"|\S+')
# Z-up (3ds Max) to Y-up: a rotation of -90 degrees about X, (x, y, z) -> (x, z, -y)
_Z_TO_Y = quat.from_axis_angle(np.array([1.0, 0.0, 0.0]), -np.pi / 2)


class _Block:
    __slots__ = ("key", "args", "line", "children")

    def __init__(self, key, args, line):
        self.key, self.args, self.line, self.children = key, args, line, []

    def first(self, key):
        for c in self.children:
            if c.key == key:
                return c
        return None

    def all(self, key):
        return [c for c in self.children if c.key == key]


def decode(data: bytes) -> str:
    """ASE text from bytes: UTF-16 (with or without BOM), else UTF-8, else Latin-1."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return data.decode("utf-16")
    if len(data) >= 4 and data[1] == 0 and data[3] == 0 and data[0] != 0:
        return data.decode("utf-16-le", errors="replace")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def _parse_tree(text: str, path) -> _Block:
    root = _Block("<file>", [], 0)
    stack = [root]
    skip_depth = 0
    n = 0
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if skip_depth:
            if line.endswith("{"):
                skip_depth += 1
            elif line == "}":
                skip_depth -= 1
            continue
        if line == "}":
            if len(stack) == 1:
                raise FormatError(path, n, "'}' without a matching '{'")
            stack.pop()
            continue
        opens = line.endswith("{")
        if opens:
            line = line[:-1].rstrip()
        if not line.startswith("*"):
            if opens and not line:  # a lone '{' opens a block for the previous item
                prev = stack[-1].children[-1] if stack[-1].children else None
                if prev is None:
                    raise FormatError(path, n, "'{' with nothing before it")
                stack.append(prev)
                continue
            raise FormatError(path, n, f"expected a *KEYWORD line, got {raw.strip()[:50]!r}")
        toks = _TOKEN_RE.findall(line) if '"' in line else line.split()
        block = _Block(toks[0].upper(), toks[1:], n)
        if opens and block.key in SKIP_KEYS:
            skip_depth = 1
            continue
        stack[-1].children.append(block)
        if opens:
            stack.append(block)
    if len(stack) > 1 or skip_depth:
        opened = stack[-1].line if len(stack) > 1 else n
        raise FormatError(path, n, f"file ends inside a block opened at line {opened}: expected '}}'")
    return root


def _unquote(s: str) -> str:
    return s[1:-1] if len(s) >= 2 and s[0] == '"' and s[-1] == '"' else s


def _floats(b: _Block, count: int, path, what: str) -> list[float]:
    if len(b.args) < count:
        raise FormatError(path, b.line, f"{b.key} needs {count} numbers{what}, got {len(b.args)}")
    out = []
    for a in b.args[:count]:
        try:
            v = float(a)
        except ValueError:
            raise FormatError(path, b.line, f"{b.key}: expected a number, got {a[:30]!r}") from None
        if not math.isfinite(v):
            raise FormatError(path, b.line, f"{b.key}: {a} is not a finite number")
        out.append(v)
    return out


def _scene_int(scene: _Block | None, key: str, default: int, path) -> int:
    b = scene.first(key) if scene else None
    if b is None:
        return default
    v = _floats(b, 1, path, "")[0]
    if v != int(v):
        raise FormatError(path, b.line, f"{key} must be a whole number, got {b.args[0]}")
    return int(v)


class _Node:
    def __init__(self, name, parent_name, tm_block, line):
        self.name, self.parent_name, self.tm, self.line = name, parent_name, tm_block, line
        self.pos = None  # (ticks, values (n, 3), lines, keyed)
        self.rot = None  # (ticks, quats (n, 4), lines, keyed)
        self.scaled = False


def _collect_objects(block: _Block, out: list):
    for c in block.children:
        if c.key in OBJECT_KEYS:
            out.append(c)
        elif c.key == "*GROUP":
            _collect_objects(c, out)


def _track(anim: _Block, keys: dict, width: int, path):
    """(ticks, values, lines, keyed) of the first position or rotation track found."""
    for trk in anim.children:
        rows = [c for c in trk.children if c.key in keys]
        if not rows:
            continue
        keyed = keys[rows[0].key]
        ticks, vals, lines = [], [], []
        for r in rows:
            v = _floats(r, 1 + width, path, " (a tick and the values)")
            ticks.append(v[0])
            vals.append(v[1:])
            lines.append(r.line)
        return np.asarray(ticks), np.asarray(vals), lines, keyed
    return None


def _polar(a: np.ndarray):
    """A = R S with R a proper rotation; a mirror (det < 0) goes into S."""
    u, sig, vt = np.linalg.svd(a)
    d = np.sign(np.linalg.det(u @ vt)) or 1.0
    fix = np.diag([1.0, 1.0, d])
    r = u @ fix @ vt
    s = vt.T @ fix @ np.diag(sig) @ vt
    return r, s


def read(path) -> Clip:
    with open(path, "rb") as f:
        data = f.read()
    return parse(data, path)


def parse(data: bytes, path="<bytes>") -> Clip:
    if not data.strip():
        raise FormatError(path, 1, "file is empty: expected *3DSMAX_ASCIIEXPORT")
    text = decode(data)
    first = text.lstrip("\ufeff").lstrip()
    if not first.upper().startswith("*3DSMAX_ASCIIEXPORT"):
        raise FormatError(path, 1, f"expected *3DSMAX_ASCIIEXPORT, got {first[:30]!r}")
    if "\x00" in text:
        raise FormatError(path, text[: text.index("\x00")].count("\n") + 1, "binary data in ASE text")
    tree = _parse_tree(text, path)
    head = tree.children[0]
    version = _floats(head, 1, path, " (the exporter version)")[0] if head.args else 200.0
    notes: list[str] = []

    scene = tree.first("*SCENE")
    first_frame = _scene_int(scene, "*SCENE_FIRSTFRAME", 0, path)
    last_frame = _scene_int(scene, "*SCENE_LASTFRAME", first_frame, path)
    fps = _scene_int(scene, "*SCENE_FRAMESPEED", 30, path)
    tpf = _scene_int(scene, "*SCENE_TICKSPERFRAME", 4800 // max(fps, 1), path)
    line0 = scene.line if scene else 1
    if fps <= 0 or tpf <= 0:
        raise FormatError(path, line0, f"frame speed and ticks per frame must be positive, got {fps}, {tpf}")
    if last_frame < first_frame:
        raise FormatError(path, line0, f"last frame {last_frame} is before first frame {first_frame}")
    n_frames = last_frame - first_frame + 1

    objects: list[_Block] = []
    _collect_objects(tree, objects)
    nodes: list[_Node] = []
    by_name: dict[str, _Node] = {}
    for obj in objects:
        name_b = obj.first("*NODE_NAME")
        if name_b is None or not name_b.args:
            raise FormatError(path, obj.line, f"{obj.key} has no *NODE_NAME")
        parent_b = obj.first("*NODE_PARENT")
        parent = _unquote(" ".join(parent_b.args)) if parent_b and parent_b.args else None
        tms = obj.all("*NODE_TM")
        if not tms:
            raise FormatError(path, obj.line, f"{obj.key} {_unquote(name_b.args[0])!r} has no *NODE_TM")
        obj_nodes: list[_Node] = []
        for k, tm in enumerate(tms):
            nb = tm.first("*NODE_NAME")
            name = _unquote(" ".join(nb.args)) if nb and nb.args else _unquote(" ".join(name_b.args))
            if k > 0 and name == obj_nodes[0].name:
                name += ".Target"
            base, i = name, 1
            while name in by_name:
                i += 1
                name = f"{base} ({i})"
            if name != base:
                notes.append(f"two nodes are named {base!r}; the later one is {name!r}")
            node = _Node(name, parent if k == 0 else None, tm, tm.line)
            nodes.append(node)
            by_name[name] = node
            obj_nodes.append(node)
        for anim in obj.all("*TM_ANIMATION"):
            nb = anim.first("*NODE_NAME")
            target = _unquote(" ".join(nb.args)) if nb and nb.args else obj_nodes[0].name
            node = next((n for n in obj_nodes if n.name == target), obj_nodes[0])
            node.pos = _track(anim, POS_KEYS, 3, path) or node.pos
            node.rot = _track(anim, ROT_KEYS, 4, path) or node.rot
            if any(c.key in SCALE_KEYS for trk in anim.children for c in trk.children):
                node.scaled = True
    if not nodes:
        raise FormatError(path, len(text.splitlines()), "the file has no objects (nodes) to animate")
    if n_frames * len(nodes) > MAX_SAMPLES:
        raise FormatError(path, line0, f"{n_frames} frames x {len(nodes)} nodes is too large to read")

    order, parent = _parents_first(nodes, by_name, path, notes)
    return _build(nodes, order, parent, version, first_frame, n_frames, fps, tpf, notes, path)


def _parents_first(nodes, by_name, path, notes):
    """An order of the nodes with every parent before its children, and each node's parent."""
    index = {id(n): i for i, n in enumerate(nodes)}
    parent = []
    for n in nodes:
        if n.parent_name is None:
            parent.append(-1)
        elif n.parent_name in by_name:
            parent.append(index[id(by_name[n.parent_name])])
        else:
            notes.append(f"{n.name!r} names a parent {n.parent_name!r} that is not in the file; it is read as a root")
            parent.append(-1)
    # depth first from each root, children in file order: the order a BVH of the scene has,
    # so that writing and reading it back keeps every joint's index
    children = [[] for _ in nodes]
    for j, p in enumerate(parent):
        if p >= 0:
            children[p].append(j)
    order = []
    stack = [j for j in range(len(nodes)) if parent[j] < 0][::-1]
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children[j]))
    if len(order) < len(nodes):  # what no root reaches hangs in a loop of parents
        j = next(j for j in range(len(nodes)) if j not in set(order))
        raise FormatError(path, nodes[j].line, f"node {nodes[j].name!r} is its own ancestor")
    return order, parent


def _tm(node: _Node, path):
    rows = []
    for key in ("*TM_ROW0", "*TM_ROW1", "*TM_ROW2", "*TM_ROW3"):
        b = node.tm.first(key)
        if b is None:
            raise FormatError(path, node.tm.line, f"*NODE_TM of {node.name!r} has no {key}")
        rows.append(_floats(b, 3, path, ""))
    m = np.asarray(rows)
    a = m[:3].T  # column-vector linear map: columns are the images of the axes
    if abs(np.linalg.det(a)) < 1e-12:
        raise FormatError(path, node.tm.line, f"*NODE_TM of {node.name!r} is singular")
    return a, m[3]


def _check_ticks(ticks, lines, lo, hi, path, what):
    bad = np.flatnonzero(np.diff(ticks) <= 0)
    if bad.size:
        k = bad[0] + 1
        raise FormatError(
            path,
            lines[k],
            f"{what} sample at tick {ticks[k]:g} does not come after the one before (tick {ticks[k - 1]:g})",
        )
    out = np.flatnonzero((ticks < lo) | (ticks > hi))
    if out.size:
        k = out[0]
        raise FormatError(
            path, lines[k], f"{what} sample at tick {ticks[k]:g} is outside the scene range, ticks {lo:g} to {hi:g}"
        )


def _resample(ticks, values, frame_ticks, step, hold: bool, rotation: bool):
    """Values at frame_ticks. With `hold`, a gap longer than `step` means the samples in it
    were skipped as equal to the previous one: hold, then move over the final step."""
    if hold and len(ticks) > 1:
        gap = np.flatnonzero(np.diff(ticks) > step + 1e-9)
        if gap.size:
            ticks = np.insert(ticks, gap + 1, ticks[gap + 1] - step)
            values = np.insert(values, gap + 1, values[gap], axis=0)
    n = len(ticks)
    i0 = np.clip(np.searchsorted(ticks, frame_ticks, side="right") - 1, 0, n - 1)
    i1 = np.minimum(i0 + 1, n - 1)
    span = ticks[i1] - ticks[i0]
    alpha = np.clip(np.where(span > 0, (frame_ticks - ticks[i0]) / np.where(span > 0, span, 1), 0.0), 0, 1)
    if rotation:
        return quat.slerp(values[i0], values[i1], alpha)
    return values[i0] + (values[i1] - values[i0]) * alpha[:, None]


def _build(nodes, order, parent, version, first_frame, n_frames, fps, tpf, notes, path) -> Clip:
    new_index = {old: new for new, old in enumerate(order)}
    J = len(order)
    lo, hi = first_frame * tpf, (first_frame + n_frames - 1) * tpf
    frame_ticks = (first_frame + np.arange(n_frames)) * float(tpf)

    # rest: world rotation and stretch of every node from its *NODE_TM
    world_r, world_s, world_p = [], [], []
    for old in order:
        a, p = _tm(nodes[old], path)
        r, s = _polar(a)
        if np.abs(s - np.eye(3)).max() > 1e-3:
            det = np.linalg.det(a)
            notes.append(
                f"{nodes[old].name!r} has a {'mirrored' if det < 0 else 'scaled'} *NODE_TM; "
                f"it is read as a rotation, its scale applied to its children's offsets"
            )
        world_r.append(r)
        world_s.append(s)
        world_p.append(p)
    world_q = quat.from_matrix(np.asarray(world_r))

    parents = np.array([new_index[parent[old]] if parent[old] >= 0 else -1 for old in order])
    rest_rot = np.empty((J, 4))
    rest_off = np.empty((J, 3))
    for j in range(J):
        p = parents[j]
        if p < 0:
            rest_rot[j] = world_q[j]
            rest_off[j] = world_p[j]
        else:
            rest_rot[j] = quat.mul(quat.inv(world_q[p]), world_q[j])
            rest_off[j] = np.asarray(world_r[p]).T @ (world_p[j] - world_p[p])

    # the key step: every gap between written samples is a multiple of it
    gaps = [np.diff(t[0]) for n in nodes for t in (n.pos, n.rot) if t is not None and len(t[0]) > 1]
    diffs = np.concatenate(gaps) if gaps else np.array([])
    diffs = diffs[diffs > 0]
    step = float(np.gcd.reduce(np.round(diffs).astype(np.int64))) if diffs.size else float(tpf)
    step = step or float(tpf)

    rotations = np.empty((n_frames, J, 4))
    translations = np.empty((n_frames, J, 3))
    rotations[:] = rest_rot
    translations[:] = rest_off
    keyed_any = False
    scaled = []
    for j, old in enumerate(order):
        node = nodes[old]
        p = parents[j]
        if node.rot is not None:
            ticks, vals, lines, keyed = node.rot
            _check_ticks(ticks, lines, lo, hi, path, "rotation")
            keyed_any |= keyed
            d = quat.from_axis_angle(vals[:, :3], -vals[:, 3])
            if np.any(np.linalg.norm(vals[:, :3], axis=1) < 1e-9):
                k = int(np.flatnonzero(np.linalg.norm(vals[:, :3], axis=1) < 1e-9)[0])
                if abs(vals[k, 3]) > 1e-9:
                    raise FormatError(path, lines[k], "rotation sample has a zero axis")
            if version > 110:
                # The absolute start of the chain is written twice: as the first sample and
                # in *NODE_TM (both to 4 decimals). When they agree to that precision and the
                # first sample is at the first frame, anchor the deltas on the *NODE_TM, so
                # that frame 0 is the exported scene exactly (positions come from *NODE_TM).
                if ticks[0] == lo and quat.angle_between(d[0], rest_rot[j]) < _ANCHOR_RAD:
                    d[0] = rest_rot[j]
                q = quat.cumulative_mul(d)
            else:
                q = d
            rotations[:, j] = _resample(ticks, quat.unroll(q), frame_ticks, step, not keyed, True)
        if node.pos is not None:
            ticks, vals, lines, keyed = node.pos
            _check_ticks(ticks, lines, lo, hi, path, "position")
            keyed_any |= keyed
            local = vals if p < 0 else vals @ np.asarray(world_s[p]).T
            # as for rotations: anchor the absolute track on *NODE_TM when its first sample
            # is the same translation to print precision (the deltas are kept exactly)
            shift = rest_off[j] - local[0]
            if ticks[0] == lo and np.abs(shift).max() <= 1e-3 * (1.0 + np.abs(rest_off[j]).max()):
                local = local + shift
            translations[:, j] = _resample(ticks, local, frame_ticks, step, not keyed, False)
        if node.scaled:
            scaled.append(node.name)
    if keyed_any:
        notes.append("keyed controllers (linear/TCB/Bezier) are read by their key values; tangents are ignored")
    if scaled:
        notes.append(f"scale tracks are ignored ({', '.join(scaled)})")

    # Z-up to Y-up on the roots: everything below is parent-local
    roots = parents < 0
    rotations[:, roots] = quat.mul(_Z_TO_Y, rotations[:, roots])
    translations[:, roots] = quat.mul_vec(_Z_TO_Y, translations[:, roots])
    rest_rot[roots] = quat.mul(_Z_TO_Y, rest_rot[roots])
    rest_off[roots] = quat.mul_vec(_Z_TO_Y, rest_off[roots])

    has_child = np.zeros(J, bool)
    has_child[parents[parents >= 0]] = True
    channels: list[tuple[str, ...]] = []
    for j, old in enumerate(order):
        node = nodes[old]
        if parents[j] < 0 or node.pos is not None:
            channels.append(("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"))
        elif has_child[j] or node.rot is not None:
            channels.append(("Zrotation", "Xrotation", "Yrotation"))
        else:
            channels.append(())
    names = [nodes[old].name for old in order]
    skeleton = Skeleton(names, parents, rest_off, channels, rest_rotations=rest_rot)
    name = os.path.splitext(os.path.basename(os.fspath(path)))[0]
    clip = Clip(
        skeleton, rotations, translations, 1.0 / fps, name=name, source=os.fspath(path), format="ase", notes=notes
    )
    clip.unit, clip.meters_per_unit = guess_unit(clip_height(clip))
    return clip
