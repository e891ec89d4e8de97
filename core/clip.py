"""Clip (a skeleton's motion) and Markers (points without a skeleton)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .skeleton import Skeleton

COMMON_RATES = (24.0, 25.0, 29.97, 30.0, 48.0, 50.0, 59.94, 60.0, 90.0, 100.0, 120.0, 240.0, 250.0)


def nearest_common_rate(fps: float) -> float:
    """The common frame rate within 0.1% of fps, or fps itself (120.005 shows as 120)."""
    best = min(COMMON_RATES, key=lambda r: abs(r - fps))
    return best if abs(best - fps) <= 1e-3 * fps else fps


@dataclass(eq=False)  # clips are compared by identity: their arrays have no single truth value
class Clip:
    """Parent-local motion: rotations (F, J, 4) in (w, x, y, z) and translations (F, J, 3).

    Joints without translation channels carry their rest offset in every frame.
    `frame_time` is the exact value read from the file (kept for writing back).
    """

    skeleton: Skeleton
    rotations: np.ndarray
    translations: np.ndarray
    frame_time: float
    name: str = ""
    source: str | None = None
    format: str = ""
    unit: str = "cm"
    meters_per_unit: float = 0.01
    notes: list[str] = field(default_factory=list)

    def __post_init__(self):
        F, J = self.rotations.shape[:2]
        if self.rotations.shape != (F, J, 4) or self.translations.shape != (F, J, 3):
            raise ValueError(
                f"rotations must be (F, J, 4) and translations (F, J, 3), got "
                f"{self.rotations.shape} and {self.translations.shape}"
            )
        if J != self.skeleton.n_joints:
            raise ValueError(f"clip has {J} joints, skeleton {self.skeleton.n_joints}")
        if not self.frame_time > 0:
            raise ValueError("frame time must be positive")

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def n_joints(self) -> int:
        return self.rotations.shape[1]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def display_fps(self) -> float:
        return nearest_common_rate(self.fps)

    @property
    def duration(self) -> float:
        """Seconds covered by the frames: n_frames * frame_time."""
        return self.n_frames * self.frame_time

    @property
    def cm_per_unit(self) -> float:
        return self.meters_per_unit * 100.0

    def with_motion(self, rotations: np.ndarray, translations: np.ndarray, **changes) -> Clip:
        """A clip on the same skeleton with other motion (same frame time unless changed)."""
        return replace(self, rotations=rotations, translations=translations, notes=list(self.notes), **changes)

    def slice(self, start: int, stop: int) -> Clip:
        return self.with_motion(self.rotations[start:stop].copy(), self.translations[start:stop].copy())


@dataclass(eq=False)
class Markers:
    """Marker trajectories: positions (F, M, 3), NaN where a marker is missing."""

    names: list[str]
    positions: np.ndarray
    frame_time: float
    name: str = ""
    source: str | None = None
    format: str = "trc"
    unit: str = "mm"
    meters_per_unit: float = 0.001
    frame_numbers: np.ndarray | None = None
    times: np.ndarray | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        return self.positions.shape[0]

    @property
    def n_joints(self) -> int:
        return self.positions.shape[1]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def display_fps(self) -> float:
        return nearest_common_rate(self.fps)

    @property
    def duration(self) -> float:
        return self.n_frames * self.frame_time

    @property
    def cm_per_unit(self) -> float:
        return self.meters_per_unit * 100.0
