"""A trained in-betweening model (seam train-inbetween) on the LAFAN1 in-betweening
benchmark, scored exactly as bench/transition.py scores the searched methods (bench/lafan.py:
test windows from the subject-4 files, std from the subject-1-3 database's windows):
L2Q, L2P, NPSS and foot skate at n = 5, 15, 30, 45 of interpolation, the search (the
subject-1-3 database, as bench/transition.py), the model alone (from the interpolation) and
the model refining the searched piece (the piece as its baseline), the model's frames as
Seam joins with them ("joined": A's and B's velocities carried into their ends, feet locked,
as the search's are), and as Seam joins them with a database ("blend": first moved part of
the way to the searched piece, learned.piece_weight_for; "blend0.3" with --piece-weights 0.3:
0.3 of the way); the ratios against
interpolation, the milliseconds per window (filled in batches, and one window alone), which
of the three wins at each n, and the learning curve the model file records.

    .venv/bin/python bench/learned.py MODEL [--lengths 5 15 30 45] [--limit N]
        [--methods interp search learned refine joined blend] [--piece-weights 0.2 0.3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import lafan  # noqa: E402

from core import io  # noqa: E402
from core.clip import Clip  # noqa: E402
from core.learn import check, evaluate, fill, load  # noqa: E402
from core.transition import join, protocol  # noqa: E402
from core.transition.seams import Seams  # noqa: E402

METHODS = ("interp", "search", "learned", "refine", "joined", "blend")


def _each_window(bench, n: int, join_one) -> tuple[np.ndarray, np.ndarray]:
    """The windows with their gaps filled window by window: join_one(context, target) is
    the Join of a clip of the context frames to a one-frame clip of the target (B fixed)."""
    ws, sk, C = bench.windows, bench.skeleton, protocol.CONTEXT
    rot, tr = ws.rotations.copy(), ws.translations.copy()
    sl = slice(C, C + n)
    for i in range(len(ws)):
        a = Clip(sk, ws.rotations[i, :C], ws.translations[i, :C], 1.0 / 30, name="context")
        b = Clip(sk, ws.rotations[i, C + n : C + n + 1], ws.translations[i, C + n : C + n + 1], 1.0 / 30, name="target")
        j = join_one(a, b)
        rot[i, sl], tr[i, sl] = j.clip.rotations[j.transition], j.clip.translations[j.transition]
    return rot, tr


def joined(bench, model, n: int, piece_weight: float | None = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The gaps filled as Seam joins with the model (learned.joined: A's and B's velocities
    carried into its frames' ends, the feet locked), B fixed as the search has it here;
    with `piece_weight`, the model's frames first moved that far to the searched piece
    (None: as far as learned.piece_weight_for says, as Seam joins with a database)."""
    from core.transition import learned

    C = protocol.CONTEXT
    return _each_window(
        bench,
        n,
        lambda a, b: learned.joined(
            a, C - 1, b, 0, model, n, Seams(), b_fixed=True, group=bench.group, piece_weight=piece_weight
        ),
    )


