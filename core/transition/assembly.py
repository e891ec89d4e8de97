"""Stage 6 of a join: the joined clip. Takes A, B placed (stage 2) and the transition's
frames (stage 4); hands forward A's frames up to the cut, the transition frames and B's
frames from its in-point as one clip on A's skeleton and in A's units (assemble), and the
Join record that the modes (join.py) return: that clip, where the transition is, how B was
moved, the mode used, the pieces, the notes and the frames each foot is held (stage 5).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..clip import Clip
from .distance import Alignment


@dataclass
class Join:
    """A[:first] + transition (length frames) + B moved by b_move (cm)."""

    clip: Clip
    first: int
    length: int
    b_move: Alignment
    mode: str
    pieces: list = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    planted: dict = field(default_factory=dict)  # foot joint -> (F,) bool used by the lock

    @property
    def transition(self) -> slice:
        return slice(self.first, self.first + self.length)


def assemble(a: Clip, a_out: int, b: Clip, b_in: int, rot: np.ndarray, tr: np.ndarray) -> Clip:
    """A[:a_out + 1] + the transition frames + B[b_in:], on A's skeleton and in A's units
    (B's root translations converted)."""
    brot = b.rotations[b_in:]
    btr = b_translations_on_a(a, a_out, b, slice(b_in, None))
    R = np.concatenate([a.rotations[: a_out + 1], rot, brot])
    T = np.concatenate([a.translations[: a_out + 1], tr, btr])
    return a.with_motion(R, T, name=f"{a.name}+{b.name}")


def b_translations_on_a(a: Clip, a_out: int, b: Clip, frames: slice) -> np.ndarray:
    """B's translations of `frames` as the joined clip holds them: B's own (in A's units)
    where B has translation channels, A's at its out-point elsewhere (offsets: two files of
    one rig can differ there, Bandai Namco's End Sites 10 cm in one and 0 in another)."""
    n = len(range(*frames.indices(b.n_frames)))
    out = np.broadcast_to(a.translations[a_out], (n,) + a.translations.shape[1:]).copy()
    tj = [j for j in range(a.n_joints) if b.skeleton.has_translation(j)]
    out[:, tj] = b.translations[frames, tj] * (b.cm_per_unit / a.cm_per_unit)
    return out
