"""Retargeting between the corpus's rigs: round trips A -> B -> A (p95 distance of every
joint and of the leg joints, cm, with the feet held and without), the planted feet's
slide (ankles and toes, cm per contact frame, the target's divided by the scale) and
the contact error, and the speed of the core (frames/s, median of 5; FK of the source
in the same process as the baseline).

    .venv/bin/python bench/retarget.py [--frames N]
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

from core import fk, io, parts, retarget  # noqa: E402
from core.footslide import foot_slide  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
RIGS = {
    "LAFAN1": "lafan1/walk4_subject1.bvh",
    "CMU": "bvh/fairmotion_01_01.bvh",
    "Xia (CMU rig, 120 fps)": "bvh/dme_xia_neutral_01_000.bvh",
    "Bandai": "bandai/bandai1_dataset-1_walk_happy_001.bvh",
    "Reallusion CC": "bvh/iclonecmu_005_02.bvh",
    "CMU ASF names": "bvh/animtk_Style_137_02_EDIT_LOOP.bvh",
    "DAZ": "bvh/beemsoft_60_05_scaled.bvh",
    "Mixamo names": "bvh/animtk_120_Nikki_MedWalk_Trim.bvh",
}
PAIRS = [
    ("LAFAN1", "CMU"),
    ("CMU", "LAFAN1"),
    ("LAFAN1", "Bandai"),
    ("Bandai", "LAFAN1"),
    ("LAFAN1", "Reallusion CC"),
    ("Xia (CMU rig, 120 fps)", "LAFAN1"),
    ("LAFAN1", "CMU ASF names"),
    ("Bandai", "CMU"),
    ("LAFAN1", "DAZ"),
    ("Mixamo names", "Bandai"),
]


def _median_time(f, n=5) -> float:
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def _slides(clip, c, scale) -> tuple[float, float]:
    rep = foot_slide(clip, c)
    feet = [x for x in rep.contacts if not parts.split_name(x.name)[1].startswith("toe")]
    toes = [x for x in rep.contacts if x not in feet]
    per = lambda xs: sum(x.travel_cm for x in xs) / max(1, sum(x.stop - x.start for x in xs)) / scale  # noqa: E731
    return per(feet), per(toes)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=2000, help="frames of each source clip (0: all)")
    args = ap.parse_args(argv)
    clips = {}
    for k, rel in RIGS.items():
        c = io.load(DATA / rel)
        clips[k] = c.slice(0, args.frames) if args.frames else c
    maps = {k: parts.of_clip(c) for k, c in clips.items()}
    print(
        f"{'source -> target':34s} {'frames':>6s} {'scale':>6s} | round trip p95 cm: held all/legs, "
        f"free all/legs | ankle slide src/tgt, toe slide src/tgt (cm/contact frame) | contact p95 cm"
    )
    for a, b in PAIRS:
        A, B = clips[a], clips[b]
        ab, rep = retarget.retarget(A, B, maps[a], maps[b])
        ba, _ = retarget.retarget(ab, A, maps[b], maps[a])
        ab0, _ = retarget.retarget(A, B, maps[a], maps[b], hold_feet=False)
        ba0, _ = retarget.retarget(ab0, A, maps[b], maps[a], hold_feet=False)
        pa = fk.positions(A)
        legs = [maps[a].joints[s + x] for s in parts.SIDES for x in parts.LEG if s + x in maps[a].joints]
        row = []
        for back in (ba, ba0):
            e = np.linalg.norm(fk.positions(back) - pa, axis=-1) * A.cm_per_unit
            row += [np.percentile(e, 95), np.percentile(e[:, legs], 95)]
        spos = fk.positions(A)
        sc = retarget._contacts_of(A, maps[a], spos)
        tc = retarget._on_target(sc, maps[b], A.cm_per_unit * rep.scale / B.cm_per_unit)
        sf, st = _slides(A, sc, 1.0)
        tf, tt = _slides(ab, tc, rep.scale)
        print(
            f"{a + ' -> ' + b:34s} {A.n_frames:6d} {rep.scale:6.3f} | {row[0]:5.2f} / {row[1]:5.2f}, "
            f"{row[2]:7.4f} / {row[3]:7.4f} | {sf:.4f} / {tf:.4f}, {st:.4f} / {tt:.4f} | {rep.contact_error_cm:.2f}"
        )
    print()
    print("speed (core, no foot hold), 22-joint targets: frames/s, median of 5")
    for a, b in (("CMU", "LAFAN1"), ("Bandai", "LAFAN1"), ("LAFAN1", "LAFAN1")):
        A = io.load(DATA / RIGS[a])
        while A.n_frames < 20000:
            A = A.with_motion(np.concatenate([A.rotations] * 2), np.concatenate([A.translations] * 2))
        B = clips[b]
        p = retarget.plan(A.skeleton, B.skeleton, maps[a], maps[b], A.cm_per_unit, B.cm_per_unit)
        if a == b:
            p.same_rig = False  # time the general path on the same rig too
        t_fk = _median_time(lambda A=A: fk.forward(A.skeleton, A.rotations, A.translations))
        t_rt = _median_time(lambda A=A, p=p: retarget.motion(p, A.rotations, A.translations))
        t_full = _median_time(lambda A=A, B=B, ma=maps[a], mb=maps[b]: retarget.retarget(A, B, ma, mb), n=3)
        print(
            f"  {a + ' -> ' + b:20s} {A.n_frames} frames: retarget {A.n_frames / t_rt:9.0f} f/s "
            f"({t_rt / t_fk:.2f}x the source's FK, {A.n_frames / t_fk:.0f} f/s); with the foot hold "
            f"{A.n_frames / t_full:.0f} f/s"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
