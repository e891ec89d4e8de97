"""The `seam` command. Subcommands call core; without one, the editor opens (and only
then are the GUI modules imported)."""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from app.allocator import reuse_freed_memory
from app.cli.common import COMMANDS, _at, _bar, _fail, _length, _load_clip, _open_db, _warning_line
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
        f"  joints     {d['joints']}"
        + (
            f" ({d['joints_with_channels']} with channels, {d['end_sites']} end sites)"
            if "end_sites" in d
            else " markers"
        ),
        f"  frames     {d['frames']}",
        f"  fps        {d['fps']:g}" + (f" (frame time {d['frame_time']:.9g} s)" if d["fps"] != d["fps_exact"] else ""),
        f"  duration   {d['duration_s']:.3f} s",
        f"  unit       {d['unit']} ({d['cm_per_unit']:g} cm per unit)",
        f"  height     {d['height_units']:.2f} units = {d['height_cm']:.1f} cm",
        f"  rotations  {orders}",
    ]
    if "motion_root" in d:
        r = d["motion_root"]
        lines.append(f"  body       {r['name']} (joint {r['joint']}): {r['reason']}")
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
        prog="seam convert",
        description=COMMANDS["convert"],
        epilog=".npy: float64 array (frames, joints, 3) of world positions in the file's units, "
        "joints in file order with End Sites. .csv: one row per frame, "
        "frame,time,<joint>.x,<joint>.y,<joint>.z,...",
    )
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
                _fail(
                    f"{args.input}: a {motion.format.upper()} file has markers, not a skeleton, so no BVH: "
                    "convert it to .npy or .csv"
                )
                return 1
            io.save(motion, args.output)
        elif ext == ".npy":
            positions.save_npy(motion, args.output)
        else:
            positions.save_csv(motion, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    print(
        f"{args.input} -> {args.output}: {motion.n_frames} frames, {motion.n_joints} "
        f"{'markers' if isinstance(motion, Markers) else 'joints'}"
    )
    return 0


# --- editor -----------------------------------------------------------------------------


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


# --- codec ------------------------------------------------------------------------------


def _codec_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--codec", choices=("seam", "seed"), default="seam")
    p.add_argument(
        "--max-error-cm",
        type=float,
        default=0.01,
        metavar="E",
        help="the Seam codec's bound on the error of every joint at every frame (default 0.01)",
    )
    p.add_argument(
        "--shell-cm",
        type=float,
        default=3.0,
        metavar="D",
        help="distance of the virtual vertices the error is measured on (default 3)",
    )


def _batch_args(p: argparse.ArgumentParser) -> None:
    from core.batch import default_workers

    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help=f"files worked on at once, each in a worker process (default: the machine's cores, {default_workers()})",
    )
    g.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="work on the Dask cluster whose scheduler is at ADDRESS (e.g. tcp://host:8786; the 'dask' extra)",
    )


def _workers(args) -> int | None:
    """--workers, or the machine's cores; None (and a message) when it is not a count."""
    from core.batch import default_workers

    if args.workers is None:
        return default_workers()
    if args.workers < 1:
        _fail(f"--workers must be 1 or more, got {args.workers}")
        return None
    return args.workers


def _problem(path, error: BaseException) -> str:
    """One line for a file whose job failed."""
    from core import io
    from core.batch import WorkerDied

    if isinstance(error, io.FormatError):
        return str(error)
    if isinstance(error, WorkerDied):
        return f"{path}: {error}"
    if isinstance(error, MemoryError):
        return f"{path}: too large to work on in memory"
    return f"{path}: failed ({type(error).__name__}: {error}): a bug in Seam, not in the file; please report it"


def _size(path) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


CLIP_EXTENSIONS = (".bvh", ".ase")  # what a folder given to compress contributes


