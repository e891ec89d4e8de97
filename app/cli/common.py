"""What the modules of the `seam` command share: the table of commands and the helpers
for messages, progress bars, frame ranges, clips, the motion database and the options of
batch work (--workers, --dask)."""

from __future__ import annotations

import argparse
import os
import sys

COMMANDS = {
    "info": "describe capture files (format, joints, frames, fps, unit, height, rotation orders)",
    "convert": "convert a clip: BVH/ASE -> .bvh, or world joint / marker positions (also TRC, C3D) -> .npy / .csv",
    "compress": "compress clips to .seamz (the Seam codec with an error bound, or the seed's codec)",
    "decompress": "decompress a .seamz file to BVH",
    "codec-stats": "size, error and speed of a codec on clips (the benchmark table)",
    "footslide": "foot slide of clips: contacts, cm per contact-frame, skating, the worst contacts",
    "index": "build (or refresh) the motion database of a folder, cached for transitions",
    "match": "where clip A's out-points meet clip B's in-points: the best cut points, as a table, JSON or heat map",
    "transition": "join clip A's end to clip B's start with a transition, into one BVH",
    "inbetween": "fill the transition frames of in-betweening windows (a folder with windows.json)",
    "sequence": "join pieces of clips (FILE@IN:OUT ...) with transitions into one BVH, and save it as a project",
    "render-sequence": "render a saved project (.seamproj) into one BVH",
    "retarget": "put a clip's motion on another rig's skeleton, by body-part directions",
    "train-inbetween": "train a learned in-betweening model on the clips of a database folder (the train extra)",
}


def _fail(message: str) -> None:
    print(f"seam: {message}", file=sys.stderr)


def _bar(total: float, unit: str, force: bool):
    """A progress bar on stderr (tqdm), shown on a terminal or when forced."""
    from tqdm import tqdm

    return tqdm(
        total=total,
        unit=unit,
        file=sys.stderr,
        disable=not (force or sys.stderr.isatty()),
        dynamic_ncols=True,
        bar_format="{percentage:3.0f}%|{bar}| {desc} [{elapsed}<{remaining}]",
    )


def _at(bar, done: float, label: str = "") -> None:
    """Move the bar to `done` (fractions allowed: part of a file), showing `label`."""
    bar.n = min(done, bar.total)
    bar.set_description_str(label[:40], refresh=False)
    bar.refresh()


def frame_range(text: str, what: str, form: str = "S:E") -> tuple[int | None, int | None]:
    """Frames S:E, S: or :E (both kept) of `what` (a --a-range, a FILE@IN:OUT); a ValueError
    saying what is wrong, a reversed range included."""
    start, colon, end = text.partition(":")
    if not colon:
        raise ValueError(f"{what}: a range of frames goes as {form}, both kept (e.g. 120:480)")
    try:
        s = int(start) if start.strip() else None
        e = int(end) if end.strip() else None
    except ValueError:
        raise ValueError(f"{what}: the ends of {form} are frame numbers") from None
    if s is not None and e is not None and e < s:
        raise ValueError(f"{what}: the range is reversed (it ends at {e}, before its start {s})")
    return s, e


def _length(text: str) -> tuple[int | None, str | None]:
    """--length: frames (at least 1) or auto (None); or why not."""
    if text == "auto":
        return None, None
    try:
        length = int(text)
    except ValueError:
        return None, f"--length must be a number of frames or 'auto', got {text!r}"
    if length < 1:
        return None, f"--length must be at least 1 frame, got {length}"
    return length, None


def _open_db(args):
    """The database of --db, or None and a message when it cannot be used."""
    from core.transition import database

    if not os.path.isdir(args.db):
        return None, f"{args.db}: no such folder (the --db database)"
    bar = _bar(1, "file", args.progress)

    def progress(done, total, name):
        bar.total = max(total, 1)
        _at(bar, done, name)

    from core import batch

    try:
        db = database.build(
            [args.db],
            database.Settings(mirror=not args.no_mirror),
            args.cache,
            progress,
            workers=getattr(args, "workers_n", 1),
            dask=getattr(args, "dask", None),
        )
    except batch.NoCluster as e:
        bar.close()
        return None, str(e)
    bar.close()
    if not db.groups:
        return None, f"{args.db}: no capture file there can be read (the database is empty)"
    return db, None


def skeleton_clips(paths, markers: str, failed: list):
    """Each file's clip, in order: a file that cannot be read, or that holds markers where a
    skeleton is needed (`markers` says why, with {path} and {format}), is said in one line
    and left out, its path added to `failed`."""
    from core import io
    from core.clip import Markers

    for path in paths:
        try:
            clip = io.load(path)
        except io.FormatError as e:
            _fail(str(e))
            failed.append(path)
            continue
        if isinstance(clip, Markers):
            _fail(markers.format(path=path, format=clip.format.upper()))
            failed.append(path)
            continue
        yield path, clip


def _load_clip(path, role):
    from core import io
    from core.clip import Markers

    clip = io.load(path)
    if isinstance(clip, Markers):
        raise io.FormatError(
            path, None, f"a {clip.format.upper()} file has markers, not a skeleton: it cannot be clip {role}"
        )
    return clip


def _warning_line(w) -> str:
    lo, hi = w.frames
    at = f"frame {lo}" if lo == hi else f"frames {lo}-{hi}"
    return f"warning ({w.kind}): {w.detail} ({at})"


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


def _open_model(path):
    """The model of --model, or None and a message when it cannot be used."""
    from core.io import FormatError
    from core.learn import modelfile

    try:
        return modelfile.load(path), None
    except FileNotFoundError:
        return None, f"{path}: no such file (the --model in-betweening model)"
    except FormatError as e:
        return None, str(e)
    except OSError as e:
        return None, f"{path}: cannot read: {e.strerror or e}"


def mode_help(first: str = "") -> str:
    """The transition commands' --mode help: the default, and what learned does with --db."""
    return (
        f"{first}default: learned with --model, else search with --db, else direct. learned with --db "
        "moves the model's frames part of the way to the searched piece (0.5 up to 0.5 s, 0.3 from 1 s), "
        "which wins at every length (bench/learned.py on LAFAN1, L2P against interpolation's at 1/6, 1/2, "
        "1 and 1.5 s: 0.58, 0.63, 0.63, 0.64; search 0.60, 0.69, 0.76, 0.79; the model alone 0.65, 0.65, "
        "0.64, 0.65)"
    )


def default_mode(db, model) -> str:
    """The transition commands' mode when none is given: learned with a model, else search
    with a database, else direct."""
    return "learned" if model else "search" if db else "direct"


def _mode_needs(mode: str, db, model) -> str | None:
    """What the mode asked for needs and was not given, in one line."""
    if mode in ("search", "graph") and not db:
        return f"--mode {mode} needs --db DIR (the clips transition pieces come from)"
    if mode == "learned" and not model:
        return "--mode learned needs --model MODEL (seam train-inbetween makes one)"
    return None
