"""Saving without ever leaving a half-written file where a person's file was."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager

# the process's umask, read once at import (setting it is the only way to read it, and
# doing that later could race with a worker thread creating a file)
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextmanager
def atomic_open(path, mode: str = "w", **kwargs):
    """Write to a temporary file in the target's folder; rename it into place only on success."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            # mkstemp makes the file private (0600): give it the mode the file it replaces
            # had, or a new file's usual mode (0666 less the umask)
            try:
                keep = os.stat(path).st_mode & 0o7777
            except FileNotFoundError:
                keep = 0o666 & ~_UMASK
            os.fchmod(f.fileno(), keep)
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_bytes(path, data: bytes) -> None:
    with atomic_open(path, "wb") as f:
        f.write(data)
