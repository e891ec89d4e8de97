"""The edit's speeds (core/sequence.py), as the editor meets them:

- re-blend: a transition's length changed by one frame (a drag), its pieces already found,
  on the demo phrases (31 joints with channels, database = the phrases) and on LAFAN1
  (22 joints, database = every LAFAN1 take but the two joined, with mirrors): the chosen
  piece alone, the default average of the best pieces, and the fewer the editor averages
  while a handle is dragged (app.edit.DRAFT_AVERAGE; all of them on release);
- search + blend: a new cut point, searched on the LAFAN1 database (>= 100,000 frames);
- a 10-cut sequence rendered from nothing (direct and search), and again after one cut moved.

Each figure is the median of --runs runs; the baseline, run in the same process, is one
direct transition made from nothing, and every row gives its ratio to it.

    .venv/bin/python bench/edit.py [--runs 15] [--cache DIR]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.allocator import reuse_freed_memory  # noqa: E402
from app.edit import DRAFT_AVERAGE  # noqa: E402
from core import demo, io  # noqa: E402
from core.sequence import Cut, Renderer, Sequence, Transition  # noqa: E402
from core.transition import database, join  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
TARGETS = {"reblend": 16.0, "search": 100.0, "render10": 500.0}  # ms


def median_ms(fn, runs: int) -> float:
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1000 * statistics.median(ts)


def reblend_ms(clips, db, a_cut: Cut, b_cut: Cut, runs: int, pick, average: int, length: int = 60) -> float:
    """Median time of a render after the length of its one transition changed by a frame,
    the pieces searched once before."""
    r = Renderer(db, average=average)
    seq = Sequence((a_cut, b_cut), (Transition("search", length, length, pick),))
    r.render(seq, clips)  # the search, once; the cut points' context
    lengths = iter(range(length + 1, length + 1 + 2 * runs))

    def step():
        r.render(seq.with_transition(0, length=next(lengths)), clips)

    out = median_ms(step, runs)
    assert r.searches_made == 1, r.searches_made
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--cache", default=None, help="database cache folder (default: the user's)")
    args = ap.parse_args(argv)
    reuse_freed_memory()
    rows = []

    demo_clips = [d.clip for d in demo.demos()]
    demo_db = database.build(demo_clips, use_cache=False)

    def baseline():
        Renderer(None).render(Sequence((Cut(0, 0, 200), Cut(1, 100, 300)), (Transition("direct", 60),)), demo_clips)

    base = median_ms(baseline, args.runs)
    rows.append(("baseline: one direct transition from nothing", "demo, 31 joints", base, None))
    a, b = Cut(0, 0, 300), Cut(1, 40, 400)
    for pick, average, what in (
        (0, 1, "the chosen piece"),
        (None, join.AVERAGE, f"{join.AVERAGE} pieces averaged"),
        (None, DRAFT_AVERAGE, f"{DRAFT_AVERAGE} averaged (the editor while dragging)"),
    ):
        ms = reblend_ms(demo_clips, demo_db, a, b, args.runs, pick, average)
        rows.append((f"re-blend, length +1, {what}", "demo, 31 joints, 60 frames", ms, TARGETS["reblend"]))

    have_lafan = (DATA / "lafan1").is_dir()
    if have_lafan:
        pa, pb = DATA / "lafan1" / "walk4_subject1.bvh", DATA / "lafan1" / "multipleActions1_subject2.bvh"
        la, lb = io.load(pa), io.load(pb)
        others = [p for p in sorted((DATA / "lafan1").glob("*.bvh")) if p not in (pa, pb)]
        t0 = time.perf_counter()
        ldb = database.build(others, cache_dir=args.cache)
        dt = time.perf_counter() - t0
        g = ldb.group_for(la.skeleton)
        n = g.n_frames
        print(f"LAFAN1 database: {len(others)} takes, {n:,} frames with mirrors, opened in {dt:.2f} s", file=sys.stderr)
        clips = [la, lb]
        a, b = Cut(0, 200, 1475), Cut(1, 2293, 3000)
        for pick, average, what in (
            (0, 1, "the chosen piece"),
            (None, join.AVERAGE, f"{join.AVERAGE} pieces averaged"),
            (None, DRAFT_AVERAGE, f"{DRAFT_AVERAGE} averaged (the editor while dragging)"),
        ):
            ms = reblend_ms(clips, ldb, a, b, args.runs, pick, average)
            rows.append((f"re-blend, length +1, {what}", "LAFAN1, 22 joints, 60 frames", ms, TARGETS["reblend"]))
        r = Renderer(ldb)
        outs = iter(range(400, 400 + 40 * args.runs, 37))

        def new_cut_point():
            seq = Sequence((Cut(0, 100, next(outs)), Cut(1, 2293, 3000)), (Transition("search"),))
            r.render(seq, clips)

        ms = median_ms(new_cut_point, args.runs)
        rows.append(("search + blend, a new cut point", f"LAFAN1 database, {n:,} frames", ms, TARGETS["search"]))
        # ten cuts of the two takes, alternating
        cuts = tuple(Cut(k % 2, 300 * k + 50, 300 * k + 250) for k in range(10))
        for mode in ("direct", "search"):
            seq = Sequence(cuts, tuple(Transition(mode, 30 if mode == "direct" else None) for _ in cuts[1:]))
            ms = median_ms(lambda seq=seq: Renderer(ldb).render(seq, clips), max(3, args.runs // 3))
            rows.append((f"10-cut sequence, {mode}, from nothing", "LAFAN1", ms, TARGETS["render10"]))
            r10 = Renderer(ldb)
            r10.render(seq, clips)
            ends = iter(range(cuts[4].end - 1, cuts[4].end - 1 - args.runs, -1))
            ms = median_ms(lambda r=r10, s=seq, e=ends: r.render(s.with_cut(4, end=next(e)), clips), args.runs)
            rows.append((f"10-cut sequence, {mode}, one cut's end moved", "LAFAN1", ms, None))
    else:
        print(f"no corpus at {DATA}: the LAFAN1 rows are left out", file=sys.stderr)

    print(f"runs {args.runs} (medians); ratio = the row against the baseline, run in this process")
    print(f"| {'figure':<48} | {'case':<32} | {'median ms':>9} | {'x base':>6} | {'target':>7} | verdict |")
    print(f"|{'-' * 50}|{'-' * 34}|{'-' * 11}|{'-' * 8}|{'-' * 9}|---------|")
    for what, case, ms, target in rows:
        verdict = "" if target is None else ("met" if ms <= target else "NOT MET")
        t = "" if target is None else f"<= {target:g}"
        print(f"| {what:<48} | {case:<32} | {ms:>9.1f} | {ms / base:>6.2f} | {t:>7} | {verdict:<7} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
