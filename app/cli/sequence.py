"""`seam sequence` (build a sequence from the command line) and `seam render-sequence`
(render a saved project): core.sequence and core.project, no GUI."""

from __future__ import annotations

import argparse
import json
import os

from app.cli.common import (
    COMMANDS,
    _at,
    _bar,
    _fail,
    _length,
    _mode_needs,
    _open_db,
    _open_model,
    _warning_line,
    default_mode,
    frame_range,
    mode_help,
)


def parse_piece(text: str) -> tuple[str, int | None, int | None]:
    """FILE@IN:OUT, FILE@IN:, FILE@:OUT or FILE (the whole clip): the file and its frames."""
    path, at, frames = text.rpartition("@")
    if not at or os.path.exists(text):
        return text, None, None
    a, b = frame_range(frames, repr(text), "FILE@IN:OUT")
    return path, a, b


def _read_clips(paths: list[str], where: str):
    """The clips of `paths` (None for none); a message naming the first that cannot be read."""
    from core import io
    from core.clip import Markers

    clips = []
    for i, p in enumerate(paths):
        try:
            c = io.load(p)
        except io.FormatError as e:
            return None, f"{where}clip {i + 1}: {e}"
        except OSError as e:
            return None, f"{where}clip {i + 1}: {p}: cannot read: {e.strerror or e}"
        if isinstance(c, Markers):
            return None, f"{where}clip {i + 1}: {p}: a marker file has no skeleton: it cannot be cut into a sequence"
        clips.append(c)
    return clips, None


def _database(folder: str | None, progress: bool):
    """The motion database of `folder` (None: none), or a message when it cannot be used."""
    if folder is None:
        return None, None
    return _open_db(argparse.Namespace(db=folder, progress=progress, no_mirror=False, cache=None))


def _snap_line(s) -> str:
    if s.distance_cm is None:
        return f"cut {s.index + 1}: kept at A out {s.a_out[0]}, B in {s.b_in[0]}: {s.note}"
    return (
        f"cut {s.index + 1}: A out {s.a_out[0]} -> {s.a_out[1]}, B in {s.b_in[0]} -> {s.b_in[1]} "
        f"(match {s.distance_cm:.2f} cm, direct pop {s.pop:.2f}x)"
    )


def _model(path: str | None):
    """The in-betweening model at `path` (None: none), or a message when it cannot be used."""
    if path is None:
        return None, None
    return _open_model(path)


def _render_and_write(project, clips, db, output: str, as_json: bool, progress: bool, extra=None, model=None) -> int:
    from core import io
    from core.sequence import Renderer, SequenceError

    bar = _bar(max(len(project.sequence.transitions), 1), "transition", progress)
    try:
        rendered = Renderer(db, model=model).render(
            project.sequence, clips, lambda done, total: _at(bar, done, "blending")
        )
    except SequenceError as e:
        bar.close()
        _fail(str(e))
        return 2
    bar.close()
    if rendered.clip is None:
        _fail("the sequence has no cut: nothing to render")
        return 2
    try:
        io.save(rendered.clip, output)
    except OSError as e:
        _fail(f"{output}: cannot write: {e.strerror or e}")
        return 1
    report = rendered.report()
    report.update(extra or {})
    if as_json:
        print(json.dumps(report, indent=2))
    else:
        n_cuts, n_trans = len(rendered.cuts), len(rendered.transitions)
        print(f"{output}: {rendered.n_frames} frames, {n_cuts} cuts, {n_trans} transitions")
        for t in rendered.transitions:
            src = f" from {t.chosen.entry.name} {t.chosen.first}-{t.chosen.last}" if t.chosen is not None else ""
            seams = f", seams {t.seam_cm[0]:.1f} / {t.seam_cm[1]:.1f} cm" if t.seam_cm else ""
            print(f"  transition {t.index + 1}: {t.frames} frames at {t.start} ({t.mode}{src}{seams})")
            for n in t.notes:
                print(f"    note: {n}")
            for w in t.warnings:
                print(f"    {_warning_line(w)}")
    return 0


def _check_output(output: str, inputs) -> str | None:
    if not output.lower().endswith(".bvh"):
        return f"{output}: OUT must end in .bvh"
    for p in inputs:
        if p and os.path.abspath(output) == os.path.abspath(p):
            return f"{output}: refusing to write over an input"
    return None


