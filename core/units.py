"""Length units of capture files, and a guess of the unit from a skeleton's height."""

from __future__ import annotations

import math

import numpy as np

# name -> metres per file unit. CMU's BVH conversion uses 1 unit = 1/0.45 inch (FORMATS.md).
UNITS = {
    "mm": 0.001,
    "cm": 0.01,
    "inch": 0.0254,
    "CMU": 0.0254 / 0.45,
    "m": 1.0,
}

# the height a person is, for snapping: FORMATS.md says 1.5-2 m
TYPICAL_HEIGHT_M = 1.7


def guess_unit(height_units: float) -> tuple[str, float]:
    """The known unit that makes a skeleton `height_units` tall closest to a person's height."""
    if not (height_units > 0 and math.isfinite(height_units)):
        return "cm", UNITS["cm"]
    name = min(UNITS, key=lambda u: abs(math.log(height_units * UNITS[u] / TYPICAL_HEIGHT_M)))
    return name, UNITS[name]


def unit_from_name(name: str) -> float:
    """Metres per unit for a unit name (case-insensitive; 'in', 'inches' and 'meters' accepted)."""
    key = name.strip().lower()
    aliases = {
        "millimeters": "mm",
        "millimetres": "mm",
        "centimeters": "cm",
        "centimetres": "cm",
        "in": "inch",
        "inches": "inch",
        "meters": "m",
        "metres": "m",
        "cmu": "CMU",
    }
    key = aliases.get(key, key)
    for unit, value in UNITS.items():
        if unit.lower() == key.lower():
            return value
    raise ValueError(f"unknown unit {name!r}; known: {', '.join(UNITS)}")


def clip_height(clip, samples: int = 64) -> float:
    """How tall the figure is, in file units: the largest vertical (Y) extent of the rest
    pose and of up to `samples` frames spread over the clip (some rest poses, LAFAN1's,
    are not standing)."""
    from . import fk

    rest = fk.rest_positions(clip.skeleton)
    best = float(np.ptp(rest[:, 1])) if len(rest) else 0.0
    if clip.n_frames:
        idx = np.unique(np.linspace(0, clip.n_frames - 1, min(samples, clip.n_frames)).astype(int))
        pos = fk.forward(clip.skeleton, clip.rotations[idx], clip.translations[idx])[1]
        best = max(best, float(np.ptp(pos[..., 1], axis=-1).max()))
    return best
