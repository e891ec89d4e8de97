"""Runs of consecutive indices: a sorted index list as slices, so that copying whole joints
between arrays is a few slice assignments instead of one fancy-indexed one (several times
slower on per-frame arrays)."""

from __future__ import annotations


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
