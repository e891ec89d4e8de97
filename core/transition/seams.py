"""Stage 3 of a join: how the offsets at the seams are spread. Takes the Seams asked for
(the shape, seam lengths, foot alternation and lock) and, for a join through pieces, the
seam distances of the best piece; hands forward the seam lengths (frames) and the curves
the later stages spread offsets with: the share of the A-side and B-side offset left at
each frame (seam_weights), eased ramps, smoothstep and cubic Hermite bases, and the decays
that carry a velocity difference into the transition and let it die out (Bollo 2016).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .distance import cm
from .ends import Legs

SHAPES = ("linear", "smooth", "crossfade", "inertialize")
SEAM_MIN_S, SEAM_S_PER_CM = 0.1, 0.03  # crossfade seam length: this, plus this per cm of D
EASE_S = 0.1  # a linear spread eases in and out over this long


@dataclass(frozen=True)
class Seams:
    """How the transition is blended. `frames`: seam lengths at the A and B side for the
    crossfade (None: from the seam distance)."""

    shape: str = "linear"
    frames: tuple[int | None, int | None] = (None, None)
    foot_alternating: bool = True
    foot_lock: bool = True

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"seam shape is one of {', '.join(SHAPES)}, not {self.shape!r}")


def hermite(u):
    u = np.asarray(u, float)
    u2, u3 = u * u, u * u * u
    return 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2


def smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def eased_ramp(n: int, ease: int) -> np.ndarray:
    """0 at the first of n frames to 1 at the last, at a steady rate but for `ease` frames at
    each end where the rate rises from and falls back to 0 (a trapezoid of speed): linear,
    with no kink where the piece meets A or B."""
    i = np.arange(n, dtype=float)
    last = n - 1
    e = float(min(max(ease, 0), last // 2))
    if e < 1:
        return i / last
    v = np.minimum(1.0, np.minimum(i / e, (last - i) / e))  # speed at each frame
    w = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))])
    return w / w[-1]


def seam_weights(
    n: int, J: int, shape: str, lengths: tuple[int, int], legs: Legs | None, order: dict | None, ease: int = 0
):
    """Share (n, J) of the start offset and of the end offset left at each frame, and the
    same for the roots' positions (n,)."""
    i = np.arange(n, dtype=float)
    last = n - 1
    if shape == "linear":
        w1 = eased_ramp(n, ease)
        w0 = 1.0 - w1
    elif shape == "smooth":
        w1 = smoothstep(i / last)
        w0 = 1.0 - w1
    else:
        l0, l1 = max(lengths[0], 1), max(lengths[1], 1)
        w0 = 1.0 - smoothstep(i / l0)
        w1 = smoothstep((i - (last - l1)) / l1)
    W0 = np.repeat(w0[:, None], J, 1)
    W1 = np.repeat(w1[:, None], J, 1)
    if legs and order:  # foot alternation: the first leg's offsets settle in its half first
        for side, (u0, u1) in order.items():
            js = legs.joints[side]
            s = np.clip((i / last - u0) / (u1 - u0), 0.0, 1.0)
            W0[:, js] = (1.0 - s)[:, None] if shape == "linear" else (1.0 - smoothstep(s))[:, None]
            W1[:, js] = s[:, None] if shape == "linear" else smoothstep(s)[:, None]
    return W0, W1, w0, w1


def quintic_decay(x0, v0, n_frames: int, length: int):
    """Bollo's inertialization: an offset x0 (...) moving at v0 per frame decays to rest over
    `length` frames by a quintic with zero velocity and acceleration at its end; (n, ...)."""
    x0 = np.asarray(x0, float)
    v0 = np.asarray(v0, float)
    # do not overshoot: a velocity towards zero shortens the decay (Bollo 2016)
    toward = (x0 * v0) < 0
    full = float(max(length, 1))
    t1 = np.where(toward, np.minimum(full, np.abs(-5.0 * x0 / np.where(toward, v0, 1.0))), full)
    t1 = np.maximum(t1, 1.0)
    a0 = (-8.0 * v0 * t1 - 20.0 * x0) / (t1 * t1)
    A = -(a0 * t1 * t1 + 6.0 * v0 * t1 + 12.0 * x0) / (2.0 * t1**5)
    B = (3.0 * a0 * t1 * t1 + 16.0 * v0 * t1 + 30.0 * x0) / (2.0 * t1**4)
    C = -(3.0 * a0 * t1 * t1 + 12.0 * v0 * t1 + 20.0 * x0) / (2.0 * t1**3)
    t = np.arange(n_frames, dtype=float).reshape((-1,) + (1,) * x0.ndim)
    x = A * t**5 + B * t**4 + C * t**3 + 0.5 * a0 * t * t + v0 * t + x0
    return np.where(t < t1, x, 0.0)


def decay_from_rest(v0, n_frames: int, length: int):
    """An offset that starts at zero moving at v0 (...) and comes to rest at zero at t1 =
    length: x(t) = v0 t (1 - t / t1)^2, the cubic Hermite's tangent term, then 0; (n, ...).
    It changes the velocity by v0 with the least peak acceleration a C1 curve can, 4 v0 /
    t1: Bollo's quintic from rest, t (1 - t / t1)^4, takes twice that, and on the seams
    bench (bench/seams.py) popped on 12 joins of 36 against this one's 5, while LAFAN1's
    in-betweening figures held. One curve scales every joint's v0."""
    v0 = np.asarray(v0, float)
    t1 = float(max(length, 1))
    t = np.arange(n_frames, dtype=float)
    f = np.where(t < t1, t * (1.0 - t / t1) ** 2, 0.0)
    return f.reshape((-1,) + (1,) * v0.ndim) * v0


def seam_lengths(seams: Seams, piece, fps: float, n: int) -> tuple[int, int]:
    """The crossfade's seam lengths (frames) at the A and B side of a piece of n frames:
    those of `seams`, else SEAM_MIN_S plus SEAM_S_PER_CM per cm of the piece's distance to
    A (cost_a) and to B (cost_b); at least 1 and at most n - 1."""
    seam_frames = []
    for i, side_cost in enumerate(("cost_a", "cost_b")):
        fixed = seams.frames[i]
        d = float(cm(getattr(piece, side_cost)))
        seam_frames.append(int(fixed) if fixed is not None else int(round((SEAM_MIN_S + SEAM_S_PER_CM * d) * fps)))
    return (max(1, min(seam_frames[0], n - 1)), max(1, min(seam_frames[1], n - 1)))


def ease_frames(fps: float, n: int) -> int:
    """Frames a linear spread over n frames eases in and out over (EASE_S, at most an
    eighth of the spread)."""
    return min(int(round(EASE_S * fps)), (n - 1) // 8)