def cmd_sequence(argv) -> int:
    from core import project as proj
    from core.sequence import MODES, Cut, Sequence, Transition, snap_cuts

    p = argparse.ArgumentParser(
        prog="seam sequence",
        description=COMMANDS["sequence"],
        epilog="Each PIECE is FILE@IN:OUT (frames IN to OUT, both kept), FILE@IN: or FILE@:OUT, or FILE for all "
        "of it. Consecutive pieces are joined by a transition of --mode and --length; each piece after the first "
        "is turned and slid on the ground to carry on from the one before.",
    )
    p.add_argument("pieces", nargs="+", metavar="PIECE")
    p.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    p.add_argument("--db", metavar="DIR", help="folder of capture files the transition pieces come from")
    p.add_argument(
        "--mode",
        choices=MODES,
        default=None,
        help=mode_help("direct, search, graph or learned; "),
    )
    p.add_argument("--model", metavar="MODEL", help="the in-betweening model (seam train-inbetween) of --mode learned")
    p.add_argument("--length", default="auto", metavar="L|auto", help="transition frames, or auto (default)")
    p.add_argument(
        "--snap",
        type=float,
        default=None,
        metavar="SECONDS",
        help="move each cut to the best match (seam match) within this many seconds of its out- and in-point",
    )
    p.add_argument("--project", metavar="OUT.seamproj", help="also save the sequence as a project")
    p.add_argument("--progress", action="store_true", help="show the progress bars even when not on a terminal")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    args = p.parse_args(argv)
    if args.snap is not None and not args.snap > 0:
        _fail(f"--snap {args.snap:g}: the seconds a cut may move are more than 0")
        return 2
    mode = args.mode or default_mode(args.db, args.model)
    need = _mode_needs(mode, args.db, args.model)
    if need:
        _fail(f"{need}; --mode direct needs none")
        return 2
    length, problem = _length(args.length)
    if problem:
        _fail(problem)
        return 2
    try:
        pieces = [parse_piece(s) for s in args.pieces]
    except ValueError as e:
        _fail(str(e))
        return 2
    paths: list[str] = []
    for path, _, _ in pieces:
        if os.path.abspath(path) not in paths:
            paths.append(os.path.abspath(path))
    problem = _check_output(args.output, paths) or (
        f"{args.project}: the project must end in {proj.SUFFIX}"
        if args.project and not args.project.endswith(proj.SUFFIX)
        else None
    )
    if problem:
        _fail(problem)
        return 2
    clips, problem = _read_clips(paths, "")
    if clips is None:
        _fail(problem)
        return 1
    cuts = []
    for (path, a, b), text in zip(pieces, args.pieces):
        k = paths.index(os.path.abspath(path))
        n = clips[k].n_frames
        a = 0 if a is None else a
        b = n - 1 if b is None else b
        if not 0 <= a <= b < n:
            _fail(f"{text}: frames {a}-{b} are outside {path} (frames 0-{n - 1})")
            return 2
        cuts.append(Cut(k, a, b))
    seq = Sequence(tuple(cuts), tuple(Transition(mode, length, length) for _ in cuts[1:]))
    snapped: list = []
    if args.snap is not None:
        seq, snapped = snap_cuts(seq, clips, args.snap)
        if not args.json:
            for s in snapped:
                print(_snap_line(s))
    db, problem = _database(args.db, args.progress)
    if problem:
        _fail(problem)
        return 1
    model, problem = _model(args.model)
    if problem:
        _fail(problem)
        return 1
    project = proj.Project(
        paths,
        seq,
        os.path.abspath(args.db) if args.db else None,
        model=os.path.abspath(args.model) if args.model else None,
    )
    extra = {"snapped": [s.as_dict() for s in snapped]} if args.snap is not None else None
    status = _render_and_write(project, clips, db, args.output, args.json, args.progress, extra, model)
    if status == 0 and args.project:
        try:
            proj.save(project, args.project)
        except OSError as e:
            _fail(f"{args.project}: cannot write: {e.strerror or e}")
            return 1
    return status


def cmd_render_sequence(argv) -> int:
    from core import project as proj

    p = argparse.ArgumentParser(prog="seam render-sequence", description=COMMANDS["render-sequence"])
    p.add_argument("project", metavar="PROJECT.seamproj")
    p.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    p.add_argument("--progress", action="store_true", help="show the progress bars even when not on a terminal")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    args = p.parse_args(argv)
    try:
        project = proj.load(args.project)
    except proj.ProjectError as e:
        _fail(str(e))
        return 2
    problem = _check_output(args.output, [args.project, *project.clips])
    if problem:
        _fail(problem)
        return 2
    clips, problem = _read_clips(project.clips, f"{args.project}: ")
    if clips is None:
        _fail(problem)
        return 1
    db, problem = _database(project.database, args.progress)
    if problem:
        _fail(f"{args.project}: {problem}")
        return 1
    model, problem = _model(project.model)
    if problem:
        _fail(f"{args.project}: {problem}")
        return 1
    return _render_and_write(project, clips, db, args.output, args.json, args.progress, model=model)
