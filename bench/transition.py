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

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import io  # noqa: E402
from core.clip import Clip  # noqa: E402
from core.transition import database, join, metrics, protocol  # noqa: E402
from core.transition.seams import Seams  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "lafan1"
METHODS = ("zerovel", "interp", "direct", "search", "graph")


def files(subjects):
    return sorted(p for p in DATA.glob("*.bvh") if any(p.stem.endswith(f"subject{s}") for s in subjects))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lengths", type=int, nargs="+", default=list(protocol.LENGTHS))
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--limit", type=int, default=0, help="use every k-th window only (0: all)")
    ap.add_argument("--test", default="4", help="test subjects (default 4)")
    ap.add_argument("--db", default="123", help="database subjects (default 1, 2, 3)")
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
    if not DATA.is_dir():
        print(f"the LAFAN1 files are not at {DATA}")
        return 1

    t0 = time.perf_counter()
    db = database.build(files(args.db), cache_dir=args.cache)
    t_db = time.perf_counter() - t0
    clips = [io.load(p) for p in files(args.test)]
    sk = db.groups[database.skeleton_key(clips[0].skeleton)].skeleton
    g = db.group_for(sk)
    ws = protocol.join([protocol.windows(c) for c in clips])
    if args.limit:
        ws = protocol.Windows(ws.rotations[:: args.limit], ws.translations[:: args.limit], ws.origin[:: args.limit])
    ends = set(int(e) for e in sk.end_sites)
    joints = [j for j in range(sk.n_joints) if j not in ends]
    feet = [joints.index(sk.index(n)) for n in ("LeftFoot", "LeftToe", "RightFoot", "RightToe")]
    ground = np.array(
        [
            g.ground_cm[list(g.contact_joints).index(sk.index(n))]
            for n in ("LeftFoot", "LeftToe", "RightFoot", "RightToe")
        ]
    )
    # per-coordinate spread of global positions over the database's own windows
    dbw = protocol.join([protocol.windows(g.clip(i)) for i, e in enumerate(g.entries) if not e.mirrored])
    _, dbp = protocol.global_motion(sk, dbw.rotations, dbw.translations, joints)
    std = dbp.reshape(-1, len(joints), 3).std(axis=0)
    seams = Seams(shape=args.shape, foot_alternating=not args.no_alternate, foot_lock=not args.no_lock)
    print(
        f"database: {db.n_frames} frames ({g.n_clips} clips with mirrors) of {len(files(args.db))} files "
        f"in {t_db:.1f} s; test: {len(ws)} windows of {len(clips)} files"
    )

    rows = {}
    for n in args.lengths:
        gq, gp = protocol.global_motion(sk, ws.rotations, ws.translations, joints)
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
            pq, pp = protocol.global_motion(sk, rot, tr, joints)
            dt = time.perf_counter() - t1
            rows[(n, m)] = {
                "L2Q": metrics.l2q(pq[:, sl], gq[:, sl]),
                "L2P": metrics.l2p(pp[:, sl], gp[:, sl], std),
                "NPSS": metrics.npss(pq[:, sl], gq[:, sl]),
                "skate": metrics.skate(
                    pp[:, sl][..., feet, :] * 1.0, list(range(4)), ground, pp[:, protocol.CONTEXT - 1][:, feet]
                ),
                "ms": 1000 * dt / len(ws),
                "notes": notes,
            }
        rows[(n, "truth")] = {
            "skate": metrics.skate(
                gp[:, sl][..., feet, :], list(range(4)), ground, gp[:, protocol.CONTEXT - 1][:, feet]
            )
        }
        print(f"n = {n} done", file=sys.stderr)

    cols = ("L2Q", "L2P", "NPSS", "skate")
    head = (
        f"{'n':>3} {'method':<8} "
        + " ".join(f"{c:>8}" for c in cols)
        + "  "
        + " ".join(f"{c + '/int':>9}" for c in cols)
        + f" {'ms/win':>7}"
    )
    print(head)
    print("-" * len(head))
    for n in args.lengths:
        base = rows.get((n, "interp"))
        for m in args.methods:
            r = rows[(n, m)]
            ratio = " ".join(f"{r[c] / base[c]:>9.4f}" if base and base[c] else f"{'':>9}" for c in cols)
            extra = "  " + ", ".join(f"{k}: {v}" for k, v in r["notes"].items()) if r["notes"] else ""
            print(
                f"{n:>3} {m:<8} " + " ".join(f"{r[c]:>8.4g}" for c in cols) + "  " + ratio + f" {r['ms']:>7.1f}" + extra
            )
        print(f"{n:>3} {'truth':<8} {'':>8} {'':>8} {'':>8} {rows[(n, 'truth')]['skate']:>8.4g}")
    print("skate in cm/frame; L2P on positions / the database's per-coordinate std; ratios against interp")
    return 0


if __name__ == "__main__":
    sys.exit(main())
