"""Retargeting (core.retarget, `seam retarget`), checked against what it must keep: a rig
that differs from the source only in its rest pose (lying, facing elsewhere, arms in an
A-pose), its names or its size must move exactly as the source does (world positions,
scaled); a rig onto itself is the identity; a round trip through another real rig comes
back; planted ankles slide no more than the source's."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core import demo, fk, io, parts, quat, retarget
from core.clip import Clip
from core.skeleton import Skeleton
from tests.conftest import data_file, seam

_BANDAI_NAMES = {
    "Hips": "Hips", "LeftUpLeg": "UpperLeg_L", "LeftLeg": "LowerLeg_L", "LeftFoot": "Foot_L",
    "LeftToeBase": "Toes_L", "RightUpLeg": "UpperLeg_R", "RightLeg": "LowerLeg_R", "RightFoot": "Foot_R",
    "RightToeBase": "Toes_R", "Spine": "Spine", "Spine1": "Chest", "LeftShoulder": "Shoulder_L",
    "LeftArm": "UpperArm_L", "LeftForeArm": "LowerArm_L", "LeftHand": "Hand_L", "RightShoulder": "Shoulder_R",
    "RightArm": "UpperArm_R", "RightForeArm": "LowerArm_R", "RightHand": "Hand_R", "Neck": "Neck", "Head": "Head",
}  # fmt: skip


def _source() -> Clip:
    return demo.walk(n_steps=6).clip


def _a_pose(sk: Skeleton, deg: float) -> np.ndarray:
    """Offsets with each arm (from the upper arm down) turned `deg` down about the forward axis."""
    off = sk.offsets.copy()
    for side, sign in (("Left", -1.0), ("Right", 1.0)):
        top = sk.index(f"{side}Arm")
        q = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(sign * deg))
        for j in range(sk.n_joints):
            if top in sk.chain(j) and j != top:
                off[j] = quat.mul_vec(q, off[j])
    return off


def _rig(names=None, offsets=None, lie: np.ndarray | None = None, scale: float = 1.0) -> Clip:
    """The demo rig, renamed, with other rest offsets, its whole rest pose turned by `lie`
    and scaled; one frame of it stands up (so its map is checked on a standing pose)."""
    sk = demo.skeleton()
    off = sk.offsets if offsets is None else offsets
    if lie is not None:
        off = quat.mul_vec(lie, off)
    rig = Skeleton([(names or {}).get(n, n) for n in sk.names], sk.parents, off * scale, sk.channels)
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (1, rig.n_joints, 1))
    if lie is not None:
        rot[0, 0] = quat.inv(lie)
    tr = np.broadcast_to(rig.offsets, (1, rig.n_joints, 3)).copy()
    tr[0, 0] = (0.0, 93.0 * scale, 0.0)
    return Clip(rig, rot, tr, 1 / 60, name="rig")


def _world_cm(clip: Clip) -> np.ndarray:
    return fk.positions(clip) * clip.cm_per_unit


def test_onto_its_own_rig_is_the_identity():
    src = _source()
    out, rep = retarget.retarget(src, src)
    assert rep.scale == 1.0
    assert np.abs(_world_cm(out) - _world_cm(src)).max() < 1e-6
    assert np.abs(quat.angle_between(out.rotations, src.rotations)).max() < 1e-6


@pytest.mark.parametrize(
    "what, kw",
    [
        ("Bandai names", dict(names=_BANDAI_NAMES)),
        ("A-pose arms (45 deg)", dict(offsets=_a_pose(demo.skeleton(), 45.0))),
        ("lying on its back, facing -x", dict(lie=quat.mul(
            quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.radians(-90.0)),
            quat.from_axis_angle(np.array([1.0, 0.0, 0.0]), np.radians(-90.0)),
        ))),
        ("all three", dict(names=_BANDAI_NAMES, offsets=_a_pose(demo.skeleton(), 30.0), lie=quat.from_axis_angle(
            np.array([0.0, 0.0, 1.0]), np.radians(90.0)))),
    ],
)  # fmt: skip
def test_a_rig_that_differs_only_in_its_rest_pose_moves_exactly_as_the_source(what, kw):
    """The rest poses are compared, not assumed: the target's world pose is the source's."""
    src = _source()
    out, _ = retarget.retarget(src, _rig(**kw), hold_feet=False)
    assert np.abs(_world_cm(out) - _world_cm(src)).max() < 1e-6, what


def test_a_bigger_rig_moves_the_same_way_scaled_once():
    """Every position scales by the leg ratio, the hips' height too (once, not twice)."""
    src = _source()
    out, rep = retarget.retarget(src, _rig(names=_BANDAI_NAMES, scale=1.5), hold_feet=False)
    assert rep.scale == pytest.approx(1.5)
    assert np.abs(_world_cm(out) - 1.5 * _world_cm(src)).max() < 1e-6


