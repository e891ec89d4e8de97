"""Where a body faces, and the cheap pose features of the search's k-d tree prefilter.

A feature vector describes one frame as the distance does, but in a few numbers: the
root's height, a few joints (feet, hands, head) relative to the root in the body's own
heading frame, and the velocities of the root and the feet in that frame. Like the
distance, it does not change when a clip is turned about the vertical or slid on the
ground. "out" features take velocities from the frame before (the end of a clip A that
a transition leaves), "in" features from the frame after (the start of a clip B).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contact import find_limbs
from ..motion_root import body_joint
from ..skeleton import Skeleton

UP = np.array([0.0, 1.0, 0.0])
POSITION_SHARE = 1.0  # weight of the pose part of a feature vector
VELOCITY_SHARE = 0.6  # weight of its velocity part, each in units of the group's spread


@dataclass
class Body:
    """The joints the heading and the features are read from."""

    root: int
    hips: tuple[int, int] | None  # the two thigh joints (left, right), for the heading
    feet: list[int]
    points: list[int]  # joints whose position is a feature

    @property
    def n_pose(self) -> int:
        """How many of a feature vector's numbers describe the pose (the rest: velocities)."""
        return 1 + 3 * len(self.points)

    @classmethod
    def of(cls, skeleton: Skeleton) -> Body:
        limbs = find_limbs(skeleton)
        root = body_joint(skeleton)  # not a static reference joint above the hips
        feet = [limbs.foot[s] for s in ("L", "R") if s in limbs.foot]
        hips = None
        if len(feet) == 2:
            thighs = []
            for f in feet:
                chain = skeleton.chain(f)
                thighs.append(chain[-3] if len(chain) >= 3 else chain[0])
            if thighs[0] != thighs[1]:
                hips = (thighs[0], thighs[1])
        hands = [limbs.hand[s] for s in ("L", "R") if s in limbs.hand]
        depth = skeleton.depth
        head = [
            j
            for j, n in enumerate(skeleton.names)
            if "head" in n.lower() and j not in set(int(e) for e in skeleton.end_sites)
        ]
        points = feet + hands + head[:1]
        if len(points) < 3:  # no names to go by: the deepest joints stand for the limbs
            order = np.argsort(-depth, kind="stable")
            points = [int(j) for j in order[:5] if j != root]
        return cls(root, hips, feet, points)


def heading(positions: np.ndarray, body: Body, root_rotations: np.ndarray | None = None) -> np.ndarray:
    """Per frame, the angle (radians) about +Y that turns +Z onto the way the body faces:
    perpendicular to the line between the thighs on the ground, or, without legs, the
    root's own Z axis."""
    if body.hips is not None:
        across = positions[..., body.hips[0], :] - positions[..., body.hips[1], :]
        fwd = np.cross(across, UP)
    elif root_rotations is not None:
        from .. import quat

        fwd = quat.mul_vec(root_rotations, np.array([0.0, 0.0, 1.0]))
    else:
        fwd = np.broadcast_to(np.array([0.0, 0.0, 1.0]), positions.shape[:-2] + (3,))
    return np.arctan2(fwd[..., 0], fwd[..., 2])


def to_heading_frame(v: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Vectors (..., n, 3) turned by -psi (...,): in the body's frame, forward along +Z."""
    c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
    out = np.empty(v.shape)
    out[..., 0] = c * v[..., 0] - s * v[..., 2]
    out[..., 1] = v[..., 1]
    out[..., 2] = s * v[..., 0] + c * v[..., 2]
    return out


def raw(
    positions: np.ndarray, psi: np.ndarray, body: Body, fps: float, side: str, starts: np.ndarray | None = None
) -> np.ndarray:
    """Unscaled feature vectors (N, d) of frames (N, J, 3) in cm. `side` 'out' takes each
    velocity from the frame before, 'in' from the frame after; `starts` (N,) marks the
    first frame of each clip (a velocity never crosses from one clip into another)."""
    N = positions.shape[0]
    root = positions[:, body.root]
    rel = to_heading_frame(positions[:, body.points] - root[:, None], psi)
    vel_pts = [body.root] + body.feet
    p = positions[:, vel_pts]
    d = np.zeros_like(p)
    if N > 1:
        step = (p[1:] - p[:-1]) * fps
        if side == "out":
            d[1:] = step
            d[0] = step[0]
        else:
            d[:-1] = step
            d[-1] = step[-1]
        if starts is not None:  # at clip boundaries use the clip's own neighbour
            first = np.flatnonzero(starts)
            last = np.r_[first[1:] - 1, N - 1]
            if side == "out":
                ok = first + 1 < N
                d[first[ok]] = d[first[ok] + 1]
            else:
                ok = last - 1 >= 0
                d[last[ok]] = d[last[ok] - 1]
    vel = to_heading_frame(d, psi)
    return np.concatenate([root[:, 1:2], rel.reshape(N, -1), vel.reshape(N, -1)], axis=1)


@dataclass
class Scaling:
    """Per-dimension divisors making the pose part and the velocity part comparable."""

    divisor: np.ndarray

    @classmethod
    def fit(cls, features: np.ndarray, body: Body) -> Scaling:
        n_pos = body.n_pose
        pos_sd = max(float(features[:, :n_pos].std(axis=0).mean()), 1e-6)
        vel_sd = max(float(features[:, n_pos:].std(axis=0).mean()), 1e-6)
        div = np.empty(features.shape[1])
        div[:n_pos] = pos_sd / POSITION_SHARE
        div[n_pos:] = vel_sd / VELOCITY_SHARE
        return cls(div)

    def __call__(self, features: np.ndarray) -> np.ndarray:
        return features / self.divisor
