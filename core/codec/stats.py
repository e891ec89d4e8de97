"""The codec table: size, error and speed of one codec on one clip, as `seam codec-stats`
and bench/codec.py print it. Errors are measured on the BVH that `seam decompress` writes."""

from __future__ import annotations

import statistics
import time

import numpy as np

from ..clip import Clip
from ..io import bvh
from . import compress, container, metrics

STAT_COLUMNS = [
    "clip",
    "codec",
    "bound_cm",
    "bytes",
    "ratio",
    "bits_per_js",
    "acl_eq_ratio",
    "max_cm",
    "p99_cm",
    "encode_s",
    "decode_Mjs_per_s",
    "frame_ms",
]


def _median_time(fn, runs):
    ts = []
    for _ in range(max(runs, 1)):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def measure(
    clip: Clip,
    codec: str = "seam",
    max_error_cm: float = 0.01,
    shell_cm: float = 3.0,
    runs: int = 3,
    frame_samples: int = 200,
) -> dict:
    t = time.perf_counter()
    data = compress(clip, codec, max_error_cm, shell_cm)
    encode_s = time.perf_counter() - t
    if runs > 1:
        encode_s = min(encode_s, _median_time(lambda: compress(clip, codec, max_error_cm, shell_cm), runs - 1))
    packed = container.loads(data)
    decoded = packed.clip()
    # the error of what a person gets: the BVH `seam decompress` writes, read back
    written = bvh.parse(bvh.dumps(decoded).encode(), "decompressed.bvh")
    err = metrics.error(clip, written, shell_cm)
    size = metrics.size(clip, len(data))
    js = clip.n_frames * metrics.joints_with_channels(clip)
    decode_s = _median_time(lambda: container.loads(data).clip(), runs)
    rng = np.random.default_rng(0)
    frames = rng.integers(0, clip.n_frames, frame_samples)
    dec = container.loads(data).decoder
    ts = []
    for f in frames:
        t = time.perf_counter()
        dec.frame(int(f))
        ts.append(time.perf_counter() - t)
    return {
        "clip": clip.name,
        "codec": codec,
        "bound_cm": max_error_cm if codec == "seam" else None,
        "bytes": len(data),
        "ratio": size.ratio,
        "bits_per_js": size.bits_per_joint_sample,
        "acl_eq_ratio": size.acl_equivalent_ratio,
        "max_cm": err.max,
        "p99_cm": err.p99,
        "mean_cm": err.mean,
        "encode_s": encode_s,
        "decode_Mjs_per_s": js / decode_s / 1e6,
        "frame_ms": statistics.median(ts) * 1000,
        "frames": clip.n_frames,
        "joints_with_channels": metrics.joints_with_channels(clip),
    }


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        if v == 0:
            return "0"
        return f"{v:.4g}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def format_table(rows: list[dict], columns: list[str]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(c)) for c in columns) + " |")
    return "\n".join(lines)
