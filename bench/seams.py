"""Joins across rigs (issue 20): for pairs of real clips of every rig in the corpus and for
the generated rigs of core.demo_rigs, direct and searched joins measured against the
issue's targets (core.transition.targets): the transition's length, the peak pop ratio and
its joint, the feet's skate against the sources', the hips' largest step at the seams
against their peak in A and B, where B's body joint lands, and a verdict per row. A
quality bench: nothing is timed.

    .venv/bin/python bench/seams.py [--cache DIR] [--only SUBSTRING]

The search's database is the pair's own folder, which holds the other clips of that rig
(the database groups clips by skeleton); the generated pairs search a temp folder of their
rig's three phrases. Cut points are fixed below as shares of each clip, moved to the
nearest frame with both feet planted (targets.planted_frame), so runs are reproducible.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import demo, demo_rigs, fk, io  # noqa: E402
from core.motion_root import body_joint  # noqa: E402
from core.transition import database, join, targets  # noqa: E402
from core.transition import warnings as join_warnings  # noqa: E402

DATA = ROOT.parent / "shared" / "data"
# name, folder, A, A's out-point (share of A), B, B's in-point (share of B)
PAIRS = [
    ("lafan1 walk -> actions", "lafan1", "walk4_subject1", 0.3, "multipleActions1_subject2", 0.5),
    (
        "bandai punch -> slash",
        "bandai",
        "bandai1_dataset-1_punch_normal_001",
        0.5,
        "bandai1_dataset-1_slash_normal_001",
        0.3,
    ),
    ("bandai walk -> run", "bandai", "bandai1_dataset-1_walk_happy_001", 0.5, "bandai1_dataset-1_run_normal_001", 0.2),
    (
        "bandai2 walk-turn -> run",
        "bandai",
        "bandai2_dataset-2_walk-turn-left_normal_001",
        0.4,
        "bandai2_dataset-2_run_normal_001",
        0.3,
    ),
    ("xia 120 angry -> neutral", "bvh", "dme_xia_angry_13_000", 0.5, "dme_xia_neutral_01_000", 0.3),
    ("animtk 120 walk -> itself", "bvh", "animtk_120_Nikki_MedWalk_Trim", 0.7, "animtk_120_Nikki_MedWalk_Trim", 0.2),
    ("cmu 120 01_01 -> 131_03", "bvh", "fairmotion_01_01", 0.5, "bvh11_131_03", 0.3),
    ("iclone 60 hands 02 -> 03", "bvh", "iclonecmu_005_02", 0.5, "iclonecmu_005_03", 0.3),
    ("creativeinquiry -> cmu 01_01", "bvh", "creativeinquiry_05_20-mb", 0.5, "fairmotion_01_01", 0.4),
    ("beemsoft 60_05 -> 61_05", "bvh", "beemsoft_60_05_scaled", 0.45, "beemsoft_61_05_scaled", 0.3),
]
# generated: rig, fps; A = step_touch at 4 s, B = walk at 2 s (raised: B on a 30 cm box)
GENERATED = [("plain", 60.0), ("static", 60.0), ("offset", 60.0), ("moving", 60.0), ("hands", 60.0)]
GENERATED += [("raised", 60.0), ("plain", 30.0), ("plain", 120.0)]
MODES = ("direct", "search")


def generated(rig: str, fps: float, folder: Path):
    """A, B and the folder of the rig's three phrases (written as BVH, read back)."""
    phrases = {"step_touch": demo.step_touch, "walk": lambda f: demo.walk(12, f), "box_turn": demo.box_turn}
    clips = []
    for name, make in phrases.items():
        c = demo_rigs.at_rates(make, [fps])[fps].clip
        if rig in demo_rigs.REFERENCE_KINDS:
            c = demo_rigs.with_reference(c, kind=rig, offset=(5.0, 0.0, -4.0) if rig == "offset" else (0, 0, 0))
        elif rig == "hands":
            c = demo_rigs.with_hands(c)
        elif rig == "raised" and name != "step_touch":
            c = demo_rigs.raised(c, 30.0)
        clips.append(demo_rigs.named(c, f"{name}_{rig}_{int(fps)}"))
    paths = demo_rigs.write(clips, folder)
    return io.load(paths[0]), io.load(paths[1]), folder