def test_the_feet_are_held_on_the_floor_of_a_rig_with_other_proportions():
    """Longer shins and shorter thighs: the directions alone put the feet off the floor and
    sliding; held, the planted ankles slide no more than the source's (scaled)."""
    src = _source()
    sk = demo.skeleton()
    off = sk.offsets.copy()
    for side in ("Left", "Right"):
        off[sk.index(f"{side}Leg")] *= 0.8  # the knee: a shorter thigh
        off[sk.index(f"{side}Foot")] *= 1.25  # the ankle: a longer shin
        off[sk.index(f"{side}UpLeg")][1] -= 6.0  # hip joints lower
    rig = _rig(offsets=off)
    free, _ = retarget.retarget(src, rig, hold_feet=False)
    held, rep = retarget.retarget(src, rig)
    sp, tp = parts.of_clip(src), parts.of_clip(rig)
    sc = retarget._contacts_of(src, sp, fk.positions(src))
    tc = retarget._on_target(sc, tp, rep.scale)

    def ankle_slide(clip, c, k):
        pos = fk.positions(clip)[:, c.joints[k]][:, [0, 2]]
        step = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        m = c.mask[1:, k] & c.mask[:-1, k]
        return float(step[m].sum())

    feet = [k for k, p in enumerate(sc.parts) if p == "foot"]
    for k in feet:
        s = ankle_slide(src, sc, k)
        frames = int(sc.mask[:, k].sum())
        # the IK reaches its targets to 0.1 mm: allow that much a frame, no more
        assert ankle_slide(held, tc, k) <= s * rep.scale * 1.001 + 0.01 * frames
        assert ankle_slide(free, tc, k) > ankle_slide(held, tc, k) + 1.0  # the hold did something
    assert rep.contact_error_cm < 0.1
    # the same feet stand on the floor as the source's do: the toes' tips as low
    tips = [held.skeleton.index(n) for n in ("LeftToeBase_End", "RightToeBase_End")]
    low = _world_cm(held)[:, tips, 1].min(axis=0)
    assert np.abs(low - _world_cm(src)[:, tips, 1].min(axis=0)).max() < 0.5


def test_the_spine_chains_of_two_rigs_meet_at_both_ends():
    """A rig of two spine joints and one of three: the top of each (where the neck and the
    clavicles hang) is the other's top, and the round trip comes back."""
    src = _source()  # LowerBack, Spine, Spine1
    sk = demo.skeleton()
    keep = [j for j in range(sk.n_joints) if sk.names[j] != "Spine"]
    names = [sk.names[j] for j in keep]
    parents = [
        -1
        if sk.parents[j] < 0
        else names.index(sk.names[sk.parents[j]] if sk.names[sk.parents[j]] != "Spine" else "LowerBack")
        for j in keep
    ]
    off = sk.offsets[keep].copy()
    off[names.index("Spine1")] += sk.offsets[sk.index("Spine")]
    two = Skeleton(names, parents, off, [sk.channels[j] for j in keep])
    rig = Clip(
        two,
        np.tile([1.0, 0, 0, 0], (1, two.n_joints, 1)),
        np.broadcast_to(two.offsets, (1, two.n_joints, 3)).copy(),
        1 / 60,
    )
    rig.translations[0, 0] = (0, 93, 0)
    there, _ = retarget.retarget(src, rig, hold_feet=False)
    back, _ = retarget.retarget(there, src, hold_feet=False)
    neck = sk.index("Neck")
    e = np.linalg.norm(_world_cm(back) - _world_cm(src), axis=-1)
    assert np.percentile(e[:, neck], 95) < 1.0
    top = two.index("Spine1")
    assert np.linalg.norm(_world_cm(there)[:, top] - _world_cm(src)[:, sk.index("Spine1")], axis=-1).max() < 2.0


