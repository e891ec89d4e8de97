"""Clip compression: the seed's codec (the baseline), the Seam codec, the .seamz container,
and the one error metric they are measured by (metrics)."""

from __future__ import annotations

from ..clip import Clip
from . import container, seam, seed

CODECS = {seed.NAME: seed, seam.NAME: seam}


def compress(
    clip: Clip,
    codec: str = "seam",
    max_error_cm: float = 0.01,
    shell_cm: float = 3.0,
    root_shell_cm: float | None = None,
    progress=None,
    plants: bool = True,
) -> bytes:
    """A .seamz file's bytes for `clip`; with `plants`, where its feet were planted (a few
    bytes a contact, for the foot-locking IK after decoding)."""
    if codec == "seed":
        payload, params = seed.encode(clip)
    elif codec == "seam":
        payload, params = seam.encode(clip, max_error_cm, shell_cm, root_shell_cm, progress=progress)
    else:
        raise ValueError(f"unknown codec {codec!r}; choose from {', '.join(CODECS)}")
    planted = []
    if plants:
        from .. import contact, ik

        planted = ik.plants(clip, contact.detect(clip))
    return container.dumps(clip, codec, params, payload, planted)


def decompress(data: bytes, path="<bytes>") -> Clip:
    return container.loads(data, path).clip()
