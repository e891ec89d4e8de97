"""Codec table: the seed codec and the Seam codec on every BVH (bvh/ and lafan1/) and animated
ASE of the corpus.

    .venv/bin/python bench/codec.py [--runs 5]

Rows per clip: the seed codec; the Seam codec at the seed's own max error; for the clips
of ../shared/docs/ACL_BASELINE.md, the Seam codec at ACL's max error on that clip; the Seam
codec at 0.01 cm (ACL's default target). Every error is measured by core.codec.metrics on
the BVH that `seam decompress` writes, read back. Bytes are the whole .seamz file (header,
skeleton and all). An ASE clip is compared with itself written to BVH and read back: a BVH
End Site has no rotation of its own, so the static orientation an ASE gives a leaf node
(Biped's "Nub" nodes) cannot reach any BVH, decoded or not; everything else a BVH holds
is the same (tests/core/test_ase.py checks it). Encoding times are medians of --runs runs
(3 at most), decoding all frames of at least 25 runs and 0.5 s (cheap, and this machine is noisy);
one-frame decode is the median over 200 random frames, each decoded alone.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app import cli  # noqa: E402
from app.allocator import reuse_freed_memory  # noqa: E402
from core.codec import compress, container, metrics, seed  # noqa: E402
from core.codec.stats import format_table  # noqa: E402
from core.io import load, save  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
LONG_JS = 10_000  # decode throughput is counted on clips of at least this many joint-samples
TINY_JS = 1_000  # a tiny file: decoding it at 10 M joint-samples/s takes under 0.1 ms
MIN_FRAMES = 100  # the "3x smaller than the seed" figure needs time to compress across
# ACL 2.1 with default settings on these clips (../shared/docs/ACL_BASELINE.md)
ACL = {
    "fairmotion_01_01": (265205, 0.0137),
    "bvh11_131_03": (99663, 0.0129),
    "creativeinquiry_05_20-mb": (108843, 0.0147),
    "beemsoft_60_05_scaled": (123169, 0.0120),
    "iclonecmu_005_02": (100373, 0.0417),
}


def median_time(fn, runs, seconds=0.0):
    """The median time of fn over `runs` runs, or more until `seconds` have passed (this
    machine's speed drifts by up to 2x over seconds: a short clip's 25 decodes take 10 ms,
    and their median caught whichever phase it ran in)."""
    ts = []
    start = time.perf_counter()
    while len(ts) < runs or time.perf_counter() - start < seconds:
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def as_bvh(clip, tmp: Path):
    """The clip as a BVH holds it (see the module's note on ASE)."""
    path = tmp / f"{clip.name}.original.bvh"
    if not path.exists():
        save(clip, path)
    return load(path)


def row(clip, codec, bound, runs, tmp: Path, note=""):
    t = time.perf_counter()
    data = compress(clip, codec, bound if bound else 0.01)
    encode_s = time.perf_counter() - t
    if runs > 1:
        encode_s = statistics.median(
            [encode_s] + [median_time(lambda: compress(clip, codec, bound or 0.01), 1) for _ in range(min(runs, 3) - 1)]
        )
    seamz, bvh_out = tmp / f"{clip.name}.seamz", tmp / f"{clip.name}.bvh"
    container.save(seamz, data)
    with contextlib.redirect_stdout(io.StringIO()):
        status = cli.main(["decompress", str(seamz), "-o", str(bvh_out)])
    if status != 0:
        raise RuntimeError("seam decompress failed")
    err = metrics.error(as_bvh(clip, tmp) if clip.format == "ase" else clip, load(bvh_out))
    size = metrics.size(clip, len(data))
    js = clip.n_frames * metrics.joints_with_channels(clip)
    decode_s = median_time(lambda: container.loads(data).clip(), max(runs, 25), 0.5)  # cheap: more runs, less noise
    open_s = median_time(lambda: container.load(seamz).clip(), max(runs, 25), 0.5)  # from disk, as a person opens it
    dec = container.loads(data).decoder
    frames = np.random.default_rng(0).integers(0, clip.n_frames, 200)
    ft = []
    for f in frames:
        t = time.perf_counter()
        dec.frame(int(f))
        ft.append(time.perf_counter() - t)
    acl = ACL.get(clip.name)
    r = {
        "clip": clip.name,
        "codec": codec + note,
        "bound_cm": bound,
        "bytes": len(data),
        "payload_bytes": len(container.loads(data).payload),
        "frames": clip.n_frames,
        "ratio": size.ratio,
        "bits_per_js": size.bits_per_joint_sample,
        "acl_eq_ratio": size.acl_equivalent_ratio,
        "max_cm": err.max,
        "p99_cm": err.p99,
        "encode_s": encode_s,
        "decode_Mjs_per_s": js / decode_s / 1e6,
        "frame_ms": statistics.median(ft) * 1000,
        "decode_ms": decode_s * 1000,
        "open_decode_ms": open_s * 1000,
        "joint_samples": js,
        "ACL_bytes": acl[0] if acl else None,
        "ACL_max_cm": acl[1] if acl else None,
        "x_ACL_bytes": len(data) / acl[0] if acl else None,
    }
    if codec == "seed":
        r["seed_payload_ratio"] = metrics.size(clip, len(seed.encode(clip)[0])).ratio
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--only", nargs="*", help="clip names to run (default: all)")
    args = ap.parse_args()
    reuse_freed_memory()  # as the `seam` command does
    paths = (
        sorted((DATA / "bvh").glob("*.bvh"))
        + sorted((DATA / "lafan1").glob("*.bvh"))
        + sorted(p for p in (DATA / "ase").glob("*") if p.suffix.lower() == ".ase" and "ThreeCubes" not in p.name)
    )
    rows, checks = [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for path in paths:
            clip = load(path)
            if args.only and clip.name not in args.only:
                continue
            s = row(clip, "seed", None, args.runs, tmp)
            rows.append(s)
            at_seed = row(clip, "seam", round(s["max_cm"], 6), args.runs, tmp, " @seed err")
            rows.append(at_seed)
            checks.append(
                (clip.name, "seam @ seed error, x smaller than seed (files)", s["bytes"] / at_seed["bytes"], ">= 3")
            )
            checks.append(
                (
                    clip.name,
                    "seam @ seed error, x smaller than seed (payloads: the codecs "
                    "alone, without the header both files share)",
                    s["payload_bytes"] / at_seed["payload_bytes"],
                    ">= 3",
                )
            )
            if clip.name in ACL:
                at_acl = row(clip, "seam", ACL[clip.name][1], args.runs, tmp, " @ACL err")
                rows.append(at_acl)
                checks.append((clip.name, "seam @ ACL error / ACL bytes", at_acl["x_ACL_bytes"], "<= 0.8"))
            r01 = row(clip, "seam", 0.01, args.runs, tmp)
            rows.append(r01)
            if clip.name in ACL:
                checks.append((clip.name, "seam @ 0.01 cm / ACL bytes", r01["x_ACL_bytes"], "goal < 1"))
            if clip.n_frames >= 400:
                checks.append(
                    (clip.name, "seed ratio (payload, the thesis' count)", s["seed_payload_ratio"], "8 +- 10%")
                )
            print(f"  {clip.name} done", file=sys.stderr)
    cols = [
        "clip",
        "frames",
        "codec",
        "bound_cm",
        "bytes",
        "payload_bytes",
        "ratio",
        "bits_per_js",
        "acl_eq_ratio",
        "max_cm",
        "p99_cm",
        "encode_s",
        "decode_Mjs_per_s",
        "frame_ms",
        "ACL_bytes",
        "ACL_max_cm",
        "x_ACL_bytes",
    ]
    print(f"runs {args.runs} (medians); errors on the BVH `seam decompress` wrote; bytes = the .seamz file")
    print(format_table(rows, cols))
    print()
    print("| clip | check | value | target |")
    print("|---|---|---|---|")
    for name, what, value, target in checks:
        print(f"| {name} | {what} | {value:.3f} | {target} |")
    bounds_ok = all(r["max_cm"] <= r["bound_cm"] for r in rows if r["bound_cm"])
    seam_rows = [r for r in rows if r["codec"].startswith("seam")]
    print()
    print(f"every Seam row within its bound: {bounds_ok}")
    print()
    print(settled(rows, seam_rows, checks))
    big = [r for r in seam_rows if r["clip"] == "fairmotion_01_01" and r["bound_cm"] == 0.01]
    print(f"one frame of fairmotion_01_01 (31 joints): {big[0]['frame_ms'] if big else float('nan'):.3f} ms (<= 0.2)")
    # decode time as a fixed cost per file plus a cost per joint-sample (least squares)
    per_js, fixed = np.polyfit([r["joint_samples"] for r in seam_rows], [r["decode_ms"] for r in seam_rows], 1)
    print(
        f"decode of all frames, fitted over the Seam rows: {fixed:.3f} ms a file + {per_js * 1e6:.1f} ns a "
        f"joint-sample ({1e-3 / per_js:.1f} M joint-samples/s past the fixed cost)"
    )


def settled(rows, seam_rows, checks) -> str:
    """The codec targets as the team decided them (issue 14): throughput counted on clips of
    at least LONG_JS joint-samples; below TINY_JS, the fixed cost of opening and decoding a
    file from disk; "3x smaller than the seed" on clips of at least MIN_FRAMES frames."""
    out = ["| target (as decided) | counted on | figure | verdict |", "|---|---|---|---|"]

    def line(target, on, figure, ok):
        out.append(f"| {target} | {on} | {figure} | {'met' if ok else 'NOT MET'} |")

    big = [r for r in seam_rows if r["joint_samples"] >= LONG_JS]
    if big:
        v = [r["decode_Mjs_per_s"] for r in big]
        worst = min(big, key=lambda r: r["decode_Mjs_per_s"])
        line(
            "decode >= 10 M joint-samples/s",
            f"{len(big)} Seam rows of >= {LONG_JS:,} joint-samples",
            f"min {min(v):.1f} ({worst['clip']}), median {statistics.median(v):.1f}",
            min(v) >= 10,
        )
    tiny = [r for r in seam_rows if r["joint_samples"] < TINY_JS]
    if tiny:
        v = [r["open_decode_ms"] for r in tiny]
        worst = max(tiny, key=lambda r: r["open_decode_ms"])
        line(
            "fixed cost <= 0.5 ms (open from disk + decode)",
            f"{len(tiny)} Seam rows of tiny files (< {TINY_JS:,} joint-samples, "
            f"{len({r['clip'] for r in tiny})} clips)",
            f"max {max(v):.3f} ms ({worst['clip']}), median {statistics.median(v):.3f}",
            max(v) <= 0.5,
        )
    middle = [r for r in seam_rows if TINY_JS <= r["joint_samples"] < LONG_JS]
    if middle:
        v = [r["open_decode_ms"] for r in middle]
        out.append(
            f"| (no target) open + decode of files of {TINY_JS:,}-{LONG_JS:,} joint-samples | {len(middle)} Seam rows "
            f"| max {max(v):.3f} ms, median {statistics.median(v):.3f} | - |"
        )
    frames = {r["clip"]: r["frames"] for r in rows}
    smaller = [(n, v) for n, what, v, _ in checks if what.startswith("seam @ seed error") and what.endswith("(files)")]
    counted = [(n, v) for n, v in smaller if frames[n] >= MIN_FRAMES]
    if counted:
        worst = min(counted, key=lambda t: t[1])
        line(
            "Seam at the seed's error >= 3x smaller (files)",
            f"{len(counted)} clips of >= {MIN_FRAMES} frames",
            f"min {worst[1]:.2f}x ({worst[0]}), median {statistics.median(v for _, v in counted):.2f}x",
            worst[1] >= 3,
        )
    left = [f"{n} ({frames[n]} frames, {v:.2f}x)" for n, v in smaller if frames[n] < MIN_FRAMES]
    if left:
        out.append(f"\nnot counted for the 3x figure (< {MIN_FRAMES} frames): {', '.join(left)}")
    return "\n".join(out)


if __name__ == "__main__":
    main()
