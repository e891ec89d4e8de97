"""Stage 1 of a join: the ends of A and B. Takes the clips A and B and the cut points (A's
out-point, B's in-point); hands forward an Ends record: the legs (Legs: each side's leg
joints, foot and toe), each foot joint's ground level, and per side whether the foot is
down at A's out-point and at B's in-point. Also the tools every later stage reads A and B
with: world positions, the distance window around a seam, the clips' own velocities at
the cut, rotation vectors, and which joints are fingers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import contact, fk, quat
from ..clip import Clip
from ..resample import sample
from .database import Group

WINDOW_S = 1.0 / 6.0  # the distance window at a seam (5 frames at 30 fps)


# --- small tools ------------------------------------------------------------------------------------


def rotvec(q_from, q_to):
    """r with q_to = q_from exp(r / 2), on the shortest arc (radians, body frame)."""
    return 2.0 * quat.log(quat.canonical(quat.inv_mul(q_from, q_to)))


def from_rotvec(q, r):
    return quat.mul(q, quat.exp(0.5 * r))


def descendants(skeleton, j: int) -> list[int]:
    out = [j]
    for k in range(j + 1, skeleton.n_joints):
        if skeleton.parents[k] in out:
            out.append(k)
    return out


@dataclass
class Legs:
    """Per side ('L', 'R'): the leg's joints (thigh down), its foot and toe."""

    joints: dict
    foot: dict
    toe: dict

    @classmethod
    def of(cls, skeleton) -> Legs:
        limbs = contact.find_limbs(skeleton)
        joints, foot, toe = {}, {}, {}
        for side in ("L", "R"):
            f = limbs.foot.get(side)
            if f is None:
                continue
            chain = skeleton.chain(f)
            thigh = chain[-3] if len(chain) >= 3 else chain[-1]
            joints[side] = np.array(descendants(skeleton, thigh), int)
            foot[side] = f
            if side in limbs.toe:
                toe[side] = limbs.toe[side]
        return cls(joints, foot, toe)

    def reach(self, skeleton, side: str) -> float:
        """How far the leg reaches from its thigh joint to the ankle (file units)."""
        chain = skeleton.chain(self.foot[side], int(self.joints[side][0]))
        return float(sum(np.linalg.norm(skeleton.offsets[j]) for j in chain[1:]))

    def effectors(self, side: str) -> list[int]:
        return [self.foot[side]] + ([self.toe[side]] if side in self.toe else [])


def finger_joints(skeleton) -> np.ndarray:
    """The joints below each hand (fingers, their End Sites): none on a rig without hands."""
    hands = contact.find_limbs(skeleton).hand.values()
    return np.array(sorted({k for h in hands for k in descendants(skeleton, int(h))[1:]}), np.int64)


def positions_cm(clip: Clip, frames, joints=None) -> np.ndarray:
    """World positions (n, J, 3) in cm of those frames (of `joints` only, the rest NaN)."""
    frames = np.asarray(frames)
    return fk.forward(clip.skeleton, clip.rotations[frames], clip.translations[frames], joints)[1] * clip.cm_per_unit


def window_frames(fps: float) -> int:
    """Frames of a seam's distance window at `fps` (WINDOW_S)."""
    return max(2, int(round(WINDOW_S * fps)))


def window(clip: Clip, frame: int, k: int, before: bool, fps: float | None = None) -> np.ndarray:
    """World positions (k', J, 3) in cm of the k frames ending at (before) or starting at
    `frame`, sampled at `fps` (default the clip's), clipped to the frames there are."""
    step = 1.0 if fps is None else clip.fps / fps
    off = (np.arange(-k + 1, 1) if before else np.arange(k)) * step
    t = frame + off
    t = t[(t >= -1e-9) & (t <= clip.n_frames - 1 + 1e-9)]
    if step == 1.0:
        return positions_cm(clip, np.round(t).astype(int))
    rot, tr = sample(clip.rotations, clip.translations, t)
    return fk.forward(clip.skeleton, rot, tr)[1] * clip.cm_per_unit


