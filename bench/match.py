"""How fast `seam match` is (issue 21), on real clips, against the issue's targets and
against the method the issue quotes as the baseline (the exact distance as float32 matrix
products of stacked windows, about 20 M pairs/s here), run in the same process:

- the full grid of two 5,000-frame LAFAN1 takes (30 fps): <= 1.5 s;
- a +-2 s window around one cut, as the Match view asks while a cut is dragged: 121 x 121
  at 30 fps (LAFAN1) and 481 x 481 at 120 fps (CMU 01_01 from fairmotion): <= 10 ms;
- two 2-minute takes at 120 fps, 14,400 x 14,400: <= 10 s. The corpus has no 2-minute
  take at 120 fps (its longest is 23 s), so two LAFAN1 takes are resampled to 120 fps.

Each row also says whether the matches equal those of the full exact grid (the same
frames, match.compute with no coarse step) and how far apart the two grids' costs are.

    .venv/bin/python bench/match.py [--runs N] [--quick]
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
from core.resample import resample  # noqa: E402
from core.transition import match  # noqa: E402
from core.transition.distance import joint_weights  # noqa: E402

DATA = ROOT.parent / "shared" / "data"


def stacked(positions: np.ndarray, w: np.ndarray, k: int, first: int, n: int):
    """The baseline's windows: centred ground coordinates and heights times sqrt(w), the k
    frames of each window side by side (float32), and their squared norms."""
    keep = w > 0
    p = positions[first : first + n + k - 1][:, keep].astype(np.float64)
    w = w[keep]
    idx = np.arange(n)[:, None] + np.arange(k)[None, :]
    c = (p[..., 2] + 1j * p[..., 0])[idx]
    W = w.sum() * k
    c = (c - ((c * w).sum(axis=(1, 2)) / W)[:, None, None]) * np.sqrt(w)
    y = (p[..., 1] - 90.0)[idx] * np.sqrt(w)
    c = c.reshape(n, -1).astype(np.complex64)
    y = y.reshape(n, -1).astype(np.float32)
    return c, y, (np.abs(c) ** 2).sum(1) + (y**2).sum(1), W


def baseline(a: match.Side, b: match.Side, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """The grid as two float32 matrix products: |sum w a conj(b)| and sum w y_a y_b."""
    ca, ya, na, W = stacked(a.positions, a.weights, a.k, int(rows[0]) - a.h, len(rows))
    cb, yb, nb, _ = stacked(b.positions, b.weights, b.k, int(cols[0]) - b.h, len(cols))
    g = np.abs(ca @ cb.conj().T)
    g += ya @ yb.T
    g *= -2.0
    g += na[:, None]
    g += nb[None, :]
    return np.maximum(g, 0.0) / W


def median_time(fn, runs: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def load(folder: str, name: str, first: int | None = None, last: int | None = None, fps: float | None = None):
    c = io.load(DATA / folder / f"{name}.bvh")
    if first is not None:
        c = c.slice(first, last)
    c = resample(c, fps) if fps else c
    c.source = None  # slices of one take compared as two clips
    return c


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="runs per timing (median; the 2-minute row: 3)")
    ap.add_argument("--quick", action="store_true", help="skip the 2-minute 120 fps row")
    args = ap.parse_args()
    lafan_a = load("lafan1", "ground2_subject2", 0, 5004)
    lafan_b = load("lafan1", "obstacles1_subject2", 0, 5004)
    cmu = load("bvh", "fairmotion_01_01")
    cases = [
        # name, A, B, A's range, B's range, target (s), baseline rows timed (None: all)
        ("full 5000 x 5000, LAFAN1 30 fps", lafan_a, lafan_b, None, None, 1.5, None),
        ("window 121 x 121, LAFAN1 30 fps", lafan_a, lafan_b, (1940, 2060), (2940, 3060), 0.010, None),
        ("window 481 x 481, CMU 120 fps", cmu, cmu, (1000, 1480), (2000, 2480), 0.010, None),
    ]
    if not args.quick:
        a120 = load("lafan1", "ground2_subject2", 0, 3610, fps=120.0)
        b120 = load("lafan1", "obstacles1_subject2", 1000, 4610, fps=120.0)
        cases.append(("2 min x 2 min, LAFAN1 at 120 fps", a120, b120, None, None, 10.0, 1500))
    head = (
        f"{'case':34} {'pairs':>11} {'stride':>6} {'ours s':>9} {'M pairs/s':>9} "
        f"{'baseline s':>10} {'x faster':>8} {'target s':>8} {'met':>4}  same minima as full (max |cm| diff)"
    )
    print(head)
    print("-" * len(head))
    for name, a, b, ra, rb, target, base_rows in cases:
        sa, sb = match.side(a, a.fps), match.side(b, a.fps)
        rows = match._frames(sa, ra, "A", "A")
        cols = match._frames(sb, rb, "B", "B")
        pairs = len(rows) * len(cols)
        runs = 3 if pairs > 1e8 else (args.runs if pairs > 1e6 else 4 * args.runs)
        match.compute(a, b, ra, rb)  # warm
        t, r = median_time(lambda a=a, b=b, ra=ra, rb=rb: match.compute(a, b, ra, rb), runs)
        br = rows if base_rows is None else rows[:base_rows]
        tb, _ = median_time(lambda sa=sa, sb=sb, br=br, cols=cols: baseline(sa, sb, br, cols), 1 if base_rows else runs)
        tb *= len(rows) / len(br)  # the 2-minute row: its baseline timed on 1500 rows
        full = match.compute(a, b, ra, rb, work=np.inf)
        same = [(m.a_out, m.b_in) for m in r.matches] == [(m.a_out, m.b_in) for m in full.matches]
        diff = max((abs(m.distance_cm - n.distance_cm) for m, n in zip(r.matches, full.matches)), default=0.0)
        print(
            f"{name:34} {pairs:>11,} {r.stride:>6} {t:9.4f} {pairs / t / 1e6:9.1f} {tb:10.4f} {tb / t:8.1f} "
            f"{target:8.3f} {'yes' if t <= target else 'NO':>4}  {'yes' if same else 'NO'} ({diff:.1e})"
        )
    w = joint_weights(cmu.skeleton)
    print(f"\nwindows: {match.side(cmu, cmu.fps).k} frames at 120 fps, {int((w > 0).sum())} joints weighted (CMU)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
