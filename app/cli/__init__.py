"""The `seam` command: main() and the table of commands. Each group of commands is a module
of this package (info, codec, footslide, database, match, transition, sequence, learn; editor:
without a command, the editor opens), imported only when one of its commands runs; the
modules import core, and the editor its GUI stack, inside their commands, so that a
command loads only what it needs (`seam info` never loads the editor's)."""

from __future__ import annotations

import importlib
import os
import sys
from collections.abc import Callable

from app.allocator import reuse_freed_memory
from app.cli.common import COMMANDS, _fail
from app.cli.common import frame_range as frame_range  # app.cli.frame_range, as before

USAGE = """usage: seam [FILES...] [--project P.seamproj] [--screenshot OUT.png [--frame N] [--size WxH]]
       seam COMMAND [ARGS...]

Seam: an editor for motion-capture dance clips (BVH, ASE, TRC, C3D).

Without a command, the editor opens on FILES (or on built-in demo clips). --screenshot
renders one frame of it into a PNG and quits; a --frame outside A's clip is refused (exit
status 2), as is a PNG in a folder that does not exist. Without a display (no DISPLAY),
the editor says so in one line (exit status 1): run it under xvfb-run -a.

commands:
{commands}

Run 'seam COMMAND --help' for the options of a command."""


def _usage() -> str:
    width = max(len(c) for c in COMMANDS)
    return USAGE.format(commands="\n".join(f"  {c:<{width}}  {h}" for c, h in COMMANDS.items()))


# command -> (its module in app/cli, its function)
HANDLERS = {
    "info": ("info", "cmd_info"),
    "convert": ("info", "cmd_convert"),
    "compress": ("codec", "cmd_compress"),
    "decompress": ("codec", "cmd_decompress"),
    "codec-stats": ("codec", "cmd_codec_stats"),
    "footslide": ("footslide", "cmd_footslide"),
    "index": ("database", "cmd_index"),
    "match": ("match", "cmd_match"),
    "transition": ("transition", "cmd_transition"),
    "inbetween": ("transition", "cmd_inbetween"),
    "sequence": ("sequence", "cmd_sequence"),
    "render-sequence": ("sequence", "cmd_render_sequence"),
    "train-inbetween": ("learn", "cmd_train_inbetween"),
    "retarget": ("retarget", "cmd_retarget"),
}


def _handler(module: str, name: str) -> Callable[[list[str]], int]:
    """A command's function, its module imported now (lazily: see the module's note)."""
    return getattr(importlib.import_module(f"app.cli.{module}"), name)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    reuse_freed_memory()
    if argv and argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    if argv and argv[0] in HANDLERS:
        try:
            return _handler(*HANDLERS[argv[0]])(argv[1:])
        except BrokenPipeError:  # `seam info ... | head`: the reader left; no traceback
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
    if argv and not argv[0].startswith("-") and not os.path.exists(argv[0]) and os.path.splitext(argv[0])[1] == "":
        _fail(f"unknown command {argv[0]!r}\n\n{_usage()}")
        return 2
    return _handler("editor", "cmd_editor")(argv)