def velocity(clip: Clip, frame: int, forward: bool, steps: int | None = None):
    """Per-frame angular velocities (J, 3) and root velocities (R, 3) at a frame: the mean
    step over the `steps` frames before it (or after it; default one), fewer where the
    clip has fewer; None where it has no other frame. One step is what a seam must carry
    on for C1 in frames; a mean over more lags behind a fast foot (at 120 fps, 4 frames
    popped Xia's feet 1.5x)."""
    steps = 1 if steps is None else steps
    k = min(steps, (clip.n_frames - 1 - frame) if forward else frame)
    if k < 1:
        return None
    a, b = (frame, frame + k) if forward else (frame - k, frame)
    roots = clip.skeleton.roots
    # the angular velocity at the seam's side: the last step's axis, the mean step's size
    # would mix frames; the mean of the k steps' rotation vectors is close enough for a
    # tangent (they are small)
    idx = np.arange(a, b + 1)
    r = rotvec(clip.rotations[idx[:-1]], clip.rotations[idx[1:]]).mean(axis=0)
    return r, (clip.translations[b, roots] - clip.translations[a, roots]) / k


# --- who stands on what ---------------------------------------------------------------------------


def ground_levels(clip: Clip, legs: Legs) -> dict:
    """Each foot and toe joint's height when down (file units), from the whole clip."""
    c = contact.detect(clip, ("foot", "toe"))
    return {int(j): float(g) for j, g in zip(c.joints, c.ground)}


def planted(clip: Clip, legs: Legs, ground: dict) -> dict:
    """Foot and toe joint -> (F,) bool: in contact (height and speed, core.contact)."""
    c = contact.detect(clip, ("foot", "toe"), ground_levels=ground)
    return {int(j): c.mask[:, k].copy() for k, j in enumerate(c.joints)}


def planted_at(clip: Clip, frame: int, legs: Legs, ground: dict, side: str) -> bool:
    """Is the foot of `side` down at `frame`: its lowest joint near its ground level and,
    where there are neighbours, slow."""
    lo, hi = max(0, frame - 2), min(clip.n_frames, frame + 3)
    m = planted(clip.slice(lo, hi), legs, ground)
    return any(m[j][frame - lo] for j in legs.effectors(side) if j in m)


@dataclass
class Ends:
    """What a join needs to know of A's end and B's start whatever the transition's length
    and pieces: the legs, each foot joint's ground level (file units) and, per side, whether
    the foot is down at A's out-point and at B's in-point. Heights and speeds do not change
    where B is placed on the ground, so B is looked at where it is."""

    legs: Legs
    ground_a: dict
    ground_b: dict
    down_a: dict
    down_b: dict

    @classmethod
    def of(cls, a: Clip, a_out: int, b: Clip, b_in: int, ground_a: dict, ground_b: dict, legs: Legs) -> Ends:
        return cls(
            legs,
            ground_a,
            ground_b,
            {s: planted_at(a, a_out, legs, ground_a, s) for s in legs.foot},
            {s: planted_at(b, b_in, legs, ground_b, s) for s in legs.foot},
        )


def _grounds(a: Clip, b: Clip, legs: Legs, group: Group | None, short: bool):
    """Ground levels of the feet for A and B: their own where they are long enough to tell,
    else the database's."""

    def own(c: Clip):
        if c.n_frames >= max(30, int(c.fps)) and not short:
            return ground_levels(c, legs)
        if group is not None and len(group.contact_joints):
            return {int(j): float(g) / c.cm_per_unit for j, g in zip(group.contact_joints, group.ground_cm)}
        return ground_levels(c, legs)

    return own(a), own(b)


def ends_of(a: Clip, a_out: int, b: Clip, b_in: int, group: Group | None, short: bool) -> Ends:
    """What the join needs of A's end and B's start (Ends); made once per cut point. The
    ground levels are A's and B's own, or the database group's where a clip is `short` or
    too short to tell."""
    legs = Legs.of(a.skeleton)
    ga, gb = _grounds(a, b, legs, group, short)
    return Ends.of(a, a_out, b, b_in, ga, gb, legs)
