"""The codecs a .seamz file can hold, by the name in its header: what compress() encodes
with and what the container decodes with (each module has NAME, encode and Decoder)."""

from __future__ import annotations

from . import seam, seed

CODECS = {seed.NAME: seed, seam.NAME: seam}
