"""The Seam codec: error-bounded, predictive, entropy-coded (encoder.py, decoder.py, and
layout.py between them).

Tracks. Each rotated joint's rotation is taken relative to the track's mean rotation;
the vector part (x, y, z) of that relative quaternion is stored (w rebuilt from unit length)
when the track stays within 74 degrees of its mean, else the rotation vector (within 2.5
rad), else the unrolled quaternion itself (a joint that turns around). Translated joints
keep their translation.

Steps. Each track is quantised with its own step, chosen against the object-space error
down the joint chain (core.codec.metrics): first a step safe by the worst-case sum of lever
arms, then widened by measurement (all steps together, then each track alone, measuring
only the joints below it) while every joint at every frame stays within the bound.

Coding. The integer tracks become prediction residuals and Rice codes (core.codec.entropy),
in blocks of frames that decode on their own. The encoder decodes its own output and
checks the bound before it answers.
"""

from __future__ import annotations

from . import decoder, encoder, layout
from .decoder import Decoder
from .encoder import _tracks, encode, rounded_up
from .layout import _HEAD, _SIDE, BLOCK, NAME, QUAT, ROTVEC, TRANS, XYZ

__all__ = [
    "BLOCK",
    "NAME",
    "QUAT",
    "ROTVEC",
    "TRANS",
    "XYZ",
    "Decoder",
    "decoder",
    "encode",
    "encoder",
    "layout",
    "rounded_up",
    "_HEAD",
    "_SIDE",
    "_tracks",
]
