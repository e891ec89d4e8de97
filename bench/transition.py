"""The LAFAN1 in-betweening benchmark (Harvey et al. 2020) on the corpus's LAFAN1 files:
test windows from the subject-4 files, the database from the subject-1-3 files (never the
window's own subject). Prints one table: every method at n = 5, 15, 30, 45 in one run,
with the ratios against interpolation.

    .venv/bin/python bench/transition.py [--lengths 5 15 30 45] [--methods ...] [--limit N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import lafan  # noqa: E402  (bench/lafan.py: the set-up and scoring bench/learned.py shares)

from core.clip import Clip  # noqa: E402
from core.transition import join, protocol  # noqa: E402
from core.transition.seams import Seams  # noqa: E402

METHODS = ("zerovel", "interp", "direct", "search", "graph")
files = lafan.files


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=int, nargs="+", default=list(protocol.LENGTHS))
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--limit", type=int, default=0, help="use every k-th window only (0: all)")
    ap.add_argument("--test", default="4", help="test subjects (default 4)")
    ap.add_argument("--db", default="123", help="database subjects (default 1, 2, 3)")
    ap.add_argument("--db-folder", default=None, help="the database is this folder's clips instead (any rig)")
    ap.add_argument("--shape", default=Seams().shape)
    ap.add_argument("--no-lock", action="store_true")
    ap.add_argument("--no-alternate", action="store_true")
    ap.add_argument("--average", type=int, default=join.AVERAGE)
    ap.add_argument("--cache", default=None)
    ap.add_argument(
        "--set",
        nargs="*",
        default=[],
        metavar="MODULE.NAME=VALUE",
        help="override a tuning constant of core.transition, e.g. piece.DECAY_S=0.2 (where it is used, not blend)",
    )
    args = ap.parse_args(argv)
    import importlib

    for item in args.set:
        name, value = item.split("=", 1)
        mod, attr = name.rsplit(".", 1)
        m = importlib.import_module(f"core.transition.{mod}")
        setattr(m, attr, type(getattr(m, attr))(float(value)) if not isinstance(getattr(m, attr), str) else value)
    if not lafan.DATA.is_dir():
        print(f"the LAFAN1 files are not at {lafan.DATA}")
        return 1

    bench = lafan.setup(args.db, args.test, args.limit, args.cache, args.db_folder)
    db, g, ws, sk = bench.db, bench.group, bench.windows, bench.skeleton
    seams = Seams(shape=args.shape, foot_alternating=not args.no_alternate, foot_lock=not args.no_lock)
    print(
        f"database: {db.n_frames} frames ({g.n_clips} clips with mirrors) of {len(files(args.db))} files "
        f"in {bench.seconds_db:.1f} s; test: {len(ws)} windows of {bench.n_test_files} files"
    )

    rows = {}
    for n in args.lengths:
        sl = slice(protocol.CONTEXT, protocol.CONTEXT + n)
        for m in args.methods:
            t1 = time.perf_counter()
            rot = ws.rotations.copy()
            tr = ws.translations.copy()
            notes = {}
            if m == "zerovel":
                rot[:, sl], tr[:, sl] = protocol.zero_velocity(ws.rotations, ws.translations, n)
            elif m == "interp":
                rot[:, sl], tr[:, sl] = protocol.interpolation(ws.rotations, ws.translations, n)
            else:
                for i in range(len(ws)):
                    a = Clip(
                        sk,
                        ws.rotations[i, : protocol.CONTEXT],
                        ws.translations[i, : protocol.CONTEXT],
                        1.0 / 30,
                        name="context",
                    )
                    b = Clip(
                        sk,
                        ws.rotations[i, protocol.CONTEXT + n : protocol.CONTEXT + n + 1],
                        ws.translations[i, protocol.CONTEXT + n : protocol.CONTEXT + n + 1],
                        1.0 / 30,
                        name="target",
                    )
                    if m == "direct":
                        j = join.direct(a, protocol.CONTEXT - 1, b, 0, n, seams, b_fixed=True, group=g)
                    elif m == "search":
                        j = join.searched(
                            a, protocol.CONTEXT - 1, b, 0, g, n, seams, b_fixed=True, average_k=args.average
                        )
                    else:
                        from core.transition import graph

                        j = graph.joined(
                            a, protocol.CONTEXT - 1, b, 0, g, n, seams, b_fixed=True, average_k=args.average
                        )
                    if j.mode != m:
                        notes[j.mode] = notes.get(j.mode, 0) + 1
                    rot[i, sl] = j.clip.rotations[j.transition]
                    tr[i, sl] = j.clip.translations[j.transition]
            dt = time.perf_counter() - t1
            rows[(n, m)] = dict(lafan.scores(bench, n, rot, tr), ms=1000 * dt / len(ws), notes=notes)
        rows[(n, "truth")] = {"skate": lafan.truth_skate(bench, n)}
        print(f"n = {n} done", file=sys.stderr)

    lafan.print_table(rows, args.lengths, args.methods)
    return 0


if __name__ == "__main__":
    sys.exit(main())
