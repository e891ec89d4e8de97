"""The windows a learned in-betweening model sees: sizes in seconds, the joints it moves, the
canonical frame, and the training windows sampled from a database group.

A window is CONTEXT frames (known), n missing frames, and the target frame (known). Its
canonical frame is made of known frames only, as inference has them: the root's ground
position at the last context frame goes to the origin and the root's facing there (its
`facing` axis projected on the ground, as the LAFAN1 protocol turns a window) to +X.

The model works on the lifted skeleton (core.motion_root): a static reference chain above
the hips is set aside and the body joint is the root; End Sites are not moved.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import fk, motion_root, quat
from ..skeleton import Skeleton
from ..transition.features import Body
from ..transition.protocol import ground_yaw

CONTEXT_S = 1.0 / 3.0  # known frames before the gap: 10 at 30 fps
MIN_S = 1.0 / 6.0  # the shortest gap trained for: 5 frames at 30 fps
MAX_S = 1.5  # the longest: 45 frames at 30 fps
UP = np.array([0.0, 1.0, 0.0])


def frames(seconds: float, fps: float) -> int:
    return max(1, int(round(seconds * fps)))


@dataclass(frozen=True)
class Sizes:
    """A window's parts in frames at one frame rate."""

    fps: float
    context: int
    min_missing: int
    max_missing: int

    @classmethod
    def at(cls, fps: float, context_s: float = CONTEXT_S, min_s: float = MIN_S, max_s: float = MAX_S) -> Sizes:
        lo, hi = frames(min_s, fps), frames(max_s, fps)
        return cls(float(fps), frames(context_s, fps), min(lo, hi), hi)

    @property
    def tokens(self) -> int:
        """The longest window: context, the most missing frames, the target."""
        return self.context + self.max_missing + 1

    def as_json(self) -> dict:
        f = self.fps
        return {
            "fps": f,
            "frames": {"context": self.context, "min_missing": self.min_missing, "max_missing": self.max_missing},
            "seconds": {
                "context": self.context / f,
                "min_missing": self.min_missing / f,
                "max_missing": self.max_missing / f,
            },
        }


def model_joints(skeleton: Skeleton) -> np.ndarray:
    """The joints a model moves: the body's (not the reference chain), End Sites left out."""
    ends = set(int(e) for e in skeleton.end_sites)
    return np.array([j for j in motion_root.body_joints(skeleton) if j not in ends], np.int64)


def facing_axis(skeleton: Skeleton, root_rotations: np.ndarray) -> np.ndarray:
    """The root-local axis (3,) that points where the body faces: across the thighs (their
    rest positions) crossed with the root's mean up direction over `root_rotations` (N, 4),
    the body joint's world rotations; without two legs, the root's most level axis."""
    up = quat.mul_vec(quat.inv(root_rotations), UP).mean(axis=0)
    up /= max(float(np.linalg.norm(up)), 1e-12)
    body = Body.of(skeleton)
    m = motion_root.body_joint(skeleton)
    if body.hips is not None:
        lifted = motion_root.lifted_skeleton(skeleton)
        rest = fk.rest_positions(lifted)
        across = quat.mul_vec(quat.inv(lifted.rest_rotations[m]), rest[body.hips[0]] - rest[body.hips[1]])
        fwd = np.cross(across, up)
        n = float(np.linalg.norm(fwd))
        if n > 1e-6:
            return fwd / n
    level = [float(np.abs(quat.mul_vec(root_rotations, a)[:, 1]).mean()) for a in np.eye(3)]
    return np.eye(3)[int(np.argmin(level))]


@dataclass(frozen=True)
class Rig:
    """What of a skeleton a model sees: its lifted skeleton, the joints it moves (the body
    joint first) and their parents among them, and the root's facing axis."""

    skeleton: Skeleton
    facing: np.ndarray

    @cached_property
    def lifted(self) -> Skeleton:
        return motion_root.lifted_skeleton(self.skeleton)

    @cached_property
    def joints(self) -> np.ndarray:
        return model_joints(self.skeleton)

    @cached_property
    def parents(self) -> np.ndarray:
        """Each model joint's parent as an index into `joints` (-1: a root)."""
        joints = self.joints
        at = {int(j): k for k, j in enumerate(joints)}
        p = self.lifted.parents[joints]
        return np.array([at.get(int(x), -1) if x >= 0 else -1 for x in p], np.int64)

    @cached_property
    def offsets(self) -> np.ndarray:
        return self.lifted.offsets[self.joints]


