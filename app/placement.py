"""Where a motion stands: its start on the ground and its floor, in file units (the
editor's placement of an actor, and the Match view's preview poses)."""

from __future__ import annotations

import numpy as np

from core import fk
from core.clip import Markers
from core.motion_root import body_joints


def placement(motion) -> np.ndarray:
    """File-unit origin of a motion: its start on the ground (x, z of the first frame's
    root or centroid) and its floor height (the lowest point over the clip, sampled)."""
    n = motion.n_frames
    idx = np.unique(np.linspace(0, n - 1, min(n, 120)).astype(int))
    if isinstance(motion, Markers):
        pos = motion.positions[idx]
    else:
        pos = fk.forward(motion.skeleton, motion.rotations[idx], motion.translations[idx])[1]
        pos = pos[:, body_joints(motion.skeleton)]
    with np.errstate(all="ignore"):
        start = np.nanmean(pos[0], axis=0)
        floor = np.nanpercentile(np.nanmin(pos[..., 1], axis=1), 2)
    origin = np.array([start[0], floor, start[2]])
    return np.nan_to_num(origin)
