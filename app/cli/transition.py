"""`seam transition` (join two clips with a transition) and `seam inbetween` (fill the
transition frames of in-betweening windows): core.transition."""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from app.cli.common import (
    COMMANDS,
    _at,
    _bar,
    _fail,
    _length,
    _load_clip,
    _mode_needs,
    _open_db,
    _open_model,
    _warning_line,
    default_mode,
    mode_help,
)


def _db_args(p: argparse.ArgumentParser, required: bool) -> None:
    p.add_argument(
        "--db", metavar="DIR", required=required, help="folder of capture files the transition pieces come from"
    )
    p.add_argument("--cache", metavar="DIR", help="where the database cache goes (default: $XDG_CACHE_HOME/seam/db)")
    p.add_argument("--no-mirror", action="store_true", help="do not add the mirror image of each clip")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")


def _model_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model",
        metavar="MODEL",
        help="an in-betweening model (seam train-inbetween) for --mode learned: the frames a model trained on "
        "your own clips makes",
    )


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
    from core.transition import join, make
    from core.transition.seams import SHAPES, Seams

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
        "--mode",
        choices=make.MODES,
        default=None,
        help=mode_help(),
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
    _model_args(p)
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
    args.mode = args.mode or default_mode(args.db, args.model)  # as seam sequence
    need = _mode_needs(args.mode, args.db, args.model)
    if need:
        _fail(f"{need}; --mode direct needs none")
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
    model = None
    if args.model:
        model, problem = _open_model(args.model)
        if model is None:
            _fail(problem)
            return 1
    seams = Seams(
        shape=args.seam,
        foot_alternating=not args.no_alternate,
        foot_lock=not args.no_lock,
        frames=tuple(args.seam_frames) if args.seam_frames else (None, None),
    )
    # the transition as a sequence makes it (core.transition.make): the same pieces, the same
    # fall back to direct where they pop, the same warnings
    j, found = make.transition(
        a, a_out, b, b_in, args.mode, length, seams, db, average_k=args.average, top_k=args.top_k, model=model
    )
    j.notes = notes + j.notes
    try:
        io.save(j.clip, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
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
    p.add_argument("--mode", choices=inbetween.MODES, default=None, help=mode_help())
    p.add_argument("--json", action="store_true", help="print the report as JSON: each window's mode and warnings")
    _db_args(p, required=False)
    _model_args(p)
    args = p.parse_args(argv)
    args.mode = args.mode or ("learned" if args.model else "search")
    need = _mode_needs(args.mode, args.db, args.model)
    if need:
        _fail(need)
        return 2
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
    db = model = None
    if args.db:
        db, problem = _open_db(args)
        if db is None:
            _fail(problem)
            return 1
    if args.model:
        model, problem = _open_model(args.model)
        if model is None:
            _fail(problem)
            return 1
    bar = _bar(len(windows), "window", args.progress)
    outputs = []
    modes: dict = {}
    report = []
    for done, (w, data, clip) in enumerate(windows):
        _at(bar, done, w.name)
        rot, tr, j = inbetween.fill(clip, w, db, args.mode, model=model)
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