def positions(rig: Rig, rotations: np.ndarray, root: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (..., Jm, 4) and positions (..., Jm, 3) of model-joint motion: local
    rotations (..., Jm, 4), the root's translation (..., 3), every other joint at its
    offset (as the protocol's global_motion measures)."""
    parents, offsets = rig.parents, rig.offsets
    rot = np.ascontiguousarray(np.moveaxis(rotations, -2, 0))  # joint-major: contiguous rows
    wr = np.empty(rot.shape)
    wp = np.empty(rot.shape[:-1] + (3,))
    for k, p in enumerate(parents):
        if p < 0:
            wr[k] = rot[k]
            wp[k] = root if k == 0 else offsets[k]
        else:
            wr[k] = quat.mul(wr[p], rot[k])
            wp[k] = wp[p] + quat.mul_vec(wr[p], offsets[k])
    return np.moveaxis(wr, 0, -2), np.moveaxis(wp, 0, -2)


def canonical_frame(rig: Rig, root_rotation: np.ndarray, root_position: np.ndarray):
    """The yaws (..., 4) and ground origins (..., 3) of windows whose last context frame's
    root is `root_rotation` (..., 4) at `root_position` (..., 3)."""
    yaw = ground_yaw(quat.mul_vec(root_rotation, rig.facing))
    return yaw, root_position * np.array([1.0, 0.0, 1.0])


def to_canonical(yaw, origin, root_rotations, root_positions):
    """Root rotations (B, T, 4) and positions (B, T, 3) seen in the frames (B, 4), (B, 3)."""
    inv = quat.inv(yaw)[:, None]
    return quat.mul(inv, root_rotations), quat.mul_vec(inv, root_positions - origin[:, None])


def from_canonical(yaw, origin, root_rotations, root_positions):
    """to_canonical undone."""
    q = yaw[:, None]
    return quat.mul(q, root_rotations), quat.mul_vec(q, root_positions) + origin[:, None]


@dataclass
class Source:
    """The training frames of one group: model-joint local rotations (N, Jm, 4) of the
    lifted motion, sign-continuous within each clip, and the root's translation (N, 3),
    float32; clip k is frames starts[k] .. starts[k] + lengths[k]."""

    rig: Rig
    fps: float
    rotations: np.ndarray
    roots: np.ndarray
    starts: np.ndarray
    lengths: np.ndarray
    names: list[str]

    @classmethod
    def of_group(cls, group) -> Source:
        """The frames of a database group (core.transition.database.Group), mirrors included."""
        sk = group.skeleton
        joints = model_joints(sk)
        m = motion_root.body_joint(sk)
        rots, roots, lengths, names = [], [], [], []
        for i in range(group.n_clips):
            clip = group.clip(i)
            r, t = motion_root.lift_motion(sk, clip.rotations, clip.translations)
            rots.append(quat.unroll(r[:, joints], axis=0).astype(np.float32))
            roots.append(t[:, m].astype(np.float32))
            lengths.append(clip.n_frames)
            names.append(clip.name)
        rot = np.concatenate(rots)
        lengths_a = np.array(lengths, np.int64)
        rig = Rig(sk, facing_axis(sk, rot[:, 0].astype(float)))
        starts = np.r_[0, np.cumsum(lengths_a)[:-1]].astype(np.int64)
        return cls(rig, float(group.fps), rot, np.concatenate(roots), starts, lengths_a, names)

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    def digest(self) -> str:
        """A hash of the training frames (what the same data gives the same model of)."""
        h = hashlib.sha256()
        for a in (self.rotations, self.roots, self.lengths, np.array([self.fps])):
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()[:32]

    def sample(self, rng: np.random.Generator, batch: int, sizes: Sizes, by_length: bool = False):
        """`batch` canonical windows of random length: local rotations (B, T, Jm, 4), root
        positions (B, T, 3) (T = sizes.tokens; frames after the target repeat it) and the
        missing frames of each (B,). Clips too short for the shortest window are not used.
        The gap lengths are uniform, or with `by_length` as likely as they are long (a
        gap of 45 frames nine times as likely as one of 5)."""
        C = sizes.context
        room = self.lengths - (C + sizes.min_missing + 1) + 1
        if not (room > 0).any():
            raise ValueError(
                f"no clip is long enough for a training window ({C + sizes.min_missing + 1} frames at {self.fps:g} fps)"
            )
        w = np.maximum(room, 0).astype(float)
        k = rng.choice(len(w), size=batch, p=w / w.sum())
        most = np.minimum(sizes.max_missing, self.lengths[k] - C - 1)
        if by_length:
            lo = sizes.min_missing
            cum = np.cumsum(np.arange(lo, sizes.max_missing + 1, dtype=float))
            n = lo + np.searchsorted(cum, rng.random(batch) * cum[most - lo], side="right")
        else:
            n = rng.integers(sizes.min_missing, most + 1)
        s = rng.integers(0, self.lengths[k] - (C + n + 1) + 1)
        t = np.minimum(np.arange(sizes.tokens)[None], (C + n)[:, None])
        idx = (self.starts[k] + s)[:, None] + t
        rot = self.rotations[idx].astype(float)
        root = self.roots[idx].astype(float)
        yaw, origin = canonical_frame(self.rig, rot[:, C - 1, 0], root[:, C - 1])
        rot[:, :, 0], root = to_canonical(yaw, origin, rot[:, :, 0], root)
        return rot, root, n
