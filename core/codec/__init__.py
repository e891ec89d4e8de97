"""Clip compression: the seed's codec (the baseline), the Seam codec, the .seamz container,
and the one error metric they are measured by (metrics)."""

from __future__ import annotations

from ..clip import Clip
from . import container, seam, seed
from .codecs import CODECS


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


def compress_file(
    data: bytes,
    path,
    codec: str = "seam",
    max_error_cm: float = 0.01,
    shell_cm: float = 3.0,
    progress=None,
):
    """The .seamz bytes for a capture file's bytes, and their size figures (metrics.Size):
    one job of `seam compress`, the same wherever it runs. A file that cannot be read, or
    holds markers, is a FormatError."""
    from ..clip import Markers
    from ..io import FormatError, loads
    from .metrics import size

    clip = loads(data, path)
    if isinstance(clip, Markers):
        raise FormatError(path, None, f"a {clip.format.upper()} file has markers, no skeleton to compress")
    out = compress(clip, codec, max_error_cm, shell_cm, progress=progress)
    return out, size(clip, len(out))


def decompress(data: bytes, path="<bytes>") -> Clip:
    return container.loads(data, path).clip()
