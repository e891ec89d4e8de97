"""Deflate, and inflate bounded: the compressed sections of a .seamz file and of the Seam
payload. A damaged or hostile section raises zlib.error; it never inflates past its bound."""

from __future__ import annotations

import zlib

ZLIB, RAW = 15, -15  # window bits: with zlib's wrapper (2 + 4 bytes), or raw deflate


def deflate(data: bytes, wbits: int = ZLIB, zdict: bytes | None = None) -> bytes:
    z = zlib.compressobj(9, zlib.DEFLATED, wbits, 9, zlib.Z_DEFAULT_STRATEGY, *([zdict] if zdict else []))
    return z.compress(data) + z.flush()


def inflate(data, most: int, wbits: int = ZLIB, zdict: bytes | None = None) -> bytes:
    """`data` inflated to no more than `most` bytes; zlib.error when it is damaged, ends
    early, has bytes after its end or would inflate further."""
    z = zlib.decompressobj(wbits, *([zdict] if zdict else []))
    out = z.decompress(data, most + 1)
    if len(out) > most or not z.eof or z.unused_data:
        raise zlib.error("the section is damaged or inflates beyond its bound")
    return out
