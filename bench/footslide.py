"""Foot slide after compression, with and without the foot-locking IK, on every corpus BVH.

    .venv/bin/python bench/footslide.py [--runs 5]

Slide (core.footslide: cm per contact-frame, and the literature's skating measure) is
measured on the contacts of the original clip, for: the original; the seed codec; the seed
codec + IK; the Seam codec at 0.1 cm and 1 cm, without and with IK. IK targets: 'stored'
(where each contact began and ended, kept in the .seamz file) and 'spline' (the thesis:
a cubic spline through the feet at the kept frames, on the decoded clip's own contacts).
Then the time of IK over every frame of a 3,600-frame clip (median of --runs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.allocator import reuse_freed_memory  # noqa: E402
from core import contact, fk, ik  # noqa: E402
from core.codec import compress, container, seed  # noqa: E402
from core.footslide import foot_slide  # noqa: E402
from core.io import load  # noqa: E402

DATA = ROOT.parent / "shared" / "data"


def variants(clip):
    c = contact.detect(clip)
    rows = [("original", clip, None)]
    for codec, bound in (("seed", None), ("seam", 0.1), ("seam", 1.0)):
        packed = container.loads(compress(clip, codec, bound or 0.01))
        dec = packed.clip()
        name = codec if bound is None else f"seam {bound:g} cm"
        kept = seed.kept_frames(clip.n_frames) if codec == "seed" else None
        rows.append((name, dec, None))
        for method in ("stored", "spline"):
            fixed, reached = ik.repair(dec, packed.plants, kept, method)
            rows.append((f"{name} + IK ({method})", fixed, reached))
    return c, rows


def ik_every_frame(clip, runs):
    """IK of both feet at every frame, towards the original's feet, on a decoded clip."""
    packed = container.loads(compress(clip, "seam", 1.0, plants=False))
    dec = packed.clip()
    pos = fk.positions(clip)
    limbs = contact.find_limbs(clip.skeleton)
    frames = np.arange(clip.n_frames)
    targets = {j: (frames, pos[:, j]) for j in limbs.foot.values()}
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        _, reached = ik.lock(dec, targets)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), reached


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    reuse_freed_memory()
    print("| clip | variant | cm per contact-frame | skating cm/s | worst contact cm | IK frames reached |")
    print("|---|---|---|---|---|---|")
    checks = []
    for path in sorted((DATA / "bvh").glob("*.bvh")):
        clip = load(path)
        if clip.n_frames < 30 or len(contact.find_limbs(clip.skeleton).foot) < 2:
            continue
        c, rows = variants(clip)
        res = {}
        for name, motion, reached in rows:
            rep = foot_slide(motion, c)
            res[name] = rep.cm_per_contact_frame
            w = rep.worst(1)
            r = f"{100 * np.mean(list(reached.values())):.1f}%" if reached else "-"
            print(
                f"| {clip.name} | {name} | {rep.cm_per_contact_frame:.4f} | {rep.skating_cm_s:.3f} | "
                f"{w[0].travel_cm if w else 0:.2f} | {r} |"
            )
        for base in ("seed", "seam 0.1 cm", "seam 1 cm"):
            for method in ("stored", "spline"):
                after = res[f"{base} + IK ({method})"]
                checks.append((clip.name, base, method, after - res["original"], after <= res[base] + 1e-12))
    print()
    print(
        "| clip | codec | IK targets | after IK minus original (cm per contact-frame, <= 0.05) "
        "| no worse than without IK |"
    )
    print("|---|---|---|---|---|")
    for name, base, method, d, ok in checks:
        print(f"| {name} | {base} | {method} | {d:+.4f} | {ok} |")
    for method in ("stored", "spline"):
        ds = [d for _, _, m, d, _ in checks if m == method]
        ok = [o for _, _, m, _, o in checks if m == method]
        print(
            f"{method}: worst after-minus-original {max(ds):+.4f}, mean {np.mean(ds):+.4f}; "
            f"within 0.05: {sum(d <= 0.05 for d in ds)}/{len(ds)}; no worse than without IK: {sum(ok)}/{len(ok)}"
        )
    # IK over every frame of a 3,600-frame clip (LAFAN1 walking at 30 fps, its first 3,600 frames)
    src = (
        load(DATA / "lafan1" / "walk4_subject1.bvh")
        if (DATA / "lafan1").is_dir()
        else load(DATA / "bvh" / "fairmotion_01_01.bvh")
    )
    if src.n_frames < 3600:
        reps = int(np.ceil(3600 / src.n_frames))
        src = src.with_motion(
            np.tile(src.rotations, (reps, 1, 1))[:3600], np.tile(src.translations, (reps, 1, 1))[:3600]
        )
    clip = src.slice(0, 3600)
    t, reached = ik_every_frame(clip, args.runs)
    print()
    print(
        f"IK over every frame of a 3,600-frame clip ({clip.name}, both feet, {clip.n_joints} joints): "
        f"{t:.3f} s median of {args.runs} (target <= 1 s); frames reached within 0.1 mm: "
        f"{100 * np.mean(list(reached.values())):.2f}%"
    )


if __name__ == "__main__":
    main()
