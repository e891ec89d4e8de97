"""Orbit camera: a target on the ground, yaw and pitch around it, a distance and a field
of view. Plain data and numpy matrices (column vectors, OpenGL clip space)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Camera:
    target: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.9, 0.0]))
    yaw: float = 0.0  # radians, 0 = looking along -Z (from +Z towards the origin)
    pitch: float = 0.25  # radians above the horizon
    distance: float = 5.0
    fov: float = 45.0  # degrees, vertical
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

    def view(self) -> np.ndarray:
        eye = self.eye()
        f = self.target - eye
        f /= np.linalg.norm(f)
        r = np.cross(f, [0.0, 1.0, 0.0])
        r /= max(np.linalg.norm(r), 1e-9)
        u = np.cross(r, f)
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

    def dolly(self, amount: float) -> None:
        """Move towards the target (positive) or away; never through it."""
        self.distance = float(np.clip(self.distance - amount, 0.3, 200.0))

    def orbit(self, dyaw: float, dpitch: float) -> None:
        self.yaw = (self.yaw + dyaw) % (2 * math.pi)
        self.pitch = float(np.clip(self.pitch + dpitch, -0.2, 1.5))

    def zoom(self, steps: float) -> None:
        """Change the field of view (the wheel): positive steps zoom in."""
        self.fov = float(np.clip(self.fov * (0.9**steps), 8.0, 90.0))

    def frame_box(self, lo: np.ndarray, hi: np.ndarray, aspect: float = 16 / 9) -> None:
        """Look at the box from a little above and to the side, as close as lets all of it in."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        center = (lo + hi) / 2
        ext = np.maximum(hi - lo, 0.2)
        self.target = center.copy()
        self.fov, self.pitch, self.yaw = 45.0, 0.22, 0.35
        tan_v = math.tan(math.radians(self.fov) / 2)
        tan_h = tan_v * max(aspect, 0.2)
        # the box's half sizes seen from the camera's side: width across, height up
        across = abs(math.cos(self.yaw)) * ext[0] + abs(math.sin(self.yaw)) * ext[2]
        depth = abs(math.sin(self.yaw)) * ext[0] + abs(math.cos(self.yaw)) * ext[2]
        need = max(0.5 * ext[1] / tan_v, 0.5 * across / tan_h)
        self.distance = float(need * 1.15 + depth / 2)
