"""The project file (.seamproj): the bin, the sequence and the editor's settings, as JSON.

    {"format": "seam-project", "version": 1,
     "clips": [{"path": "takes/walk.bvh"}, ...],
     "sequence": {"cuts": [{"clip": 0, "in": 10, "out": 240}, ...],
                  "transitions": [{"mode": "search", "length": "auto", "searched_for": "auto",
                                   "pick": null, "shape": "linear", "foot_alternating": true,
                                   "foot_lock": true}, ...]},
     "database": "takes" or null,
     "model": "takes.seamnn" or null,
     "settings": {...}}

Paths are relative to the project file's folder (absolute where there is no relative way,
another drive). "model" is the in-betweening model (seam train-inbetween) the
transitions of mode "learned" use; a project without the key has none. "length" and
"searched_for" are frames or "auto"; "pick" is null (the best pieces averaged) or the rank
of the piece used alone. "settings" is whatever the
editor keeps (view, dials), given back as read. Saving is atomic; reading a file that is
not a project, or one with a wrong field, is one ProjectError naming the file (and the line,
for bad JSON) and the field.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from .io.atomic import atomic_open
from .io.errors import FormatError
from .sequence import MODES, Cut, Sequence, Transition
from .transition.seams import SHAPES

FORMAT = "seam-project"
VERSION = 1
SUFFIX = ".seamproj"
MAX_BYTES = 64 * 1024 * 1024  # a project is a few kB; anything this large is not one


class ProjectError(FormatError):
    """A project file that cannot be read: the file, the line (bad JSON) and what is wrong."""


@dataclass
class Project:
    clips: list[str] = field(default_factory=list)  # absolute paths, in bin order
    sequence: Sequence = field(default_factory=Sequence)
    database: str | None = None  # absolute folder
    settings: dict = field(default_factory=dict)
    model: str | None = None  # absolute path of the in-betweening model file


def _relative(path: str, folder: str) -> str:
    try:
        return Path(os.path.relpath(path, folder)).as_posix()
    except ValueError:  # another drive: no relative path
        return Path(path).as_posix()


def _absolute(path: str, folder: str) -> str:
    return os.path.normpath(os.path.join(folder, os.path.expanduser(path)))


def _frames_or_auto(v) -> int | str:
    return "auto" if v is None else int(v)


def to_dict(project: Project, folder: str) -> dict:
    """The JSON object of a project saved in `folder`."""
    seq = project.sequence
    return {
        "format": FORMAT,
        "version": VERSION,
        "clips": [{"path": _relative(p, folder)} for p in project.clips],
        "sequence": {
            "cuts": [{"clip": c.clip, "in": c.start, "out": c.end} for c in seq.cuts],
            "transitions": [
                {
                    "mode": t.mode,
                    "length": _frames_or_auto(t.length),
                    "searched_for": _frames_or_auto(t.searched),
                    "pick": t.pick,
                    "shape": t.shape,
                    "foot_alternating": t.foot_alternating,
                    "foot_lock": t.foot_lock,
                }
                for t in seq.transitions
            ],
        },
        "database": _relative(project.database, folder) if project.database else None,
        "model": _relative(project.model, folder) if project.model else None,
        "settings": project.settings,
    }


def dumps(project: Project, path) -> str:
    folder = os.path.dirname(os.path.abspath(os.fspath(path)))
    return json.dumps(to_dict(project, folder), indent=2) + "\n"


def save(project: Project, path) -> None:
    """Write the project atomically: a failed save leaves the file that was there as it was."""
    text = dumps(project, path)
    with atomic_open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)


class _Reader:
    def __init__(self, path):
        self.path = os.fspath(path)

    def fail(self, message: str, line: int | None = None):
        raise ProjectError(self.path, line, message)

    def get(self, obj: dict, key: str, kind, where: str, default=...):
        if key not in obj:
            if default is not ...:
                return default
            self.fail(f"{where} has no {key!r}")
        v = obj[key]
        if kind is int and (isinstance(v, bool) or not isinstance(v, int)):
            self.fail(f"{where}: {key!r} must be a whole number, not {json.dumps(v)}")
        if kind is not int and not isinstance(v, kind):
            names = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
            self.fail(f"{where}: {key!r} must be a {names}, not {json.dumps(v)}")
        return v

    def frames_or_auto(self, obj: dict, key: str, where: str, default=None):
        v = obj.get(key, "auto" if default is None else default)
        if v == "auto" or v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            self.fail(f'{where}: {key!r} must be a number of frames (at least 1) or "auto", not {json.dumps(v)}')
        return v


def loads(text: str, path) -> Project:
    r = _Reader(path)
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        r.fail(f"not valid JSON: {e.msg} (column {e.colno})", e.lineno)
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        r.fail(f'not a Seam project (its "format" is not "{FORMAT}")')
    version = d.get("version")
    if isinstance(version, bool) or not isinstance(version, int):
        r.fail(f"its version must be a whole number, not {json.dumps(version)}")
    if version > VERSION:
        r.fail(f"made by a newer Seam (project version {version}; this Seam reads up to {VERSION})")
    if version < 1:
        r.fail(f"unknown project version {version}")
    folder = os.path.dirname(os.path.abspath(r.path))
    clips = []
    for i, c in enumerate(r.get(d, "clips", list, "the project")):
        if not isinstance(c, dict):
            r.fail(f"clip {i + 1} must be an object with a path, not {json.dumps(c)}")
        p = r.get(c, "path", str, f"clip {i + 1}")
        if not p.strip():
            r.fail(f"clip {i + 1}: its path is empty")
        clips.append(_absolute(p, folder))
    s = r.get(d, "sequence", dict, "the project")
    cuts = []
    for i, c in enumerate(r.get(s, "cuts", list, "the sequence")):
        where = f"cut {i + 1}"
        if not isinstance(c, dict):
            r.fail(f"{where} must be an object, not {json.dumps(c)}")
        k = r.get(c, "clip", int, where)
        if not 0 <= k < len(clips):
            r.fail(f"{where}: clip {k} is not in the project's clips (0-{len(clips) - 1})")
        a, b = r.get(c, "in", int, where), r.get(c, "out", int, where)
        if a < 0 or b < a:
            r.fail(f"{where}: frames in {a}, out {b}: need 0 <= in <= out")
        cuts.append(Cut(k, a, b))
    transitions = []
    raw = r.get(s, "transitions", list, "the sequence")
    if len(raw) != max(len(cuts) - 1, 0):
        r.fail(f"the sequence has {len(cuts)} cuts and {len(raw)} transitions: it needs {max(len(cuts) - 1, 0)}")
    for i, t in enumerate(raw):
        where = f"transition {i + 1}"
        if not isinstance(t, dict):
            r.fail(f"{where} must be an object, not {json.dumps(t)}")
        mode = r.get(t, "mode", str, where)
        if mode not in MODES:
            r.fail(f"{where}: mode {json.dumps(mode)} is not one of {', '.join(MODES)}")
        shape = r.get(t, "shape", str, where, "linear")
        if shape not in SHAPES:
            r.fail(f"{where}: shape {json.dumps(shape)} is not one of {', '.join(SHAPES)}")
        pick = t.get("pick")
        if pick is not None and (isinstance(pick, bool) or not isinstance(pick, int) or pick < 0):
            r.fail(f"{where}: pick must be null or a rank from 0, not {json.dumps(pick)}")
        transitions.append(
            Transition(
                mode,
                r.frames_or_auto(t, "length", where),
                r.frames_or_auto(t, "searched_for", where),
                pick,
                shape,
                r.get(t, "foot_alternating", bool, where, True),
                r.get(t, "foot_lock", bool, where, True),
            )
        )
    db = d.get("database")
    if db is not None and (not isinstance(db, str) or not db.strip()):
        r.fail(f'"database" must be a folder or null, not {json.dumps(db)}')
    model = d.get("model")
    if model is not None and (not isinstance(model, str) or not model.strip()):
        r.fail(f'"model" must be a model file or null, not {json.dumps(model)}')
    settings = d.get("settings", {})
    if not isinstance(settings, dict):
        r.fail(f'"settings" must be an object, not {json.dumps(settings)}')
    return Project(
        clips,
        Sequence(tuple(cuts), tuple(transitions)),
        _absolute(db, folder) if db else None,
        settings,
        _absolute(model, folder) if model else None,
    )


def load(path) -> Project:
    path = os.fspath(path)
    try:
        size = os.path.getsize(path)
        if size > MAX_BYTES:
            raise ProjectError(path, None, f"{size} bytes: too large for a project file")
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise ProjectError(path, None, f"cannot read: {e.strerror or e}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ProjectError(path, None, f"not a project file (not UTF-8 text at byte {e.start})") from None
    return loads(text, path)


def autosave_path(path) -> str:
    """The autosave sidecar of a project file: .NAME.seamproj.autosave beside it."""
    path = os.path.abspath(os.fspath(path))
    return os.path.join(os.path.dirname(path), "." + os.path.basename(path) + ".autosave")