def _compress_jobs(inputs: list[str], output: str) -> tuple[list[tuple[str, str]], list[str]]:
    """(input, output path) for every file to compress, and the problems found on the way.
    A folder gives its BVH and ASE files (recursively), written under OUT by their paths
    relative to it."""
    from core import io

    named: list[tuple[str, str]] = []
    problems = []
    for path in inputs:
        if os.path.isdir(path):
            found = io.capture_files(path, CLIP_EXTENSIONS)
            if not found:
                problems.append(f"{path}: no BVH or ASE file in this folder")
            named += [(str(f), os.path.relpath(f, path)) for f in found]
        else:
            named.append((path, os.path.basename(path)))
    many = len(named) > 1 or os.path.isdir(output) or any(os.path.isdir(p) for p in inputs)
    jobs: list[tuple[str, str]] = []
    taken: dict[str, str] = {}  # output -> the input written there
    for path, rel in named:
        out = os.path.join(output, os.path.splitext(rel)[0] + ".seamz") if many else output
        if out in taken:
            problems.append(f"{path}: {taken[out]} is written to {out} too; compress them into separate folders")
            continue
        taken[out] = path
        jobs.append((path, out))
    return jobs, problems


def cmd_compress(argv) -> int:
    import time

    from core import batch, codec, io

    p = argparse.ArgumentParser(prog="seam compress", description=COMMANDS["compress"])
    p.add_argument("inputs", nargs="+", metavar="IN", help="capture files, or folders (their BVH and ASE files)")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="a .seamz file for one input, a folder for several"
    )
    _codec_args(p)
    _batch_args(p)
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    args = p.parse_args(argv)
    workers = _workers(args)
    if workers is None:
        return 2
    jobs, problems = _compress_jobs(args.inputs, args.output)
    for line in problems:
        _fail(line)
    if not jobs:
        return 1
    n = len(jobs)
    workers = min(workers, n)
    settings = (args.codec, args.max_error_cm, args.shell_cm)
    bar = _bar(n, "file", args.progress)
    done = failed = 0

    def job(i: int) -> tuple:
        path = jobs[i][0]
        return (io.read_bytes(path), path, *settings)

    def within(i: int, fraction: float) -> None:  # a long file, compressed in this process
        _at(bar, done + fraction, os.path.basename(jobs[i][0]))

    # in parallel, the largest files first: no worker is left with a long one at the end
    order = sorted(range(n), key=lambda i: -_size(jobs[i][0])) if workers > 1 or args.dask else None
    t0 = time.perf_counter()
    try:
        for o in batch.run(codec.compress_file, job, n, workers, args.dask, reuse_freed_memory, within, order):
            path, out = jobs[o.index]
            done += 1
            _at(bar, done, os.path.basename(path))
            if o.error is not None:  # not o.ok
                bar.write(f"seam: {_problem(path, o.error)}", file=sys.stderr)
                failed += 1
                continue
            data, size = o.value
            try:
                if os.path.dirname(out):
                    os.makedirs(os.path.dirname(out), exist_ok=True)
                codec.container.save(out, data)
            except OSError as e:
                bar.write(f"seam: {out}: cannot write: {e.strerror or e}", file=sys.stderr)
                failed += 1
                continue
            if bar.disable:
                print(
                    f"{path} -> {out}: {len(data)} bytes, {size.ratio:.2f}:1, "
                    f"{size.bits_per_joint_sample:.2f} bits per joint-sample"
                )
    except batch.NoCluster as e:
        bar.close()
        _fail(str(e))
        return 2
    bar.close()
    if n > 1:
        dt = time.perf_counter() - t0
        print(
            f"{n - failed} of {n} files compressed in {dt:.2f} s by {batch.how(workers, args.dask)}"
            + (f"; {failed} failed" if failed else "")
        )
    return 1 if failed or problems else 0