def seam_jump(j, a, a_out, b, b_in) -> tuple[float, float]:
    """The body joint's world step (cm) at the two seams (into the transition and into B),
    and its largest step in A's and B's kept frames."""
    c = j.clip
    m = body_joint(c.skeleton)
    p = fk.positions(c)[:, m] * c.cm_per_unit
    s = np.linalg.norm(np.diff(p, axis=0), axis=-1)  # s[t]: frame t to t + 1
    at = max(s[j.first - 1], s[j.first + j.length - 1])
    pa = fk.positions(a)[: a_out + 1, body_joint(a.skeleton)] * a.cm_per_unit
    pb = fk.positions(b)[b_in:, body_joint(b.skeleton)] * b.cm_per_unit
    src = max(np.linalg.norm(np.diff(pa, axis=0), axis=-1).max(), np.linalg.norm(np.diff(pb, axis=0), axis=-1).max())
    return float(at), float(src)


def warning_kinds(j, a, a_out, b, b_in) -> str:
    kinds = sorted({w.kind for w in join_warnings.check(j.clip, j.first, j.length, a, a_out, b, b_in)})
    return ",".join(kinds) or "none"


HEAD = (
    f"{'pair':<30} {'cut A -> B':>13} {'mode':<6} {'used':<6} {'L':>4} {'s':>5} {'pop':>7} {'at':<18} "
    f"{'skate':>6} {'src':>6} {'x':>5} {'<=limit':>8} {'seam cm':>7} {'src cm':>6} {'x':>5} {'land':>5}  "
    f"{'verdict':<18} warnings"
)


def row(name, a, a_out, b, b_in, mode, db) -> str:
    if mode == "direct":
        j = join.direct(a, a_out, b, b_in, group=db.group_for(a.skeleton))
    else:
        j = join.searched(a, a_out, b, b_in, db)
    f = targets.measure(j, a, a_out, b, b_in)
    at, src = seam_jump(j, a, a_out, b, b_in)
    missed = []
    if f.peak_pop > targets.POP:
        missed.append("pop")
    if f.skate > f.skate_limit:
        missed.append("skate")
    if at > targets.TELEPORT * src:
        missed.append("jump")
    verdict = "ok" if not missed else "FAIL " + "+".join(missed)
    return (
        f"{name:<30} {f'{a_out} -> {b_in}':>13} {mode:<6} {j.mode:<6} {j.length:>4} {f.seconds:>5.2f} "
        f"{f.peak_pop:>7.2f} {f.pop_joint[:18]:<18} {f.skate:>6.3f} {f.source_skate:>6.3f} {f.skate_ratio:>5.2f} "
        f"{'ok' if f.skate <= f.skate_limit else 'NO':>8} {at:>7.2f} {src:>6.2f} {at / max(src, 1e-9):>5.2f} "
        f"{f.landing_cm:>5.1f}  {verdict:<18} {warning_kinds(j, a, a_out, b, b_in)}"
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cache", default=None, help="the database's cache (default: a temp folder)")
    ap.add_argument("--only", default="", help="rows whose pair name holds this")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(args.cache) if args.cache else Path(tmp) / "cache"
        print(HEAD)
        dbs: dict = {}
        cases = []
        for name, folder, an, fa, bn, fb in PAIRS:
            pa, pb = DATA / folder / f"{an}.bvh", DATA / folder / f"{bn}.bvh"
            if args.only in name and pa.is_file() and pb.is_file():
                cases.append((name, lambda pa=pa, pb=pb, fa=fa, fb=fb: (io.load(pa), fa, io.load(pb), fb, pa.parent)))
        for rig, fps in GENERATED:
            name = f"generated {rig} {int(fps)}"
            if args.only in name:
                cases.append((name, lambda rig=rig, fps=fps: (*generated(rig, fps, Path(tmp) / f"{rig}{int(fps)}"),)))
        for name, get in cases:
            got = get()
            if len(got) == 5:
                a, fa, b, fb, folder = got
                a_out, b_in = targets.planted_frame(a, fa), targets.planted_frame(b, fb)
            else:
                a, b, folder = got
                a_out, b_in = int(round(4.0 * a.fps)), int(round(2.0 * b.fps))
            if folder not in dbs:
                dbs[folder] = database.build([folder], cache_dir=cache)
            for mode in MODES:
                print(row(name, a, a_out, b, b_in, mode, dbs[folder]), flush=True)
    print(
        "L: transition frames; s: (L + 1) / fps, A's out-point to B's in-point; pop: the peak over body joints of "
        "the transition's acceleration / the joint's peak in A and B (target <= 1.5), at: its joint; skate: "
        "cm/frame over the transition, src: the larger of A's and B's own, x: the ratio, limit 2 x src + 1.5 cm/s "
        "(the skate warning's); seam cm: the body joint's largest world step at the two seams, src cm: its peak "
        "step in A and B, x: the ratio (a jump above 1.5); land: cm from B's body joint to where A's would be; "
        "warnings: the kinds core.transition.warnings gives"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
