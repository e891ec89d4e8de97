"""Joining A to B through frames a learned model makes (core.learn): B placed as a direct
transition places it (placement.direct_move), the model filling the gap from A's last
context frames to B's placed in-point, then the feet held as every mode holds them
(feet.lock_feet on the contacts found in the frames made). A clip the model was not
trained for (another skeleton or frame rate), or a gap longer than it fills, is joined
directly with a note saying why.
"""

from __future__ import annotations

import numpy as np

from ..clip import Clip
from ..learn.infill import fill
from ..learn.model import Model
from ..learn.modelfile import Mismatch, check
from ..motion_root import lift, reference_chain
from .assembly import Join, assemble
from .database import Group
from .distance import Alignment
from .ends import Ends, ends_of, planted, velocity
from .feet import lock_feet
from .piece import match_velocities
from .placement import direct_move, place
from .seams import Seams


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


def joined(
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
) -> Join:
    """A's frames up to a_out, `length` frames the model makes, B's from b_in (moved by the
    direct transition's move unless B is fixed)."""
    ends = ends or ends_of(a, a_out, b, b_in, group, short=b_fixed)
    L = int(length)
    # B's move is found where the body carries the motion (a static reference chain above
    # the hips set aside, as join.direct does); the model lifts and lowers its own frames
    lifted = bool(reference_chain(a.skeleton))
    move = (
        Alignment.identity()
        if b_fixed
        else direct_move(lift(a) if lifted else a, a_out, lift(b) if lifted else b, b_in, L)
    )
    bp = place(b, move) if not b_fixed else b
    C = model.sizes.context
    lo = max(0, a_out - C + 1)
    rot, tr = fill(
        model, a.rotations[lo : a_out + 1], a.translations[lo : a_out + 1], bp.rotations[b_in], bp.translations[b_in], L
    )
    # the seams as a piece's: A's and B's own velocities carried into the frames' ends
    whole_r = np.concatenate([a.rotations[a_out : a_out + 1], rot, bp.rotations[b_in : b_in + 1]])
    whole_t = np.concatenate([a.translations[a_out : a_out + 1], tr, bp.translations[b_in : b_in + 1]])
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
