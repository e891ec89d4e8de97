"""`seam [FILES...]`: the editor's options; the GUI stack (app.main) is imported only when
it opens."""

from __future__ import annotations

import argparse

from app.cli.common import _fail


def _editor_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="seam", usage=argparse.SUPPRESS, add_help=False)
    p.add_argument("files", nargs="*")
    p.add_argument("--screenshot", metavar="OUT.png")
    p.add_argument("--frame", type=int, default=0)
    p.add_argument("--size", default="1280x720")
    p.add_argument("--project", metavar="P.seamproj")
    return p


def cmd_editor(argv) -> int:
    args = _editor_parser().parse_args(argv)
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        _fail(f"--size must be WIDTHxHEIGHT, got {args.size!r}")
        return 2
    from app import main as editor  # the GUI stack is imported only here

    return editor.run(args.files, screenshot=args.screenshot, frame=args.frame, size=(w, h), project=args.project)
