"""File formats: load() picks the reader from the content; save() writes by extension."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

from ..clip import Clip, Markers
from . import ase, bvh, c3d, trc
from .errors import FormatError

__all__ = ["FormatError", "capture_files", "load", "loads", "save", "sniff"]

READERS: dict[str, Callable[..., Clip | Markers]] = {
    "bvh": bvh.parse,
    "ase": ase.parse,
    "trc": trc.parse,
    "c3d": c3d.parse,
}
EXTENSIONS = {".bvh": "bvh", ".ase": "ase", ".trc": "trc", ".c3d": "c3d"}


def sniff(data: bytes, path=None) -> str | None:
    """'bvh', 'ase', 'trc' or 'c3d' from the first bytes, else from the extension, else None."""
    if c3d.is_c3d(data):
        return "c3d"
    head = data[:4096]
    if head[:2] in (b"\xff\xfe", b"\xfe\xff") or (len(head) > 3 and head[1] == 0 and head[3] == 0):
        head = ase.decode(head[: len(head) // 2 * 2]).encode("latin-1", "replace")
    start = head.lstrip(b"\xef\xbb\xbf").lstrip()
    if start[:9].upper() == b"HIERARCHY":
        return "bvh"
    if start[:19].upper() == b"*3DSMAX_ASCIIEXPORT":
        return "ase"
    if start.startswith(b"PathFileType"):
        return "trc"
    if path is not None:
        return EXTENSIONS.get(os.path.splitext(os.fspath(path))[1].lower())
    return None


def loads(data: bytes, path="<bytes>") -> Clip | Markers:
    kind = sniff(data, path)
    if kind is None:
        if not data.strip():
            raise FormatError(path, 1, "file is empty")
        raise FormatError(
            path,
            1,
            "not a BVH, ASE, TRC or C3D file: expected HIERARCHY, *3DSMAX_ASCIIEXPORT or PathFileType at the "
            "start, or a C3D header",
        )
    # The readers say what is wrong with a file as a FormatError themselves; anything else
    # they raise is a bug of theirs and goes up as it is (the editor reports it), not
    # dressed as the file's fault. Only running out of memory is the file's size.
    try:
        return READERS[kind](data, path)
    except MemoryError:
        raise FormatError(path, None, f"this {kind.upper()} file is too large to read into memory") from None


def read_bytes(path) -> bytes:
    """A file's bytes; a file that cannot be opened is a FormatError naming it."""
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as e:
        raise FormatError(path, None, f"cannot open: {e.strerror or e}") from e


def load(path) -> Clip | Markers:
    """Read a capture file, choosing the reader from its content."""
    return loads(read_bytes(path), path)


def capture_files(folder, extensions: Iterable[str] = tuple(EXTENSIONS)) -> list[Path]:
    """The files under a folder (recursively) whose extension is one of `extensions`
    (any case), in a stable order."""
    want = {e.lower() for e in extensions}
    return sorted(p for p in Path(folder).rglob("*") if p.is_file() and p.suffix.lower() in want)


def save(clip: Clip, path) -> None:
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext == ".bvh":
        bvh.write(clip, path)
    else:
        raise ValueError(f"cannot save a clip as {ext or 'a file without extension'}: use .bvh")