def test_lafan1_round_trip_through_the_cmu_rig():
    """LAFAN1 -> CMU -> LAFAN1 (2000 frames of walk4): every joint comes back (the
    directions are exact both ways); with the feet held, within the hold's changes."""
    a = io.load(data_file("lafan1", "walk4_subject1.bvh")).slice(0, 2000)
    b = io.load(data_file("bvh", "fairmotion_01_01.bvh"))
    pa = _world_cm(a)
    sp = parts.of_clip(a)
    legs = [sp.joints[s + x] for s in parts.SIDES for x in parts.LEG]
    there, rep = retarget.retarget(a, b, hold_feet=False)
    back, _ = retarget.retarget(there, a, hold_feet=False)
    e = np.linalg.norm(_world_cm(back) - pa, axis=-1)
    assert np.percentile(e[:, legs], 95) < 1.0
    assert np.percentile(e, 95) < 3.0
    there, rep = retarget.retarget(a, b)
    back, _ = retarget.retarget(there, a)
    e = np.linalg.norm(_world_cm(back) - pa, axis=-1)
    assert np.percentile(e, 95) < 3.0
    assert rep.contact_error_cm < 2.0


def test_seam_retarget_writes_the_clip_and_reports_it(tmp_path):
    src = tmp_path / "walk.bvh"
    io.save(_source(), src)
    rig = tmp_path / "bandai_like.bvh"
    io.save(_rig(names=_BANDAI_NAMES, offsets=_a_pose(demo.skeleton(), 40.0), scale=1.1), rig)
    out = tmp_path / "out.bvh"
    r = seam("retarget", str(src), "--to", str(rig), "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["scale"] == pytest.approx(1.1)
    assert d["map"]["leftUpperArm"] == {"source": "LeftArm", "target": "UpperArm_L"}
    assert d["contact_error_cm"] < 1.0
    clip = io.load(out)
    assert clip.skeleton.names == io.load(rig).skeleton.names
    assert np.abs(_world_cm(clip)[:, 0] - 1.1 * _world_cm(_source())[:, 0]).max() < 0.5


def test_seam_retarget_refuses_what_it_cannot_do_in_one_line(tmp_path):
    src = tmp_path / "walk.bvh"
    io.save(_source(), src)
    chain = tmp_path / "chain.bvh"
    sk = Skeleton(
        ["base", "a", "b", "c"],
        [-1, 0, 1, 2],
        np.array([[0, 0, 0], [0, 10, 0], [0, 10, 0], [0, 10, 0.0]]),
        [demo.ROOT, demo.ROT, demo.ROT, ()],
    )
    io.save(Clip(sk, np.tile([1.0, 0, 0, 0], (2, 4, 1)), np.broadcast_to(sk.offsets, (2, 4, 3)).copy(), 1 / 30), chain)
    r = seam("retarget", str(src), "--to", str(chain), "-o", str(tmp_path / "o.bvh"))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0 and "chain.bvh" in r.stderr and "not a humanoid" in r.stderr
    bad = tmp_path / "map.json"
    bad.write_text('{"LeftArm": "elbow"}')
    r = seam("retarget", str(src), "--to", str(src), "-o", str(tmp_path / "o.bvh"), "--map", str(bad))
    assert r.returncode == 1 and "map.json" in r.stderr and "elbow" in r.stderr
    r = seam("retarget", str(src), "--to", str(chain), "-o", str(src))
    assert r.returncode == 2 and "refusing" in r.stderr
