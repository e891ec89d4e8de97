"""The follow camera: keeps the selected actors' current poses framed as they travel.

The user chooses the angle (yaw, pitch) and the lens (field of view); following moves the
camera's target and distance only. The poses are framed by a vertical cylinder around
them (turning on the spot or swinging an arm does not make the camera breathe), at most
FILL of the view's height and width as seen with the reference lens, so that the wheel
(field of view) still zooms. The target's ground position eases in GROUND_TAU seconds, its
height and the distance in DEPTH_TAU: a step keeps the dancer centred, a jump or a wider
pose changes the shot gently. A pan (W A S D, Shift+drag) pauses following until C or F.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .render.camera import DEFAULT_FOV, Camera

FILL = 0.55
GROUND_TAU = 0.1
DEPTH_TAU = 0.5
MIN_RADIUS = 0.3  # m: the cylinder around a pose is at least this wide (a pose seen edge on)
MIN_HEIGHT = 0.5  # m: and this tall
MIN_DISTANCE = 0.8
RING = np.linspace(0.0, 2 * math.pi, 12, endpoint=False)


@dataclass
class Follow:
    on: bool = True  # the user's choice (C, View > Follow, the viewport's toolbar)
    paused: bool = False  # a pan holds the camera where the user put it, until C or F
    scale: float = 1.0  # the distance over the framed one (Up/Down while following)
    moving: bool = False  # the camera moved last frame (the editor does not idle then)

    @property
    def active(self) -> bool:
        return self.on and not self.paused


def cylinder_points(points: np.ndarray) -> np.ndarray | None:
    """(24, 3) points on the vertical cylinder around `points` (N, 3), NaN rows ignored."""
    p = points[np.isfinite(points).all(axis=1)]
    if not len(p):
        return None
    lo, hi = p.min(axis=0), p.max(axis=0)
    c = (lo + hi) / 2
    r = max(float(np.max(np.hypot(p[:, 0] - c[0], p[:, 2] - c[2]))), MIN_RADIUS)
    half = max(hi[1] - lo[1], MIN_HEIGHT) / 2
    ring = np.c_[c[0] + r * np.cos(RING), np.zeros(len(RING)), c[2] + r * np.sin(RING)]
    bottom, top = ring.copy(), ring.copy()
    bottom[:, 1], top[:, 1] = c[1] - half, c[1] + half
    return np.concatenate([bottom, top])


def framing(cam: Camera, points: np.ndarray, aspect: float, fill: float = FILL) -> tuple[np.ndarray, float] | None:
    """Target and distance at which `points` take at most `fill` of the view from the
    camera's yaw and pitch, with the reference lens; None without a finite point."""
    shell = cylinder_points(points)
    if shell is None:
        return None
    target = (shell.min(axis=0) + shell.max(axis=0)) / 2
    right, up, fwd = cam.axes()
    rel = shell - target
    x, y, z = rel @ right, rel @ up, rel @ fwd  # z: further from the eye
    tan_v = math.tan(math.radians(DEFAULT_FOV) / 2) * fill
    tan_h = tan_v * max(aspect, 0.1)
    # a point at depth (distance + z) is inside when |x| <= (distance + z) tan_h, same for y
    need = float(np.max(np.maximum(np.abs(x) / tan_h, np.abs(y) / tan_v) - z))
    return target, max(need, MIN_DISTANCE)


def frame(follow: Follow, cam: Camera, points: np.ndarray, aspect: float) -> bool:
    """Frame `points` now (F): the reference lens, no easing; following resumes."""
    shot = framing(cam, points, aspect)
    follow.paused, follow.scale = False, 1.0
    if shot is None:
        return False
    cam.fov = DEFAULT_FOV
    cam.target, cam.distance = shot[0].copy(), shot[1]
    return True


def update(follow: Follow, cam: Camera, points: np.ndarray, aspect: float, dt: float) -> None:
    """Ease the camera towards the framing of `points` (one frame of `dt` seconds)."""
    follow.moving = False
    if not follow.active:
        return
    shot = framing(cam, points, aspect)
    if shot is None:
        return
    target, distance = shot
    dt = max(dt, 0.0)
    a_ground = 1.0 - math.exp(-dt / GROUND_TAU)
    a_depth = 1.0 - math.exp(-dt / DEPTH_TAU)
    new = cam.target.astype(float).copy()
    new[[0, 2]] += (target[[0, 2]] - new[[0, 2]]) * a_ground
    new[1] += (target[1] - new[1]) * a_depth
    new_distance = cam.distance + (distance * follow.scale - cam.distance) * a_depth
    follow.moving = bool(np.abs(new - cam.target).max() > 1e-4 or abs(new_distance - cam.distance) > 1e-4)
    cam.target, cam.distance = new, float(new_distance)
