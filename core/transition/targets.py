"""What a join is held to (issue 20), measured one way for the tests of joins across rigs
and for bench/seams.py. All in world centimetres of the joined clip; the body is every joint
but the reference chain above it (core.motion_root), and its carrier is the body joint.

pop, skate  as warnings.check() judges them (one definition): metrics.pop_ratios over the
          body joints against up to metrics.SOURCE_S of A before its out-point and of B
          after its in-point; LAFAN1's skate over the transition, the ground going from
          A's floor to B's, against the larger of A's and B's own, the limit 2x that +
          1.5 cm/s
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
from ..motion_root import body_joint
from . import metrics, warnings
from .ends import Legs, ground_levels, planted

POP = metrics.POP
TELEPORT = 1.5  # a hips step above this many times the sources' peak is a teleport


@dataclass(frozen=True)
class Figures:
    pop: np.ndarray  # (J,) per joint, 0 off the body
    pop_joint: str  # the joint of the peak pop
    skate: float  # cm/frame over the transition
    source_skate: float  # cm/frame, the larger of A's and B's own
    skate_limit: float  # cm/frame: warnings.SKATE_FACTOR x that + warnings.SKATE_MARGIN_CM_S
    landing_cm: float
    hips_step_cm: float  # the body joint's largest step over the transition and its seams
    source_hips_step_cm: float  # its largest step in A's and B's kept frames
    b_land: np.ndarray  # (3,) B's body joint at its in-point in the joined clip, cm
    seconds: float  # the transition's length, (length + 1) / fps: from A's out-point to B's in-point

    @property
    def peak_pop(self) -> float:
        return float(self.pop.max()) if self.pop.size else 0.0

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


def _steps(pos_cm: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.diff(pos_cm, axis=0), axis=-1)


def measure(join, a: Clip, a_out: int, b: Clip, b_in: int) -> Figures:
    """The figures of `join` (a Join of A's frame a_out to B's frame b_in)."""
    c = join.clip
    first, L = join.first, join.length
    pj = fk.positions(c) * c.cm_per_unit
    span_a, span_b = metrics.sources(a.n_frames, a_out, a.fps, b.n_frames, b_in, b.fps)
    pa = fk.positions(a.slice(span_a.start, span_a.stop)) * a.cm_per_unit  # ends at the out-point
    pb = fk.positions(b.slice(span_b.start, span_b.stop)) * b.cm_per_unit  # starts at the in-point
    # pop and skate as the warnings judge them (one definition)
    rep: dict = {}
    warnings.check(c, first, L, a, a_out, b, b_in, report=rep)
    pop = rep.get("pop", np.zeros(c.n_joints))
    seg = pj[first - 1 : first + L + 1]  # A's out-point, the transition, B's in-point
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
        float(rep.get("skate", 0.0)),
        float(rep.get("source_skate", 0.0)),
        float(rep.get("skate_limit", 0.0)),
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
    legs = Legs.of(clip.skeleton)
    if len(legs.foot) < 2:
        return at
    down = planted(clip, legs, ground_levels(clip, legs))
    both = np.ones(clip.n_frames, bool)
    for s in legs.foot:
        both &= down[legs.foot[s]]
    near = np.flatnonzero(both & (np.abs(np.arange(clip.n_frames) - at) <= within_s * clip.fps))
    near = near[(near >= 2) & (near <= clip.n_frames - 3)]
    return int(near[np.argmin(np.abs(near - at))]) if near.size else at
