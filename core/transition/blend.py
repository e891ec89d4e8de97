"""Joining A's end to B's start (thesis 5.1). Every mode keeps A's frames up to the cut and
B's frames from its in-point exactly in local rotations, moves B by one rigid yaw and
ground translation (unless B is fixed, as an in-betweening target is), and inserts the
transition frames between them. The output is on A's skeleton, in A's units.

direct   the thesis' direct interpolation done well: cubic Hermite curves of the local
         rotations (on the shortest arc) and of the root, whose end tangents are A's and
         B's own velocities, so neither seam pops.
search   pieces C from the database (search.py), each time-warped to the transition's
         length, aligned onto A's end; the offsets left at the A-C and C-B seams are spread
         over the piece (linearly, by a crossfade over seam lengths chosen from the seam
         distances, or by inertialization, Bollo 2016); the top pieces are averaged.
foot alternation (thesis 5.1 (2)): a leg whose foot must step moves while the other foot
         stays planted, then the other way round; afterwards CCD IK (core.ik) holds every
         planted foot where it is planted, so nothing slides.

The stages of a join are modules of their own, each taking what the stages before it hand
forward and importing only those (join.py puts them together, make.py is one transition of
a sequence):

ends       1  A's end and B's start: the legs, ground levels, which feet are down (Ends)
placement  2  where B goes: one yaw and ground translation (direct_move, pieces_move)
seams      3  how the seams' offsets are spread: Seams, seam lengths, ramps, decays
piece      4  the transition's frames: the direct interpolation, or pieces bent and averaged
feet       5  the leg schedule of foot alternation, and the lock holding planted feet
assembly   6  A + the transition + B as one clip, and the Join record

This module re-exports the names it held before they were split out, for the code
that imports them from here.
"""

from __future__ import annotations

from .assembly import Join, assemble
from .ends import (
    WINDOW_S,
    Ends,
    Legs,
    descendants,
    finger_joints,
    from_rotvec,
    ground_levels,
    planted,
    rotvec,
    window,
    window_frames,
)
from .feet import (
    A_MAX_CM_S2,
    A_MIN_CM_S2,
    CLEAR_CM,
    HOLD_CM,
    LOCK_SHARE,
    LOW_CM,
    MIN_PLANT_S,
    REACH,
    ROUND_S,
    SLOW_CM_S,
    SOURCE_S,
    STAGGER,
    STEP_CM,
    STEP_S,
    foot_offsets,
    foot_turns,
    lock_feet,
)
from .piece import (
    DECAY_S,
    FALLBACK_CM,
    VELOCITY_MATCH_S,
    average,
    bent_joints,
    correct,
    correct_many,
    direct_frames,
    match_velocities,
    piece_motion,
    piece_motions,
)
from .placement import direct_move, place, place_motion
from .seams import (
    EASE_S,
    SEAM_MIN_S,
    SEAM_S_PER_CM,
    SHAPES,
    Seams,
    eased_ramp,
)

__all__ = [
    "A_MAX_CM_S2",
    "A_MIN_CM_S2",
    "CLEAR_CM",
    "DECAY_S",
    "EASE_S",
    "FALLBACK_CM",
    "HOLD_CM",
    "LOCK_SHARE",
    "LOW_CM",
    "MIN_PLANT_S",
    "REACH",
    "ROUND_S",
    "SEAM_MIN_S",
    "SEAM_S_PER_CM",
    "SHAPES",
    "SLOW_CM_S",
    "SOURCE_S",
    "STAGGER",
    "STEP_CM",
    "STEP_S",
    "VELOCITY_MATCH_S",
    "WINDOW_S",
    "assemble",
    "average",
    "bent_joints",
    "correct",
    "correct_many",
    "descendants",
    "direct_frames",
    "direct_move",
    "eased_ramp",
    "Ends",
    "finger_joints",
    "foot_offsets",
    "foot_turns",
    "from_rotvec",
    "ground_levels",
    "Join",
    "Legs",
    "lock_feet",
    "match_velocities",
    "piece_motion",
    "piece_motions",
    "place",
    "place_motion",
    "planted",
    "rotvec",
    "Seams",
    "window",
    "window_frames",
]
