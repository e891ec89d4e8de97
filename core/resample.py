"""Poses between frames: slerp of local rotations and lerp of translations at fractional
frame indices. Time-warping a piece of motion and changing a clip's frame rate are both
sampling at other times."""

from __future__ import annotations

import numpy as np

from . import quat
from .clip import Clip


def sample(rotations: np.ndarray, translations: np.ndarray, times: np.ndarray):
    """Local rotations (M, J, 4) and translations (M, J', 3) at fractional frame indices
    `times` (M,), clamped to the frames there are."""
    F = rotations.shape[0]
    t = np.clip(np.asarray(times, float), 0.0, F - 1)
    i0 = np.minimum(np.floor(t).astype(np.int64), F - 1)
    i1 = np.minimum(i0 + 1, F - 1)
    u = (t - i0)[:, None]
    rot = quat.slerp(rotations[i0], rotations[i1], u)
    tr = translations[i0] + (translations[i1] - translations[i0]) * u[..., None]
    return rot, tr


def resample(clip: Clip, fps: float) -> Clip:
    """The clip at another frame rate, covering the same time."""
    if abs(fps - clip.fps) <= 1e-6 * fps:
        return clip
    n = max(1, int(round((clip.n_frames - 1) * fps / clip.fps)) + 1)
    times = np.arange(n) * (clip.fps / fps)
    rot, tr = sample(quat.unroll(clip.rotations), clip.translations, times)
    return clip.with_motion(rot, tr, frame_time=1.0 / fps)
