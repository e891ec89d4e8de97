"""`seam match A B`: where A's out-points meet B's in-points (core.transition.match), as a
table, JSON or a heat map; no GUI."""

from __future__ import annotations

import argparse
import json
import os
import time

from app.cli.common import COMMANDS, _fail, _load_clip, frame_range


def parse_range(text: str | None, flag: str) -> tuple[int | None, int | None] | None:
    """--a-range or --b-range: S:E, S: or :E (frames, both kept); None for none."""
    return None if text is None else frame_range(text, f"{flag} {text!r}")


def _span(rng: tuple[int | None, int | None] | None, clip, path: str, flag: str) -> tuple[int, int] | None:
    if rng is None:
        return None
    s = 0 if rng[0] is None else rng[0]
    e = clip.n_frames - 1 if rng[1] is None else rng[1]
    if e < 0 or s > clip.n_frames - 1:
        raise ValueError(f"{path}: {flag} {s}:{e} is outside the clip (frames 0-{clip.n_frames - 1})")
    return max(0, s), min(clip.n_frames - 1, e)


def parser() -> argparse.ArgumentParser:
    from core.transition import match

    p = argparse.ArgumentParser(
        prog="seam match",
        description=COMMANDS["match"],
        epilog="The distance at (i, j) is the transition distance (point clouds over a window of "
        "1/6 s centred on A's frame i and on B's frame j, aligned by a yaw and a ground move, in cm). "
        "Matches are its local minima, best first. Frames are each clip's own; a frame too near "
        "either end of its clip for a whole window has no distance. B at another frame rate is "
        "resampled to A's. Exit status 2: clips of different skeletons, or no frame in a range.",
    )
    p.add_argument("a", metavar="A")
    p.add_argument("b", metavar="B")
    p.add_argument("--a-range", metavar="S:E", help="A's frames to look at (both kept; default: all)")
    p.add_argument("--b-range", metavar="S:E", help="B's frames to look at (both kept; default: all)")
    p.add_argument("--top", type=int, default=match.TOP, metavar="K", help="matches reported (default %(default)s)")
    p.add_argument(
        "--min-gap",
        type=float,
        default=match.MIN_GAP_S,
        metavar="SECONDS",
        help="matches at least this far apart in both clips (default %(default)s s)",
    )
    p.add_argument("--json", action="store_true", help="print the matches as JSON")
    p.add_argument("--image", metavar="PNG", help="write the grid as a heat map (A down, B across, cm)")
    return p


def cmd_match(argv) -> int:
    from core import io
    from core.transition import match

    args = parser().parse_args(argv)
    if args.top < 1:
        _fail(f"--top {args.top}: at least one match")
        return 2
    if args.min_gap < 0:
        _fail(f"--min-gap {args.min_gap:g}: a gap is not negative")
        return 2
    if args.image is not None:
        folder = os.path.dirname(os.path.abspath(args.image))
        if not args.image.lower().endswith(".png"):
            _fail(f"{args.image}: --image must end in .png")
            return 2
        if not os.path.isdir(folder):
            _fail(f"{args.image}: the folder {folder} does not exist")
            return 2
    try:
        ra = parse_range(args.a_range, "--a-range")
        rb = parse_range(args.b_range, "--b-range")
    except ValueError as e:
        _fail(str(e))
        return 2
    try:
        a = _load_clip(args.a, "A")
        b = _load_clip(args.b, "B")
    except io.FormatError as e:
        _fail(str(e))
        return 1
    except OSError as e:
        _fail(f"{e.filename or args.a}: {e.strerror or e}")
        return 1
    try:
        a_span = _span(ra, a, args.a, "--a-range")
        b_span = _span(rb, b, args.b, "--b-range")
        match.check_pair(a, b)
    except ValueError as e:
        _fail(f"{args.b}: {e}" if "skeleton" in str(e) else str(e))
        return 2
    a.name, b.name = a.name or args.a, b.name or args.b
    t0 = time.perf_counter()
    try:
        r = match.compute(a, b, a_span, b_span, top=args.top, min_gap_s=args.min_gap)
    except ValueError as e:
        _fail(str(e))
        return 2
    took = time.perf_counter() - t0
    if args.image is not None:
        from app import heatmap
        from app.render import png

        try:
            png.save(args.image, heatmap.render(r))
        except OSError as e:
            _fail(f"{args.image}: {e.strerror or e}")
            return 1
    if args.json:
        print(json.dumps(r.as_dict(args.a, args.b), indent=1))
        return 0
    print(f"A  {args.a}  frames {r.a_range[0]}-{r.a_range[1]} ({a.display_fps:g} fps)")
    print(f"B  {args.b}  frames {r.b_range[0]}-{r.b_range[1]} ({b.display_fps:g} fps)")
    how = "in full" if r.stride == 1 else f"coarse to fine (every {r.stride}th frame first)"
    rows = r.a_range[1] - r.a_range[0] + 1
    cols = r.b_range[1] - r.b_range[0] + 1
    print(f"grid {rows} x {cols} frames, {how}, {took:.2f} s")
    if not r.matches:
        print("no match: the grid has no local minimum")
        return 0
    print(f"{'#':>3}  {'A out':>7}  {'B in':>7}  {'distance':>9}")
    for k, mt in enumerate(r.matches, 1):
        print(f"{k:>3}  {mt.a_out:>7}  {mt.b_in:>7}  {mt.distance_cm:>6.2f} cm")
    if args.image is not None:
        print(f"heat map: {args.image}")
    return 0
