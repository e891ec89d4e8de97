"""What a join is held to (issue 20), measured one way for the tests of joins across rigs
and for bench/seams.py. All in world centimetres of the joined clip; the body is every joint
but the reference chain above it (core.motion_root), and its carrier is the body joint.

pop       metrics.pop_ratios over the body joints: the transition's peak acceleration
          against the joint's own peak in A's kept frames (up to the out-point) and B's
          (from the in-point); a pop is above POP
skate     metrics.skate over the transition and its two seam frames, the ground going from
          A's to B's level across it, against the mean of A's and B's own skate over
          their whole clips; the target is skate <= 2 x the sources' + 0.05 cm/frame
landing   how far (on the ground) B's body joint starts from where A's would be after the
          transition, going on at the mean of A's body velocity at its out-point and B's at
          its in-point (the place a direct join means B to land)
hips step the body joint's largest world displacement from one frame to the next over the
          transition and its seams, against its peak in A's and B's kept frames: a
          teleport is above TELEPORT times that
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fk
from ..clip import Clip
from ..motion_root import body_joint, body_joints
from . import blend, metrics

POP = metrics.POP
SKATE_TIMES, SKATE_PLUS = 2.0, 0.05  # skate <= SKATE_TIMES x the sources' + SKATE_PLUS cm/frame
TELEPORT = 1.5  # a hips step above this many times the sources' peak is a teleport


@dataclass(frozen=True)
class Figures:
    pop: np.ndarray  # (J,) per joint, 0 off the body
    pop_joint: str  # the joint of the peak pop
    skate: float  # cm/frame over the transition
    source_skate: float  # cm/frame, mean of A's and B's own
    landing_cm: float
    hips_step_cm: float  # the body joint's largest step over the transition and its seams
    source_hips_step_cm: float  # its largest step in A's and B's kept frames
    b_land: np.ndarray  # (3,) B's body joint at its in-point in the joined clip, cm
    seconds: float  # the transition's length, (length + 1) / fps: from A's out-point to B's in-point

    @property
    def peak_pop(self) -> float:
        return float(self.pop.max()) if self.pop.size else 0.0

    @property
    def skate_limit(self) -> float:
        return SKATE_TIMES * self.source_skate + SKATE_PLUS

    @property
    def skate_ratio(self) -> float:
        return self.skate / max(self.source_skate, 1e-9)

    @property
    def hips_ratio(self) -> float:
        return self.hips_step_cm / max(self.source_hips_step_cm, 1e-9)

    def failures(self) -> list[str]:
        """The targets missed, each with its figure; empty when the join meets them all."""
        out = []
        if self.peak_pop > POP:
            out.append(f"pop {self.peak_pop:.2f} at {self.pop_joint} (> {POP:g})")
        if self.skate > self.skate_limit:
            out.append(f"skate {self.skate:.3f} cm/frame (> {self.skate_limit:.3f})")
        if self.hips_ratio > TELEPORT:
            out.append(f"hips step {self.hips_step_cm:.2f} cm = {self.hips_ratio:.2f} x the sources' (> {TELEPORT:g})")
        return out


def _feet(clip: Clip) -> tuple[list[int], blend.Legs]:
    legs = blend.Legs.of(clip.skeleton)
    return [f for s in legs.foot for f in legs.effectors(s)], legs


def _skate_of(pos_cm: np.ndarray, feet: list[int], ground_cm) -> float:
    """metrics.skate of one clip's frames (F, J, 3), each step from the frame before."""
    if len(pos_cm) < 2 or not feet:
        return 0.0
    return metrics.skate(pos_cm[None, 1:], feet, ground_cm, pos_cm[None, 0])


def _ground_cm(clip: Clip, feet: list[int], legs: blend.Legs) -> np.ndarray:
    g = blend.ground_levels(clip, legs)
    return np.array([g.get(f, 0.0) * clip.cm_per_unit for f in feet])


def _steps(pos_cm: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(pos_cm, axis=0), axis=-1)


def measure(join, a: Clip, a_out: int, b: Clip, b_in: int) -> Figures:
    """The figures of `join` (a blend.Join of A's frame a_out to B's frame b_in)."""
    c = join.clip
    first, L = join.first, join.length
    pj = fk.positions(c) * c.cm_per_unit
    span_a, span_b = metrics.sources(a.n_frames, a_out, a.fps, b.n_frames, b_in, b.fps)
    pa = fk.positions(a.slice(span_a.start, span_a.stop)) * a.cm_per_unit  # ends at the out-point
    pb = fk.positions(b.slice(span_b.start, span_b.stop)) * b.cm_per_unit  # starts at the in-point
    body = body_joints(c.skeleton)
    pop = metrics.pop_ratios(pj, first, L, pa, pb, body)
    feet, legs = _feet(c)
    ga, gb = _ground_cm(a, feet, legs), _ground_cm(b, feet, legs)
    seg = pj[first - 1 : first + L + 1]  # A's out-point, the transition, B's in-point
    u = np.linspace(0.0, 1.0, len(seg))[1:, None]
    sk = _skate_of(seg, feet, (ga + (gb - ga) * u)[None])
    own = 0.5 * (_skate_of(pa, feet, ga) + _skate_of(pb, feet, gb))
    m = body_joint(c.skeleton)
    land_frame = first + L
    va = pj[a_out, m] - pj[max(a_out - 1, 0), m]
    vb = pj[min(land_frame + 1, len(pj) - 1), m] - pj[land_frame, m]
    goal = pj[a_out, m] + (L + 1) * 0.5 * (va + vb)
    landing = float(np.hypot(*(pj[land_frame, m] - goal)[[0, 2]]))
    hips = float(_steps(seg[:, m]).max()) if len(seg) > 1 else 0.0
    mb = body_joint(b.skeleton)
    src = max(
        float(_steps(pa[:, body_joint(a.skeleton)]).max(initial=0.0)),
        float(_steps(pb[:, mb]).max(initial=0.0)),
    )
    return Figures(
        pop,
        c.skeleton.names[int(np.argmax(pop))],
        sk,
        own,
        landing,
        hips,
        src,
        pj[land_frame, m].copy(),
        (L + 1) / c.fps,
    )


def planted_frame(clip: Clip, share: float, within_s: float = 0.5) -> int:
    """A cut point: the frame nearest `share` of the clip (0..1) at which both feet are
    planted (core.contact), looked for within `within_s` seconds of it; that frame itself
    when there is none (or the rig has no two feet)."""
    at = int(round(share * (clip.n_frames - 1)))
    legs = blend.Legs.of(clip.skeleton)
    if len(legs.foot) < 2:
        return at
    down = blend.planted(clip, legs, blend.ground_levels(clip, legs))
    both = np.ones(clip.n_frames, bool)
    for s in legs.foot:
        both &= down[legs.foot[s]]
    near = np.flatnonzero(both & (np.abs(np.arange(clip.n_frames) - at) <= within_s * clip.fps))
    near = near[(near >= 2) & (near <= clip.n_frames - 3)]
    return int(near[np.argmin(np.abs(near - at))]) if near.size else at