def searched(bench, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The gaps filled by the search, as bench/transition.py fills them."""
    C = protocol.CONTEXT
    return _each_window(bench, n, lambda a, b: join.searched(a, C - 1, b, 0, bench.group, n, Seams(), b_fixed=True))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("--lengths", type=int, nargs="+", default=list(protocol.LENGTHS))
    ap.add_argument("--limit", type=int, default=0, help="use every k-th window only (0: all)")
    ap.add_argument("--test", default="4", help="test subjects (default 4)")
    ap.add_argument("--db", default="123", help="database subjects, for the std (default 1, 2, 3)")
    ap.add_argument("--cache", default=None)
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument(
        "--piece-weights",
        type=float,
        nargs="+",
        default=None,
        help="blend: the searched piece's shares to score (default: learned.piece_weight_for's)",
    )
    args = ap.parse_args(argv)
    asked = {"interp", *args.methods} | ({"search"} if "refine" in args.methods else set())
    methods = [m for m in METHODS if m in asked]  # the search before its refinement
    weights = {}
    if "blend" in methods:
        at = methods.index("blend")
        # "blend": the share learned.piece_weight_for gives each length, as Seam joins
        weights = {f"blend{w:g}": w for w in args.piece_weights} if args.piece_weights else {"blend": None}
        methods[at : at + 1] = list(weights)
    if not lafan.DATA.is_dir():
        print(f"the LAFAN1 files are not at {lafan.DATA}")
        return 1
    try:
        model = load(args.model)
        check(model, io.load(lafan.files(args.test)[0]))
    except (io.FormatError, ValueError) as e:
        print(e)
        return 1
    if model.sizes.context != protocol.CONTEXT:
        print(f"the model reads {model.sizes.context} context frames, the protocol gives {protocol.CONTEXT}")
        return 1
    bench = lafan.setup(args.db, args.test, args.limit, args.cache)
    ws = bench.windows
    tr_info = model.info.get("training", {})
    print(
        f"model: {model.n_parameters} parameters, {tr_info.get('steps')} steps in "
        f"{tr_info.get('minutes', 0):.1f} min on {model.info.get('data', {}).get('clips')} clips; "
        f"test: {len(ws)} windows of {bench.n_test_files} files"
    )
    rows = {}
    for n in args.lengths:
        if n > model.sizes.max_missing:
            print(f"n = {n}: the model fills at most {model.sizes.max_missing} frames", file=sys.stderr)
            continue
        sl = slice(protocol.CONTEXT, protocol.CONTEXT + n)
        t1 = time.perf_counter()
        rot, tr = ws.rotations.copy(), ws.translations.copy()
        rot[:, sl], tr[:, sl] = protocol.interpolation(ws.rotations, ws.translations, n)
        rows[(n, "interp")] = dict(lafan.scores(bench, n, rot, tr), ms=1000 * (time.perf_counter() - t1) / len(ws))
        found = None
        for m in methods[1:]:
            t1 = time.perf_counter()
            if m == "search":
                rot, tr = found = searched(bench, n)
            elif m == "learned":
                rot, tr = evaluate.filled(model, ws, n)
            elif m == "joined":
                rot, tr = joined(bench, model, n)
            elif m.startswith("blend"):
                rot, tr = joined(bench, model, n, weights[m])
            else:  # the search's frames as the model's baseline (the search's time not counted)
                assert found is not None
                rot, tr = evaluate.filled(model, ws, n, baseline=(found[0][:, sl], found[1][:, sl]))
            rows[(n, m)] = dict(lafan.scores(bench, n, rot, tr), ms=1000 * (time.perf_counter() - t1) / len(ws))
        C = protocol.CONTEXT
        args1 = (ws.rotations[0, :C], ws.translations[0, :C], ws.rotations[0, C + n], ws.translations[0, C + n], n)
        fill(model, *args1)
        times = []
        for _ in range(20):
            t0 = time.perf_counter()
            fill(model, *args1)
            times.append(time.perf_counter() - t0)
        for m in methods:
            rows[(n, m)]["notes"] = {}
        if "learned" in methods:
            rows[(n, "learned")]["notes"] = {
                "one window alone (ms, median of 20)": round(1000 * float(np.median(times)), 2)
            }
        rows[(n, "truth")] = {"skate": lafan.truth_skate(bench, n)}
        print(f"n = {n} done", file=sys.stderr)
    lengths = [n for n in args.lengths if (n, "interp") in rows]
    lafan.print_table(rows, lengths, methods)
    rivals = [m for m in methods if m != "interp"]
    if len(rivals) > 1:
        best = {n: min(rivals, key=lambda m: rows[(n, m)]["L2P"]) for n in lengths}
        print("lowest L2P at each n: " + ", ".join(f"{n}: {best[n]}" for n in lengths))
    curve = tr_info.get("curve") or []
    if curve:
        gap = tr_info.get("curve_gap_frames")
        print(f"learning curve (L2P of {gap}-frame gaps on the --val windows given to training):")
        for c in curve:
            print(
                f"  {c['minutes']:6.1f} min  step {c['step']:>6}  L2P {c['l2p']:.4f}  ({c['ratio']:.3f}x interpolation)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
