"""Transitions between pairs of real clips of one skeleton, in every mode: are A's and B's
frames kept (B moved rigidly), does anything pop (a joint's acceleration in the transition
against its peak in A and B), and how much do the feet skate over the transition against
direct's and the sources' own. Also the speed of one search query and of building the
database, on the corpus's LAFAN1 files and the rest.

    .venv/bin/python bench/transition_pairs.py [--cache DIR]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import fk, io, quat  # noqa: E402
from core.transition import database, graph, join, metrics  # noqa: E402
from core.transition.ends import Legs, ground_levels  # noqa: E402
from core.transition.placement import place  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
# (A, B, A's out-point as a share of A, B's in-point as a share of B, database folders)
PAIRS = [
    ("bvh/beemsoft_60_05_scaled.bvh", "bvh/beemsoft_61_05_scaled.bvh", 0.45, 0.3, ["bvh"]),
    ("bvh/creativeinquiry_05_20-mb.bvh", "bvh/fairmotion_01_01.bvh", 0.5, 0.4, ["bvh"]),
    ("lafan1/walk4_subject1.bvh", "lafan1/multipleActions1_subject2.bvh", 0.3, 0.5, ["lafan1"]),
    ("lafan1/obstacles1_subject2.bvh", "lafan1/ground2_subject3.bvh", 0.6, 0.2, ["lafan1"]),
]


def accel(pos_cm: np.ndarray) -> np.ndarray:
    """|second difference| of positions (F-2, J), cm/frame^2."""
    return np.linalg.norm(pos_cm[2:] - 2 * pos_cm[1:-1] + pos_cm[:-2], axis=-1)


def skate_of(pos_cm, feet, ground_cm):
    return metrics.skate(
        pos_cm[None][:, 1:][..., feet, :], list(range(len(feet))), ground_cm, pos_cm[None][:, 0][:, feet]
    )


def check(j, a, a_out, b, b_in) -> dict:
    c = j.clip
    keep_a = float(np.abs(c.rotations[: a_out + 1] - a.rotations[: a_out + 1]).max())
    bs = slice(j.first + j.length, None)
    roots = a.skeleton.roots
    others = [k for k in range(a.n_joints) if k not in roots]
    keep_b = float(np.abs(c.rotations[bs][:, others] - b.rotations[b_in:][:, others]).max())
    # B's roots: one yaw and one ground translation for every frame
    moved = place(b, j.b_move)
    root_b = float(quat.angle_between(c.rotations[bs][:, roots], moved.rotations[b_in:][:, roots]).max())
    tr_b = float(
        np.abs(c.translations[bs][:, roots] * c.cm_per_unit - moved.translations[b_in:][:, roots] * b.cm_per_unit).max()
    )
    pos = fk.positions(c) * c.cm_per_unit
    acc = accel(pos)  # acc[t] is at frame t + 1
    pa = accel(fk.positions(a)[: a_out + 1] * a.cm_per_unit).max(axis=0)
    pb = accel(fk.positions(b)[b_in:] * b.cm_per_unit).max(axis=0)
    lo, hi = j.first - 1, j.first + j.length  # the seam frames and everything between
    trans = acc[lo - 1 : hi].max(axis=0)
    pop = float((trans / np.maximum(np.maximum(pa, pb), 1e-9)).max())
    legs = Legs.of(a.skeleton)
    feet = [f for s in legs.foot for f in legs.effectors(s)]
    g = ground_levels(a, legs)
    ground = np.array([g[f] * a.cm_per_unit for f in feet])
    sk = skate_of(pos[lo : hi + 1], feet, ground)
    own = 0.5 * (
        skate_of(fk.positions(a) * a.cm_per_unit, feet, ground)
        + skate_of(fk.positions(b) * b.cm_per_unit, feet, ground)
    )
    return {
        "keep_a": keep_a,
        "keep_b": keep_b,
        "root_b_rad": root_b,
        "root_b_cm": tr_b,
        "pop": pop,
        "skate": sk,
        "own_skate": own,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", default=None)
    ap.add_argument("--runs", type=int, default=25, help="search queries timed")
    args = ap.parse_args(argv)
    if not DATA.is_dir():
        print(f"the corpus is not at {DATA}")
        return 1
    print(
        f"{'pair':<58} {'mode':<7} {'L':>4} {'A kept':>7} {'B kept':>7} {'pop':>5} {'skate':>6} "
        f"{'/direct':>7} {'/own':>6}  used"
    )
    for pa, pb, fa, fb, folders in PAIRS:
        if not ((DATA / pa).is_file() and (DATA / pb).is_file()):
            continue
        a, b = io.load(DATA / pa), io.load(DATA / pb)
        a_out, b_in = int(fa * a.n_frames), int(fb * b.n_frames)
        db = database.build([DATA / f for f in folders], cache_dir=args.cache)
        rows = {}
        for mode in ("direct", "search", "graph"):
            if mode == "direct":
                j = join.direct(a, a_out, b, b_in, None, group=db.group_for(a.skeleton))
            elif mode == "search":
                j = join.searched(a, a_out, b, b_in, db)
            else:
                j = graph.joined(a, a_out, b, b_in, db)
            r = check(j, a, a_out, b, b_in)
            rows[mode] = r
            ok_a = "ok" if r["keep_a"] == 0 else "NO"
            ok_b = "ok" if r["keep_b"] == 0 and r["root_b_rad"] < 1e-9 and r["root_b_cm"] < 1e-6 else "NO"
            name = f"{Path(pa).stem}[..{a_out}] -> {Path(pb).stem}[{b_in}..]"
            d = rows["direct"]["skate"]
            vs_direct = f"{r['skate'] / d:>7.2f}" if d > 1e-3 else f"{'(~0)':>7}"
            print(
                f"{name:<58} {mode:<7} {j.length:>4} {ok_a:>7} {ok_b:>7} {r['pop']:>5.2f} "
                f"{r['skate']:>6.4f} {vs_direct} {r['skate'] / max(r['own_skate'], 1e-9):>6.2f}  {j.mode}"
            )
    print(
        "A kept: A's frames up to the cut equal in local rotations; B kept: B's from its in-point, "
        "the root moved by one yaw and ground translation; pop: the largest (acceleration in the "
        "transition / the joint's peak in A and B); skate in cm/frame over the transition"
    )

    # speed: database build and one search query on a >= 100k-frame database
    print()
    folders = [DATA / "lafan1", DATA / "bvh"]
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(args.cache) if args.cache else Path(tmp)
        fresh = Path(tmp) / "fresh"
        t0 = time.perf_counter()
        db = database.build(folders, cache_dir=fresh)
        t_first = time.perf_counter() - t0
        times = []
        for _ in range(9):
            t0 = time.perf_counter()
            db = database.build(folders, cache_dir=fresh)
            for g in db.groups.values():
                g.table("out"), g.table("pose")
            times.append(time.perf_counter() - t0)
        src = sum(sum(not e.mirrored for e in g.entries) for g in db.groups.values())
        n_src = sum(sum(e.n for e in g.entries if not e.mirrored) for g in db.groups.values())
        print(
            f"database: {src} clips, {n_src} frames read ({db.n_frames} with mirrors); first build "
            f"{t_first:.2f} s = {t_first / n_src * 1e5:.2f} s per 100k frames; from the cache (feature tables "
            f"included) median {np.median(times):.2f} s = {np.median(times) / n_src * 1e5:.2f} s per 100k"
        )
        _ = cache
    a = io.load(DATA / "lafan1" / "walk4_subject1.bvh")
    b = io.load(DATA / "lafan1" / "multipleActions1_subject2.bvh")
    g = db.group_for(a.skeleton)
    rng = np.random.default_rng(0)
    qt = {"transition (B moves)": [], "in-betweening (B fixed)": []}
    for _ in range(args.runs):
        ao, bi = int(rng.integers(10, a.n_frames - 10)), int(rng.integers(0, b.n_frames - 10))
        for kind in qt:
            fixed = kind.startswith("in")
            L = 30 if fixed else None
            t0 = time.perf_counter()
            join.find(a, ao, b, bi, g, L, fixed)
            qt[kind].append(time.perf_counter() - t0)
    for kind, ts in qt.items():
        print(
            f"one search query, {kind}, on {g.n_frames} frames: median {1000 * np.median(ts):.1f} ms "
            f"(p90 {1000 * np.percentile(ts, 90):.1f}) over {len(ts)} queries"
        )
    t0 = time.perf_counter()
    gr = graph.Graph(g)
    print(f"motion graph of {g.n_frames} frames: {gr.summary()} in {time.perf_counter() - t0:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
