"""Joining A to B through frames a learned model makes (core.learn): B placed as a direct
transition places it (placement.direct_move; the clips lifted onto their body joint when
a static reference chain is above it, join.on_body), the model filling the gap from A's last
context frames to B's placed in-point; with a database, those frames moved part of the way
to the piece the search finds between the same two frames (with_piece); then the feet held
as every mode holds them (feet.lock_feet on the contacts found in the frames made). A clip
the model was not trained for (another skeleton or frame rate), or a gap longer than it fills, is joined
directly with a note saying why.
"""

from __future__ import annotations

import numpy as np

from .. import quat
from ..clip import Clip
from ..learn.infill import fill
from ..learn.model import Model
from ..learn.modelfile import Mismatch, check
from .assembly import Join, assemble, b_translations_on_a
from .database import Group
from .distance import Alignment
from .ends import Ends, ends_of, planted, velocity
from .feet import lock_feet
from .join import on_body, searched
from .piece import match_velocities
from .placement import direct_move, place
from .seams import Seams

# With a database, the model's frames are moved part of the way to the piece the search
# finds between the same two frames: bench/learned.py, LAFAN1 subjects 1-3 as the database
# and the training data (40 min, weight decay 0.1), subject 4's 576 windows, L2P against
# interpolation's at n = 5 / 15 / 30 / 45 frames: search 0.604 / 0.690 / 0.764 / 0.790, the
# model alone 0.649 / 0.655 / 0.636 / 0.651, moved 0.2 of the way 0.611 / 0.631 / 0.624 /
# 0.641, 0.3 0.596 / 0.627 / 0.627 / 0.644, 0.5 0.577 / 0.628 / 0.644 / 0.661. So the share
# is 0.5 up to half a second and 0.3 from one second, linear between (no jump while a
# length is dragged; within 0.003 of the best share at every n), and the blend wins at
# every length.
PIECE_WEIGHTS = ((0.5, 0.5), (1.0, 0.3))  # (gap seconds, the searched piece's share)


def piece_weight_for(length: int, fps: float) -> float:
    """The searched piece's share of a learned transition of `length` frames (PIECE_WEIGHTS)."""
    (s0, w0), (s1, w1) = PIECE_WEIGHTS
    return float(np.interp(length / fps, [s0, s1], [w0, w1]))


def usable(model: Model, a: Clip, length: int | None, notes: list[str]) -> bool:
    """Whether the model can fill this transition; if not, why, in the notes."""
    try:
        check(model, a)
    except Mismatch as e:
        notes.append(f"{e}: joined directly")
        return False
    top = model.sizes.max_missing
    if length is not None and not 1 <= length <= top:
        notes.append(f"{length} frames: the model fills 1 to {top} ({top / model.sizes.fps:g} s): joined directly")
        return False
    return True


def length_of(model: Model, length: int | None) -> int:
    """The transition's length: as given, else the middle of what the model was trained for."""
    if length is not None:
        return int(length)
    s = model.sizes
    return int(round((s.min_missing + s.max_missing) / 2))


def joined(*args, **kw) -> Join:
    """_joined() where the body carries the motion (join.on_body): on a rig with a static
    reference chain above the body the model fills the lifted clips' gap, and the chain
    eases from A's to B's over it as in the other modes. Held at A's instead, the chain
    jumped to B's placed one at B's first frame: a Bandai Namco join popped 694 cm."""
    return on_body(_joined, *args, **kw)


def _joined(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    model: Model,
    length: int,
    seams: Seams = Seams(),
    b_fixed: bool = False,
    group: Group | None = None,
    notes: list[str] | None = None,
    ends: Ends | None = None,
    piece_weight: float | None = None,
) -> Join:
    """A's frames up to a_out, `length` frames the model makes, B's from b_in (moved by the
    direct transition's move unless B is fixed); with a database, the model's frames moved
    `piece_weight` (default: piece_weight_for()) of the way to the piece the search finds between
    the same two frames."""
    ends = ends or ends_of(a, a_out, b, b_in, group, short=b_fixed)
    L = int(length)
    move = Alignment.identity() if b_fixed else direct_move(a, a_out, b, b_in, L)
    bp = place(b, move) if not b_fixed else b
    C = model.sizes.context
    lo = max(0, a_out - C + 1)
    ctx_r, ctx_t = a.rotations[lo : a_out + 1].copy(), a.translations[lo : a_out + 1].copy()
    tgt_r, tgt_t = bp.rotations[b_in].copy(), b_translations_on_a(a, a_out, bp, slice(b_in, b_in + 1))[0]
    # on lifted clips the reference chain is set aside (roots left without children, moved
    # with B by the placement): at rest, so the model's own lift leaves the body as it is
    idle = [r for r in a.skeleton.roots if not a.skeleton.children(r)]
    for r_, t_ in ((ctx_r, ctx_t), (tgt_r, tgt_t)):
        r_[..., idle, :] = [1.0, 0.0, 0.0, 0.0]
        t_[..., idle, :] = 0.0
    rot, tr = fill(model, ctx_r, ctx_t, tgt_r, tgt_t, L)
    w = piece_weight_for(L, a.fps) if piece_weight is None else piece_weight
    if group is not None and w > 0:
        rot, tr = with_piece(a, a_out, bp, b_in, group, rot, tr, w)
    # the seams as a piece's: A's and B's own velocities carried into the frames' ends (met
    # to B's frame as the joined clip holds it, End Sites included)
    whole_r = np.concatenate([a.rotations[a_out : a_out + 1], rot, bp.rotations[b_in : b_in + 1]])
    whole_t = np.concatenate([a.translations[a_out : a_out + 1], tr, tgt_t[None]])
    vel = (velocity(a, a_out, forward=False), velocity(bp, b_in, forward=True))
    whole_r, whole_t = match_velocities(whole_r, whole_t, a.skeleton.roots, *vel, a.fps)
    rot, tr = whole_r[1:-1], whole_t[1:-1]
    out = assemble(a, a_out, bp, b_in, rot, tr)
    first = a_out + 1
    legs = ends.legs
    masks = {}
    if legs.foot:
        down = planted(out, legs, ends.ground_a)
        for side in legs.foot:
            for j in legs.effectors(side):
                m = np.zeros(out.n_frames, bool)
                m[first - 1 : first + L + 1] = down[j][first - 1 : first + L + 1]
                masks[j] = m
    if seams.foot_lock and masks:
        out, masks = lock_feet(out, first, first + L, masks, legs, ends.ground_a)
    return Join(out, first, L, move, "learned", [], list(notes or []), masks)


def with_piece(a: Clip, a_out: int, bp: Clip, b_in: int, group, rot, tr, weight: float):
    """The model's frames (L, J, 4), (L, J, 3) moved `weight` of the way (slerp, lerp) to
    the searched piece that meets the same two frames (B as placed, held fixed): two
    guesses whose errors differ, so their blend is nearer the truth than either. Without a
    piece found, the model's frames as they are."""
    s = searched(a, a_out, bp, b_in, group, len(rot), Seams(), b_fixed=True)
    if s.mode != "search":
        return rot, tr
    pr, pt = s.clip.rotations[s.transition], s.clip.translations[s.transition]
    return quat.slerp(rot, pr, weight), tr + (pt - tr) * weight  # slerp: the shorter arc, unit
