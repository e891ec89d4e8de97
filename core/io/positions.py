"""World joint positions for other tools: .npy (frames x joints x 3) and .csv."""

from __future__ import annotations

import csv
import io

import numpy as np

from .. import fk
from ..clip import Clip, Markers
from .atomic import atomic_open


def world_positions(motion: Clip | Markers) -> np.ndarray:
    """(F, J, 3) float64 world positions, joints in file order (End Sites included), file units."""
    if isinstance(motion, Markers):
        return np.asarray(motion.positions, dtype=np.float64)
    return fk.positions(motion)


def point_names(motion: Clip | Markers) -> list[str]:
    return list(motion.names) if isinstance(motion, Markers) else list(motion.skeleton.names)


def save_npy(motion: Clip | Markers, path) -> None:
    pos = world_positions(motion)
    with atomic_open(path, "wb") as f:
        np.save(f, pos)


def save_csv(motion: Clip | Markers, path) -> None:
    """One row per frame: frame,time,<joint>.x,<joint>.y,<joint>.z,..."""
    pos = world_positions(motion)
    F, J = pos.shape[:2]
    head = io.StringIO()
    cols = ["frame", "time"] + [f"{n}.{a}" for n in point_names(motion) for a in "xyz"]
    csv.writer(head, lineterminator="\n").writerow(cols)
    table = np.empty((F, 2 + 3 * J))
    table[:, 0] = np.arange(F)
    table[:, 1] = np.arange(F) * motion.frame_time
    table[:, 2:] = pos.reshape(F, 3 * J)
    with atomic_open(path, "w", newline="\n", encoding="utf-8") as f:
        f.write(head.getvalue())
        fmt = ["%d", "%.9g"] + ["%.9g"] * (3 * J)
        np.savetxt(f, table, fmt=fmt, delimiter=",")
