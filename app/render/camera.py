"""Orbit camera: a target, yaw and pitch around it, a distance and a field of view.
Plain data and numpy matrices (column vectors, OpenGL clip space)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

DEFAULT_FOV = 45.0  # degrees, vertical
TOP_PITCH = math.pi / 2 - 1e-3  # straight down, less a hair: the view keeps a "right"
# named views (numpad 1, 3, 7, and Ctrl for the opposite side): yaw, pitch
VIEWS = {
    "front": (0.0, 0.0),  # from +Z, where BVH figures face
    "back": (math.pi, 0.0),
    "side": (math.pi / 2, 0.0),  # from +X
    "other side": (-math.pi / 2, 0.0),
    "top": (0.0, TOP_PITCH),
}


@dataclass
class Camera:
    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.9, 0.0]))
    yaw: float = 0.35  # radians, 0 = looking along -Z (from +Z towards the origin)
    pitch: float = 0.22  # radians above the horizon
    distance: float = 5.0
    fov: float = DEFAULT_FOV
    near: float = 0.05
    far: float = 500.0

    def eye(self) -> np.ndarray:
        cp = math.cos(self.pitch)
        d = np.array([math.sin(self.yaw) * cp, math.sin(self.pitch), math.cos(self.yaw) * cp])
        return self.target + d * self.distance

    def forward_ground(self) -> np.ndarray:
        """Unit vector on the ground pointing away from the camera."""
        return np.array([-math.sin(self.yaw), 0.0, -math.cos(self.yaw)])

    def right_ground(self) -> np.ndarray:
        f = self.forward_ground()
        return np.array([-f[2], 0.0, f[0]])

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The camera's right, up and forward (from the eye to the target) unit vectors."""
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        f = -np.array([math.sin(self.yaw) * cp, sp, math.cos(self.yaw) * cp])
        r = np.array([math.cos(self.yaw), 0.0, -math.sin(self.yaw)])
        return r, np.cross(r, f), f

    def view(self) -> np.ndarray:
        eye = self.eye()
        r, u, f = self.axes()
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = r, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection(self, aspect: float) -> np.ndarray:
        t = 1.0 / math.tan(math.radians(self.fov) / 2)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = t / max(aspect, 1e-6)
        m[1, 1] = t
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2 * f * n / (n - f)
        m[3, 2] = -1.0
        return m

    def view_projection(self, aspect: float) -> np.ndarray:
        return self.projection(aspect) @ self.view()

    def project(self, points: np.ndarray, width: float, height: float) -> tuple[np.ndarray, np.ndarray]:
        """Pixel coordinates (N, 2) of world points (top-left origin) and which are in front."""
        vp = self.view_projection(width / max(height, 1))
        h = np.c_[points, np.ones(len(points))] @ vp.T
        w = h[:, 3]
        front = w > 1e-6
        ndc = h[:, :2] / np.where(front, w, 1.0)[:, None]
        px = np.c_[(ndc[:, 0] + 1) * 0.5 * width, (1 - ndc[:, 1]) * 0.5 * height]
        return px, front

    # --- moves ---------------------------------------------------------------------------

    def pan(self, forward: float, right: float) -> None:
        self.target = self.target + self.forward_ground() * forward + self.right_ground() * right

    def pan_screen(self, dx: float, dy: float, height: float) -> None:
        """Slide the target in the view's plane by a mouse move of (dx, dy) pixels in a view
        `height` pixels tall: what is under the mouse at the target's depth stays under it."""
        r, u, _ = self.axes()
        metres = 2 * self.distance * math.tan(math.radians(self.fov) / 2) / max(height, 1.0)
        self.target = self.target + (-dx * r + dy * u) * metres

    def dolly(self, amount: float) -> None:
        """Move towards the target (positive) or away; never through it."""
        self.distance = float(np.clip(self.distance - amount, 0.3, 200.0))

    def orbit(self, dyaw: float, dpitch: float) -> None:
        self.yaw = (self.yaw + dyaw) % (2 * math.pi)
        self.pitch = float(np.clip(self.pitch + dpitch, -0.35, TOP_PITCH))

    def set_view(self, name: str) -> None:
        self.yaw, self.pitch = VIEWS[name]

    def zoom(self, steps: float) -> None:
        """Change the field of view (the wheel): positive steps zoom in."""
        self.fov = float(np.clip(self.fov * (0.9**steps), 8.0, 90.0))

    def nearest(self, points: np.ndarray, x: float, y: float, width: float, height: float, radius: float):
        """Index of the point drawn nearest the pixel (x, y), within `radius` pixels, the
        one nearer the eye on a tie; None if there is none."""
        px, front = self.project(points, width, height)
        ok = front & np.isfinite(px).all(axis=1)
        if not ok.any():
            return None
        d = np.where(ok, np.hypot(px[:, 0] - x, px[:, 1] - y), np.inf)
        near = np.flatnonzero(d <= min(d.min() + 2.0, radius))
        if not len(near):
            return None
        depth = np.linalg.norm(points[near] - self.eye(), axis=1)
        return int(near[np.argmin(depth)])

    def edge_arrow(self, point: np.ndarray, width: float, height: float, margin: float = 26.0):
        """Where to point at `point` from the view's edge when it is not in view: the arrow's
        tip (x, y) in pixels, inset by `margin`, and its unit direction; None when in view."""
        px, front = self.project(point[None], width, height)
        x, y = px[0]
        if front[0] and 0 <= x < width and 0 <= y < height:
            return None
        r, u, _ = self.axes()
        v = point - self.eye()
        d = np.array([v @ r, -(v @ u)])  # its side of the view, in pixel axes, in front or behind
        n = float(np.hypot(*d))
        d = np.array([0.0, 1.0]) if n < 1e-9 else d / n
        half = np.array([width / 2 - margin, height / 2 - margin])
        with np.errstate(divide="ignore"):
            s = np.min(np.where(np.abs(d) > 1e-9, half / np.abs(d), np.inf))
        tip = np.array([width / 2, height / 2]) + d * s
        return tip, d
