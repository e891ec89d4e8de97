"""Runs of consecutive indices: a sorted index list as slices, so that copying whole joints
between arrays is a few slice assignments instead of one fancy-indexed one (several times
slower on per-frame arrays); and the runs of True of a mask along frames (contacts, held
frames, flights)."""

from __future__ import annotations

import numpy as np


def true_runs(mask) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a 1-d mask."""
    d = np.diff(np.r_[0, np.asarray(mask).astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def longest_true_run(mask) -> tuple[int, int]:
    """[start, stop) of the longest run of True ((0, 0) where there is none)."""
    return max(true_runs(mask), key=lambda r: r[1] - r[0], default=(0, 0))


def runs(idx) -> list[tuple[int, int, int]]:
    """Consecutive runs of sorted indices as (first, stop, position in idx)."""
    out = []
    i = 0
    while i < len(idx):
        k = i
        while k + 1 < len(idx) and idx[k + 1] == idx[k] + 1:
            k += 1
        out.append((int(idx[i]), int(idx[k]) + 1, i))
        i = k + 1
    return out