def cmd_decompress(argv) -> int:
    from core import io
    from core.codec import container

    p = argparse.ArgumentParser(prog="seam decompress", description=COMMANDS["decompress"])
    p.add_argument("input", metavar="IN.seamz")
    p.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    p.add_argument("--ik", action="store_true", help="repair foot slide: feet back to where they were planted")
    p.add_argument(
        "--ik-targets",
        choices=("stored", "spline"),
        default="stored",
        help="stored: the planted positions in the file (default); spline: the thesis' "
        "cubic spline through the feet at the kept frames",
    )
    args = p.parse_args(argv)
    if not args.output.lower().endswith(".bvh"):
        _fail(f"{args.output}: OUT must end in .bvh")
        return 2
    try:
        packed = container.load(args.input)
        clip = packed.clip()
    except io.FormatError as e:
        _fail(str(e))
        return 1
    if args.ik:
        from core import ik
        from core.codec import seed

        kept = seed.kept_frames(clip.n_frames) if packed.codec == "seed" else None
        clip, reached = ik.repair(clip, packed.plants, kept, args.ik_targets)
        if reached:
            print(
                f"IK: {len(reached)} joints locked, {100 * np.mean(list(reached.values())):.1f}% "
                f"of their contact frames within 0.1 mm"
            )
    try:
        io.save(clip, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    print(f"{args.input} -> {args.output}: {clip.n_frames} frames, {clip.n_joints} joints")
    return 0


def cmd_codec_stats(argv) -> int:
    from core import io
    from core.clip import Markers
    from core.codec.stats import STAT_COLUMNS, format_table, measure

    p = argparse.ArgumentParser(prog="seam codec-stats", description=COMMANDS["codec-stats"])
    p.add_argument("files", nargs="+", metavar="FILE")
    _codec_args(p)
    p.add_argument("--runs", type=int, default=3, help="runs for the speed figures (medians)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows, status = [], 0
    for path in args.files:
        try:
            clip = io.load(path)
        except io.FormatError as e:
            _fail(str(e))
            status = 1
            continue
        if isinstance(clip, Markers):  # as seam compress refuses them
            _fail(f"{path}: a {clip.format.upper()} file has markers, no skeleton to compress")
            status = 1
            continue
        try:
            rows.append(measure(clip, args.codec, args.max_error_cm, args.shell_cm, runs=args.runs))
        except io.FormatError as e:
            _fail(str(e))
            status = 1
    if args.json:
        print(json.dumps(rows, indent=2))
    elif rows:
        print(format_table(rows, STAT_COLUMNS))
    return status


def cmd_footslide(argv) -> int:
    from core import contact, io
    from core.clip import Markers
    from core.footslide import foot_slide

    p = argparse.ArgumentParser(prog="seam footslide", description=COMMANDS["footslide"])
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true")
    p.add_argument("--worst", type=int, default=3, help="how many of the worst contacts to list")
    args = p.parse_args(argv)
    rows, status = [], 0
    for path in args.files:
        try:
            clip = io.load(path)
        except io.FormatError as e:
            _fail(str(e))
            status = 1
            continue
        if isinstance(clip, Markers):
            _fail(f"{path}: markers have no feet to find (a {clip.format.upper()} file)")
            status = 1
            continue
        c = contact.detect(clip)
        rep = foot_slide(clip, c)
        row = {
            "file": path,
            **rep.summary(),
            "worst_contacts": [
                {"joint": w.name, "start": w.start, "stop": w.stop, "cm": w.travel_cm} for w in rep.worst(args.worst)
            ],
        }
        rows.append(row)
        if not args.json:
            print(
                f"{path}: {row['contacts']} contacts over {row['contact_frames']} contact-frames, "
                f"{row['total_cm']:.2f} cm slid, {row['cm_per_contact_frame']:.4f} cm per contact-frame, "
                f"skating {row['skating_cm_s']:.3f} cm/s"
            )
            for w in row["worst_contacts"]:
                print(f"  {w['joint']:<24} frames {w['start']}-{w['stop'] - 1}: {w['cm']:.2f} cm")
    if args.json:
        print(json.dumps(rows, indent=2))
    return status


# --- transitions --------------------------------------------------------------------------


def _db_args(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument(
        "--db", metavar="DIR", required=required, help="folder of capture files the transition pieces come from"
    )
    p.add_argument("--cache", metavar="DIR", help="where the database cache goes (default: $XDG_CACHE_HOME/seam/db)")
    p.add_argument("--no-mirror", action="store_true", help="do not add the mirror image of each clip")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")


def cmd_index(argv) -> int:
    import time

    p = argparse.ArgumentParser(prog="seam index", description=COMMANDS["index"])
    p.add_argument("folder", metavar="DIR")
    p.add_argument("--cache", metavar="DIR", help="where the cache goes (default: $XDG_CACHE_HOME/seam/db)")
    p.add_argument("--no-mirror", action="store_true", help="do not add the mirror image of each clip")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    _batch_args(p)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    args.db = args.folder
    args.workers_n = _workers(args)
    if args.workers_n is None:
        return 2
    t0 = time.perf_counter()
    db, problem = _open_db(args)
    if db is None:
        _fail(problem)
        return 1
    dt = time.perf_counter() - t0
    from core.transition.database import default_cache_dir

    groups = [
        {
            "joints": g.skeleton.n_joints,
            "root": g.skeleton.names[0],
            "clips": g.n_clips,
            "mirrored": g.symmetry is not None,
            "frames": g.n_frames,
            "fps": g.fps,
        }
        for g in db.groups.values()
    ]
    report = {
        "folder": args.folder,
        "files": db.n_files,
        "from_cache": db.from_cache,
        "frames": db.n_frames,
        "seconds": round(dt, 3),
        "cache": str(args.cache or default_cache_dir()),
        "groups": groups,
        "notes": db.notes,
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(
            f"{args.folder}: {db.n_files} files ({db.from_cache} from the cache), {db.n_frames} frames "
            f"in {len(groups)} skeleton group(s), {dt:.2f} s; cache {report['cache']}"
        )
        for g in groups:
            print(
                f"  {g['joints']:>3} joints ({g['root']}...): {g['clips']} clips"
                f"{' with mirrors' if g['mirrored'] else ''}, {g['frames']} frames at {g['fps']:g} fps"
            )
        for n in db.notes:
            print(f"  note: {n}")
    return 0


def _report(join, args, a, b, warnings=()) -> dict:
    from core.transition.distance import cm

    j = join
    out = {
        "a": args.a,
        "b": args.b,
        "a_out": args.a_out_frame,
        "b_in": args.b_in_frame,
        "mode": j.mode,
        "asked_mode": args.mode,
        "transition": {"first": j.first, "frames": j.length, "seconds": j.length / a.fps},
        "output_frames": j.clip.n_frames,
        "b_move": {
            "yaw_deg": float(np.degrees(float(j.b_move.theta))),
            "x_cm": float(j.b_move.x),
            "z_cm": float(j.b_move.z),
        },
        "notes": j.notes,
        "warnings": [w.as_json() for w in warnings],
    }
    if j.pieces:
        out["chosen"] = j.pieces[0].describe()
        out["alternatives"] = [p.describe() for p in j.pieces[1:]]
        out["averaged"] = min(len(j.pieces), args.average)
        out["seam_cm"] = [float(cm(j.pieces[0].cost_a)), float(cm(j.pieces[0].cost_b))]
    return out


def cmd_transition(argv) -> int:
    from core import io
    from core.resample import resample
    from core.transition import graph, join
    from core.transition.blend import SHAPES, Seams

    p = argparse.ArgumentParser(
        prog="seam transition",
        description=COMMANDS["transition"],
        epilog="OUT is A's frames up to the out-point, the transition, then B's "
        "frames from the in-point, B turned and slid onto A's path, on "
        "A's skeleton and frame rate.",
    )
    p.add_argument("a", metavar="A")
    p.add_argument("b", metavar="B")
    p.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    p.add_argument("--a-out", type=int, default=None, metavar="F", help="A's last frame kept (default: its last)")
    p.add_argument("--b-in", type=int, default=0, metavar="F", help="B's first frame kept (default 0)")
    p.add_argument(
        "--length",
        default="auto",
        metavar="L|auto",
        help="frames of the transition, or auto: from the best piece found (default)",
    )
    p.add_argument(
        "--mode", choices=("direct", "search", "graph"), default=None, help="default: search with --db, direct without"
    )
    p.add_argument("--top-k", type=int, default=join.TOP_K, metavar="K", help="pieces looked at (default %(default)s)")
    p.add_argument(
        "--average",
        type=int,
        default=join.AVERAGE,
        metavar="N",
        help="how many of the best pieces are averaged (default %(default)s; 1: the best alone)",
    )
    p.add_argument(
        "--seam",
        choices=SHAPES,
        default=Seams().shape,
        help="how the offsets left at the A-C and C-B seams are spread over the piece: linear "
        "(default, over all of it), smooth, crossfade (over seam lengths chosen from the "
        "seam distances, or --seam-frames), inertialize (Bollo 2016)",
    )
    p.add_argument(
        "--seam-frames",
        type=int,
        nargs=2,
        metavar=("NA", "NB"),
        help="the crossfade's seam lengths at A and at B, in frames",
    )
    p.add_argument("--no-alternate", action="store_true", help="blend both legs at once")
    p.add_argument("--no-lock", action="store_true", help="no foot locking (IK) after blending")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _db_args(p, required=False)
    args = p.parse_args(argv)
    if not args.output.lower().endswith(".bvh"):
        _fail(f"{args.output}: OUT must end in .bvh")
        return 2
    for path in (args.a, args.b):
        if os.path.abspath(args.output) == os.path.abspath(path):
            _fail(f"{args.output}: refusing to write over an input")
            return 2
    length, problem = _length(args.length)
    if problem:
        _fail(problem)
        return 2
    args.mode = args.mode or ("search" if args.db else "direct")  # the rule of seam sequence
    if args.mode != "direct" and not args.db:
        _fail(f"--mode {args.mode} needs --db DIR (the clips transition pieces come from); --mode direct needs none")
        return 2
    try:
        a = _load_clip(args.a, "A")
        b = _load_clip(args.b, "B")
    except io.FormatError as e:
        _fail(str(e))
        return 1
    a_out = a.n_frames - 1 if args.a_out is None else args.a_out
    if not 0 <= a_out < a.n_frames:
        _fail(f"{args.a}: --a-out {a_out} is outside the clip (frames 0-{a.n_frames - 1})")
        return 2
    if not 0 <= args.b_in < b.n_frames:
        _fail(f"{args.b}: --b-in {args.b_in} is outside the clip (frames 0-{b.n_frames - 1})")
        return 2
    if a.skeleton.n_joints != b.skeleton.n_joints or not np.array_equal(a.skeleton.parents, b.skeleton.parents):
        _fail(
            f"{args.b}: its skeleton ({b.n_joints} joints) is not A's ({a.n_joints} joints, "
            f"{args.a}): a transition joins clips of one skeleton"
        )
        return 2
    args.a_out_frame, args.b_in_frame = a_out, args.b_in
    b_in = args.b_in
    notes = []
    if abs(b.fps - a.fps) > 1e-3 * a.fps:
        notes.append(f"B resampled from {b.display_fps:g} to A's {a.display_fps:g} fps")
        b_in = int(round(b_in * a.fps / b.fps))
        b = resample(b, a.fps)
        b_in = min(b_in, b.n_frames - 1)
    db = None
    if args.db:
        db, problem = _open_db(args)
        if db is None:
            _fail(problem)
            return 1
    seams = Seams(
        shape=args.seam,
        foot_alternating=not args.no_alternate,
        foot_lock=not args.no_lock,
        frames=tuple(args.seam_frames) if args.seam_frames else (None, None),
    )
    if args.mode == "direct":
        j = join.direct(a, a_out, b, b_in, length, seams, group=db.group_for(a.skeleton) if db is not None else None)
    elif args.mode == "search":
        assert db is not None  # --mode search and graph without --db returned above
        j = join.searched(a, a_out, b, b_in, db, length, seams, top_k=args.top_k, average_k=args.average)
    else:
        assert db is not None
        j = graph.joined(a, a_out, b, b_in, db, length, seams, top_k=args.top_k, average_k=args.average)
    j.notes = notes + j.notes
    try:
        io.save(j.clip, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    from core.transition import warnings

    found = warnings.check(j.clip, j.first, j.length, a, a_out, b, b_in)
    rep = _report(j, args, a, b, found)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(
            f"{args.a}[0..{a_out}] + {j.length} frames ({j.mode}) + {args.b}[{args.b_in}..] -> "
            f"{args.output}: {j.clip.n_frames} frames"
        )
        if j.pieces:
            c = rep["chosen"]
            print(
                f"  piece: {c['clip']} frames {c['start']}-{c['end']}, seams {c['distance_a_cm']:.1f} / "
                f"{c['distance_b_cm']:.1f} cm; {len(j.pieces) - 1} alternatives, {rep['averaged']} averaged"
            )
        for n in j.notes:
            print(f"  note: {n}")
        for w in found:
            print(f"  {_warning_line(w)}")
    return 0


def cmd_inbetween(argv) -> int:
    from core import io
    from core.transition import inbetween

    p = argparse.ArgumentParser(
        prog="seam inbetween",
        description=COMMANDS["inbetween"],
        epilog="IN_DIR/windows.json: {fps, context, lengths, windows: [{name, n, "
        "frames, transition: [first, last], target}]}; each IN_DIR/<name>.bvh "
        "is written to OUT_DIR with its placeholder rows filled.",
    )
    p.add_argument("input", metavar="IN_DIR")
    p.add_argument("-o", "--output", required=True, metavar="OUT_DIR")
    p.add_argument("--mode", choices=("direct", "search", "graph"), default="search")
    p.add_argument("--json", action="store_true", help="print the report as JSON: each window's mode and warnings")
    _db_args(p, required=True)
    args = p.parse_args(argv)
    if os.path.abspath(args.output) == os.path.abspath(args.input):
        _fail(f"{args.output}: refusing to write over the input folder")
        return 2
    try:
        spec = inbetween.read_spec(args.input)
        windows = inbetween.load_windows(args.input, spec)
    except inbetween.SpecError as e:
        _fail(str(e))
        return 2
    except io.FormatError as e:
        _fail(str(e))
        return 1
    db, problem = _open_db(args)
    if db is None:
        _fail(problem)
        return 1
    bar = _bar(len(windows), "window", args.progress)
    outputs = []
    modes: dict = {}
    report = []
    for done, (w, data, clip) in enumerate(windows):
        _at(bar, done, w.name)
        rot, tr, j = inbetween.fill(clip, w, db, args.mode)
        modes[j.mode] = modes.get(j.mode, 0) + 1
        outputs.append((w.name, inbetween.rewrite(data, clip, w.first, w.last, rot, tr)))
        report.append((w, j, inbetween.warnings_of(clip, w, j)))
    _at(bar, len(windows))
    bar.close()
    try:
        for name, data in outputs:
            inbetween.write(args.output, name, data)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    if args.json:
        rows = [
            {"name": w.name, "mode": j.mode, "notes": j.notes, "warnings": [x.as_json() for x in found]}
            for w, j, found in report
        ]
        print(json.dumps({"output": args.output, "windows": rows}, indent=2))
        return 0
    used = ", ".join(f"{m} {n}" for m, n in modes.items())
    print(f"{len(outputs)} windows filled ({used}) -> {args.output}")
    for w, _, found in report:
        for x in found:
            print(f"  {w.name}: {_warning_line(x)}")
    return 0


HANDLERS = {
    "info": cmd_info,
    "convert": cmd_convert,
    "compress": cmd_compress,
    "decompress": cmd_decompress,
    "codec-stats": cmd_codec_stats,
    "footslide": cmd_footslide,
    "index": cmd_index,
    "match": lambda argv: _match_command(argv),
    "transition": cmd_transition,
    "inbetween": cmd_inbetween,
    "sequence": lambda argv: _sequence_command("cmd_sequence", argv),
    "render-sequence": lambda argv: _sequence_command("cmd_render_sequence", argv),
}


def _match_command(argv) -> int:
    from app.cli import match

    return match.cmd_match(argv)


def _sequence_command(name: str, argv) -> int:
    from app.cli import sequence

    return getattr(sequence, name)(argv)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    reuse_freed_memory()
    if argv and argv[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    if argv and argv[0] in HANDLERS:
        try:
            return HANDLERS[argv[0]](argv[1:])
        except BrokenPipeError:  # `seam info ... | head`: the reader left; no traceback
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
    if argv and not argv[0].startswith("-") and not os.path.exists(argv[0]) and os.path.splitext(argv[0])[1] == "":
        _fail(f"unknown command {argv[0]!r}\n\n{_usage()}")
        return 2
    return cmd_editor(argv)
