"""The `seam` command. Subcommands call core; without one, the editor opens (and only
then are the GUI modules imported)."""
from __future__ import annotations

import argparse
import json
import os
import sys

from core.allocator import reuse_freed_memory

COMMANDS = {
    "info": "describe capture files (format, joints, frames, fps, unit, height, rotation orders)",
    "convert": "convert a clip: BVH/ASE -> .bvh, or world joint positions -> .npy / .csv",
}

USAGE = """usage: seam [FILES...] [--screenshot OUT.png [--frame N] [--size WxH]]
       seam COMMAND [ARGS...]

Seam: an editor for motion-capture dance clips (BVH, ASE, TRC).

Without a command, the editor opens on FILES (or on built-in demo clips).

commands:
{commands}

Run 'seam COMMAND --help' for the options of a command."""


def _usage() -> str:
    width = max(len(c) for c in COMMANDS)
    return USAGE.format(commands="\n".join(f"  {c:<{width}}  {h}" for c, h in COMMANDS.items()))


def _fail(message: str) -> None:
    print(f"seam: {message}", file=sys.stderr)


# --- info -------------------------------------------------------------------------------

def _info_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="seam info", description=COMMANDS["info"])
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true", help="one JSON object per file, in a list")
    return p


def _fmt_info(d: dict) -> str:
    orders = ", ".join(f"{o} x{n}" for o, n in sorted(d["rotation_orders"].items())) or "-"
    lines = [
        f"{d['file']}",
        f"  format     {d['format']}",
        f"  joints     {d['joints']}" + (f" ({d['joints_with_channels']} with channels, "
                                          f"{d['end_sites']} end sites)" if "end_sites" in d else " markers"),
        f"  frames     {d['frames']}",
        f"  fps        {d['fps']:g}" + (f" (frame time {d['frame_time']:.9g} s)" if d['fps'] != d['fps_exact'] else ""),
        f"  duration   {d['duration_s']:.3f} s",
        f"  unit       {d['unit']} ({d['cm_per_unit']:g} cm per unit)",
        f"  height     {d['height_units']:.2f} units = {d['height_cm']:.1f} cm",
        f"  rotations  {orders}",
    ]
    lines += [f"  note       {n}" for n in d["notes"]]
    return "\n".join(lines)


def cmd_info(argv) -> int:
    from core import io
    from core.info import describe
    args = _info_parser().parse_args(argv)
    out, status = [], 0
    for path in args.files:
        try:
            d = describe(io.load(path))
        except io.FormatError as e:
            _fail(str(e))
            status = 1
            continue
        out.append(d)
        if not args.json:
            print(_fmt_info(d))
    if args.json:
        print(json.dumps(out, indent=2))
    return status


# --- convert ----------------------------------------------------------------------------

def _convert_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seam convert", description=COMMANDS["convert"],
        epilog=".npy: float64 array (frames, joints, 3) of world positions in the file's units, "
               "joints in file order with End Sites. .csv: one row per frame, "
               "frame,time,<joint>.x,<joint>.y,<joint>.z,...")
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT", help="ends in .bvh, .npy or .csv")
    return p


def cmd_convert(argv) -> int:
    from core import io
    from core.clip import Markers
    from core.io import positions
    args = _convert_parser().parse_args(argv)
    ext = os.path.splitext(args.output)[1].lower()
    if ext not in (".bvh", ".npy", ".csv"):
        _fail(f"{args.output}: OUT must end in .bvh, .npy or .csv")
        return 2
    if os.path.abspath(args.output) == os.path.abspath(args.input):
        _fail(f"{args.output}: refusing to write over the input")
        return 2
    try:
        motion = io.load(args.input)
    except io.FormatError as e:
        _fail(str(e))
        return 1
    try:
        if ext == ".bvh":
            if isinstance(motion, Markers):
                _fail(f"{args.input}: a TRC file has markers, not a skeleton: convert it to .npy or .csv")
                return 1
            io.save(motion, args.output)
        elif ext == ".npy":
            positions.save_npy(motion, args.output)
        else:
            positions.save_csv(motion, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    print(f"{args.input} -> {args.output}: {motion.n_frames} frames, {motion.n_joints} "
          f"{'markers' if isinstance(motion, Markers) else 'joints'}")
    return 0


# --- editor -----------------------------------------------------------------------------

def _editor_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="seam", usage=argparse.SUPPRESS, add_help=False)
    p.add_argument("files", nargs="*")
    p.add_argument("--screenshot", metavar="OUT.png")
    p.add_argument("--frame", type=int, default=0)
    p.add_argument("--size", default="1280x720")
    return p


def cmd_editor(argv) -> int:
    args = _editor_parser().parse_args(argv)
    try:
        w, h = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        _fail(f"--size must be WIDTHxHEIGHT, got {args.size!r}")
        return 2
    from app import main as editor  # the GUI stack is imported only here
    return editor.run(args.files, screenshot=args.screenshot, frame=args.frame, size=(w, h))


HANDLERS = {"info": cmd_info, "convert": cmd_convert}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    reuse_freed_memory()
    if argv and argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    if argv and argv[0] in HANDLERS:
        return HANDLERS[argv[0]](argv[1:])
    if argv and not argv[0].startswith("-") and not os.path.exists(argv[0]) and \
            os.path.splitext(argv[0])[1] == "":
        _fail(f"unknown command {argv[0]!r}\n\n{_usage()}")
        return 2
    return cmd_editor(argv)


if __name__ == "__main__":
    sys.exit(main())
