"""Skeleton: joint names, parents, rest offsets and the channel layout of each joint."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

POSITION_CHANNELS = ("Xposition", "Yposition", "Zposition")
ROTATION_CHANNELS = ("Xrotation", "Yrotation", "Zrotation")
CHANNEL_NAMES = POSITION_CHANNELS + ROTATION_CHANNELS


def channel_layout_problem(channels) -> str | None:
    """What is wrong with a joint's channel layout, or None: each name one of CHANNEL_NAMES,
    none twice, 0 or 3 rotations (the rules of the BVH reader and of a .seamz header)."""
    for i, c in enumerate(channels):
        if c not in CHANNEL_NAMES:
            return f"unknown channel {c!r}; expected one of {', '.join(CHANNEL_NAMES)}"
        if c in channels[:i]:
            return f"channel {c} listed twice"
    n_rot = sum(c.endswith("rotation") for c in channels)
    return None if n_rot in (0, 3) else f"expected 0 or 3 rotation channels, got {n_rot}"


@dataclass(eq=False)
class Skeleton:
    """Joints ordered parents first (parents[j] < j; a root has -1).

    `channels[j]` is the joint's BVH channel layout in file order, e.g.
    ('Xposition', 'Yposition', 'Zposition', 'Zrotation', 'Xrotation', 'Yrotation').
    End sites are joints without channels and without children.
    `rest_rotations` is the parent-local rotation of the rest pose (identity for BVH).
    """

    names: list[str]
    parents: np.ndarray  # anything array-like of ints at construction
    offsets: np.ndarray
    channels: Sequence[tuple[str, ...]]
    rest_rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (J, 4); none: identity
    _levels: list[np.ndarray] | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.parents = np.asarray(self.parents, dtype=np.int64)
        self.offsets = np.asarray(self.offsets, dtype=float).reshape(-1, 3)
        self.channels = [tuple(c) for c in self.channels]
        n = len(self.names)
        if not (len(self.parents) == len(self.offsets) == len(self.channels) == n):
            raise ValueError("names, parents, offsets and channels must have one entry per joint")
        if np.any(self.parents >= np.arange(n)) or np.any(self.parents < -1):
            raise ValueError("joints must be ordered parents first")
        if self.rest_rotations is None or np.size(self.rest_rotations) == 0:
            self.rest_rotations = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
        self.rest_rotations = np.asarray(self.rest_rotations, dtype=float).reshape(n, 4)

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def children(self, j: int) -> list[int]:
        return [int(c) for c in np.flatnonzero(self.parents == j)]

    @property
    def roots(self) -> list[int]:
        return [int(r) for r in np.flatnonzero(self.parents == -1)]

    def has_rotation(self, j: int) -> bool:
        return any(c.endswith("rotation") for c in self.channels[j])

    def has_translation(self, j: int) -> bool:
        return any(c.endswith("position") for c in self.channels[j])

    def rotation_order(self, j: int) -> str | None:
        """Intrinsic order of the joint's rotation channels, e.g. 'ZXY', or None."""
        order = "".join(c[0] for c in self.channels[j] if c.endswith("rotation"))
        return order or None

    @property
    def rotated_joints(self) -> np.ndarray:
        return np.array([j for j in range(self.n_joints) if self.has_rotation(j)], dtype=np.int64)

    @property
    def translated_joints(self) -> np.ndarray:
        return np.array([j for j in range(self.n_joints) if self.has_translation(j)], dtype=np.int64)

    @property
    def end_sites(self) -> np.ndarray:
        has_child = np.zeros(self.n_joints, bool)
        has_child[self.parents[self.parents >= 0]] = True
        return np.array([j for j in range(self.n_joints) if not self.channels[j] and not has_child[j]], dtype=np.int64)

    @property
    def n_channels(self) -> int:
        return sum(len(c) for c in self.channels)

    @property
    def depth(self) -> np.ndarray:
        d = np.zeros(self.n_joints, dtype=np.int64)
        for j in range(self.n_joints):
            if self.parents[j] >= 0:
                d[j] = d[self.parents[j]] + 1
        return d

    @property
    def levels(self) -> list[np.ndarray]:
        """Joints grouped by depth: every joint's parent is in an earlier group."""
        if self._levels is None:
            d = self.depth
            self._levels = [np.flatnonzero(d == k) for k in range(int(d.max()) + 1)] if len(d) else []
        return self._levels

    def chain(self, tip: int, base: int | None = None) -> list[int]:
        """Joints from `base` (default: the root) down to `tip`, both included."""
        out = [tip]
        while out[-1] != base and self.parents[out[-1]] >= 0:
            out.append(int(self.parents[out[-1]]))
        if base is not None and out[-1] != base:
            raise ValueError(f"{self.names[base]} is not an ancestor of {self.names[tip]}")
        return out[::-1]
