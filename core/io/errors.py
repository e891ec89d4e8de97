"""The one error every reader raises for input it cannot read."""

from __future__ import annotations

import os


class FormatError(Exception):
    """A file could not be read: names the file, the line (1-based) and what was expected."""

    def __init__(self, path, line: int | None, message: str):
        self.path = os.fspath(path) if path is not None else "<data>"
        self.line = line
        self.message = message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.path}:{self.line}" if self.line is not None else self.path
        return f"{where}: {self.message}"

    def __reduce__(self):
        return (type(self), (self.path, self.line, self.message))
