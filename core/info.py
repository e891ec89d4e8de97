"""What `seam info` reports about a clip: one dictionary per file."""

from __future__ import annotations

from collections import Counter

import numpy as np

from .clip import Clip, Markers
from .motion_root import motion_root
from .units import clip_height


def describe(motion: Clip | Markers) -> dict:
    d: dict[str, object] = {
        "file": motion.source,
        "name": motion.name,
        "format": motion.format,
        "frames": motion.n_frames,
        "fps": round(motion.display_fps, 6),
        "fps_exact": motion.fps,
        "frame_time": motion.frame_time,
        "duration_s": motion.duration,
        "unit": motion.unit,
        "cm_per_unit": motion.cm_per_unit,
        "notes": list(motion.notes),
    }
    if isinstance(motion, Markers):
        pos = motion.positions
        height = float(np.nanmax(np.ptp(pos[..., 1], axis=1))) if pos.size and not np.isnan(pos[..., 1]).all() else 0.0
        d.update(
            {
                "markers": motion.n_joints,
                "joints": motion.n_joints,
                "missing_values": int(np.isnan(pos).sum()),
                "height_units": height,
                "height_cm": height * motion.cm_per_unit,
                "rotation_orders": {},
            }
        )
        return d
    sk = motion.skeleton
    root = motion_root(motion)
    orders = Counter(o for o in (sk.rotation_order(j) for j in range(sk.n_joints)) if o)
    height = clip_height(motion)
    d.update(
        {
            "joints": sk.n_joints,
            "joints_with_channels": int(sum(1 for c in sk.channels if c)),
            "end_sites": int(len(sk.end_sites)),
            "channels": sk.n_channels,
            "roots": [sk.names[r] for r in sk.roots],
            "motion_root": {"joint": root.joint, "name": root.name, "reason": root.reason},
            "height_units": height,
            "height_cm": height * motion.cm_per_unit,
            "rotation_orders": dict(orders),
        }
    )
    return d
