"""Do the cuts `seam match` suggests join better (issue 21)? For the real pairs of every rig
that bench/seams.py joins, the cut a user first gives (fixed shares of A and B), the best
match within 1 s of it in both clips (the grid's lowest local minimum there) and the cut
`seam sequence --snap 1` / the editor's Snap moves to (match.snap), each joined directly
(join.direct, its length chosen as `seam transition --mode direct` chooses it) and
measured by its peak pop ratio (metrics.pop_ratios, what the pop warning reads; 1.5 warns).
A quality bench: nothing is timed.

    .venv/bin/python bench/match_pops.py [--only SUBSTRING] [--within SECONDS]

A row passes when the best match pops no more than the user's cut (within 0.1) and never
above 1.5x; the snap never pops more than the user's cut by construction (it keeps the cut
where every match nearby would).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from seams import DATA, PAIRS  # noqa: E402

from core import io  # noqa: E402
from core.resample import resample  # noqa: E402
from core.transition import join, match, metrics  # noqa: E402


def row(name, folder, a_name, a_share, b_name, b_share, within: float) -> dict:
    a = io.load(DATA / folder / f"{a_name}.bvh")
    b = io.load(DATA / folder / f"{b_name}.bvh")
    a_out = int(round(a_share * (a.n_frames - 1)))
    b_in = int(round(b_share * (b.n_frames - 1)))
    bj = resample(b, a.fps) if abs(b.fps - a.fps) > 1e-6 * a.fps else b

    def pop(f: int, g: int) -> float:
        return join.direct_pop(a, f, bj, min(bj.n_frames - 1, int(round(g * bj.fps / b.fps))))

    wa, wb = int(round(within * a.fps)), int(round(within * b.fps))
    r = match.compute(
        a,
        b,
        (max(0, a_out - wa), min(a.n_frames - 1, a_out + wa)),
        (max(0, b_in - wb), min(b.n_frames - 1, b_in + wb)),
        top=1,
    )
    best = r.matches[0] if r.matches else None
    s = match.snap(a, a_out, b, b_in, within)
    return {
        "pair": name,
        "fps": f"{a.display_fps:g}",
        "joints": a.n_joints,
        "user": (a_out, b_in),
        "user_cm": r.at(a_out, b_in),
        "user_pop": pop(a_out, b_in),
        "best": None if best is None else (best.a_out, best.b_in),
        "best_cm": None if best is None else best.distance_cm,
        "best_pop": None if best is None else pop(best.a_out, best.b_in),
        "snap": None if s.match is None else (s.match.a_out, s.match.b_in),
        "snap_pop": None if s.match is None else s.match.pop,
        "note": s.note,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="rows whose name holds this")
    ap.add_argument("--within", type=float, default=1.0, help="seconds around the user's cut (default 1)")
    args = ap.parse_args()
    head = (
        f"{'pair':30} {'fps':>4} {'J':>4}  {'user cut':>11} {'cm':>6} {'pop':>5}  "
        f"{'best match':>11} {'cm':>6} {'pop':>5}  {'snap':>11} {'pop':>5}  verdict"
    )
    print(head)
    print("-" * len(head))
    passed = total = 0
    for p in PAIRS:
        if args.only not in p[0]:
            continue
        d = row(*p, within=args.within)
        total += 1
        ok = d["best_pop"] is not None and d["best_pop"] <= min(d["user_pop"] + match.POP_SLACK, metrics.POP)
        passed += ok
        best = "-" if d["best"] is None else f"{d['best'][0]}/{d['best'][1]}"
        snap = "kept" if d["snap"] is None else f"{d['snap'][0]}/{d['snap'][1]}"
        print(
            f"{d['pair']:30} {d['fps']:>4} {d['joints']:>4}  {d['user'][0]:>5}/{d['user'][1]:<5} "
            f"{d['user_cm']:6.1f} {d['user_pop']:5.2f}  {best:>11} {d['best_cm'] or 0:6.1f} "
            f"{d['best_pop'] or 0:5.2f}  {snap:>11} {d['snap_pop'] or d['user_pop']:5.2f}  "
            f"{'ok' if ok else 'NO'}" + (f"  ({d['note']})" if d["note"] else "")
        )
    print(f"\n{passed} of {total} pairs: the best match within {args.within:g} s pops no more than the user's cut")
    print(f"(within {match.POP_SLACK}) and at most {metrics.POP}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
