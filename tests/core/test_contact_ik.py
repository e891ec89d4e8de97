"""Contacts, foot slide and CCD IK: exact on demo clips whose contacts are known, and on
real clips the IK reaches its targets."""

import numpy as np
import pytest

from core import contact, demo, fk, ik
from core.codec import compress, container
from core.footslide import foot_slide
from core.io import load
from tests.conftest import BVH_FILES, FIX_BVH, data_file, demo_file, ids, source


@pytest.fixture(scope="module", params=["step_touch", "box_turn"])
def demo_clip(request):
    return getattr(demo, request.param)()


def test_demo_contacts_detected_frame_for_frame(demo_clip):
    d = demo_clip
    c = contact.detect(d.clip)
    names = [d.clip.skeleton.names[j] for j in c.joints]
    assert sorted(names) == sorted(d.contacts)
    for k, name in enumerate(names):
        truth = d.contacts[name]
        got = c.mask[:, k]
        assert np.array_equal(got, truth), f"{name}: {np.flatnonzero(got != truth)[:10]}"


def test_demo_feet_do_not_move_while_planted(demo_clip):
    d = demo_clip
    c = contact.detect(d.clip)
    rep = foot_slide(d.clip, c)
    assert rep.total_cm < 1e-6 and rep.contact_frames > 0
    assert len(rep.contacts) == sum(len(contact.Contacts.intervals(c, k)) for k in range(len(c.joints)))


def test_a_slid_foot_is_measured_to_the_cm():
    d = demo.step_touch()
    c = contact.detect(d.clip)
    k = list(c.parts).index("foot")
    s, e = c.intervals(k)[1]
    j = int(c.joints[k])
    pos = fk.positions(d.clip)
    # 12 cm of drift along x over the contact, straight: the slide is 12 cm
    pos[s:e, j, 0] += np.linspace(0, 12.0, e - s) / d.clip.cm_per_unit
    rep = foot_slide(d.clip, c, positions=pos)
    mine = [x for x in rep.contacts if x.joint == j and x.start == s][0]
    assert mine.travel_cm == pytest.approx(12.0, abs=0.01)
    assert rep.total_cm == pytest.approx(12.0, abs=0.01)
    # and a slide made by IK, pulling the real skeleton's foot 6 cm along (within the leg's reach)
    target = fk.positions(d.clip)[s:e, j].copy()
    target[:, 0] += np.linspace(0, 6.0, e - s) / d.clip.cm_per_unit
    slid, reached = ik.lock(d.clip, {j: (np.arange(s, e), target)}, ramp=3)
    assert reached[j] == 1.0
    got = [x for x in foot_slide(slid, c).contacts if x.joint == j and x.start == s][0]
    assert got.travel_cm == pytest.approx(6.0, abs=0.05)


def test_support_states_of_the_demo():
    d = demo.step_touch()
    labels = contact.support_states(contact.detect(d.clip))
    states = {s for s, _, _ in contact.segments(labels)}
    assert {"both feet", "left foot", "right foot"} <= states
    segs = contact.segments(labels)
    assert sum(e - s for _, s, e in segs) == d.clip.n_frames
    assert all(a[2] == b[1] for a, b in zip(segs, segs[1:]))


def test_hysteresis():
    on = np.array([0, 1, 0, 0, 0, 0, 1, 0], bool)[:, None]
    off = np.array([1, 0, 0, 0, 1, 0, 0, 0], bool)[:, None]
    assert contact.hysteresis(on, off)[:, 0].tolist() == [0, 1, 1, 1, 0, 0, 1, 1]


WITH_FEET = (
    [p for p in FIX_BVH if "dancer" in p.name]
    + [demo_file("demo_step_touch")]
    + [p for p in BVH_FILES if "sinusoidal" not in p.name]
)


@pytest.mark.parametrize("path", WITH_FEET, ids=ids(WITH_FEET))
def test_feet_found_on_every_skeleton(path):
    clip = load(path)
    limbs = contact.find_limbs(clip.skeleton)
    assert set(limbs.foot) == {"L", "R"}, limbs
    pos = fk.frame(clip, 0)
    root = clip.skeleton.roots[0]
    names = clip.skeleton.names
    for j in limbs.foot.values():
        assert pos[j, 1] < pos[root, 1], names[j]  # below the root
    assert names[limbs.foot["L"]] != names[limbs.foot["R"]]


def test_biped_limbs():
    clip = load(data_file("ase", "assimp_MotionCaptureROM.ase"))
    limbs = contact.find_limbs(clip.skeleton)
    n = clip.skeleton.names
    assert n[limbs.foot["L"]] == "Bip01 L Fu_" and n[limbs.toe["R"]] == "Bip01 R Zeh0"
    assert n[limbs.hand["L"]] == "Bip01 L Hand" and n[limbs.knee["R"]] == "Bip01 R Unterschenkel"


def test_ccd_two_bone_chain_against_the_analytic_answer():
    # a planar 2-bone chain of lengths 1 and 1 reaching (1, 1, 0): knee at (1, 0, 0) or (0, 1, 0)
    n = 1
    parent_rot = np.tile([1.0, 0, 0, 0], (n, 1))
    parent_pos = np.zeros((n, 3))
    local_rot = np.tile([1.0, 0, 0, 0], (n, 3, 1))
    local_tr = np.array([[[0, 0, 0], [0, -1.0, 0], [0, -1.0, 0]]])
    for order in ("top-down", "bottom-up"):
        sol = ik.ccd(parent_rot, parent_pos, local_rot.copy(), local_tr, np.array([[1.0, -1.0, 0.2]]), 1e-6, order)
        assert sol.reached.all(), order
        wr, wp = ik._chain_world(parent_rot, parent_pos, sol.rotations, local_tr)
        assert np.linalg.norm(wp[0, -1] - [1.0, -1.0, 0.2]) < 1e-6
        assert np.linalg.norm(wp[0, 1] - wp[0, 0]) == pytest.approx(1.0)  # bones keep their length
    unreachable = ik.ccd(parent_rot, parent_pos, local_rot.copy(), local_tr, np.array([[3.0, 0, 0]]), 1e-6)
    assert not unreachable.reached.any() and unreachable.error[0] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize(
    "name", ["demo:demo_box_turn", "corpus:bvh/fairmotion_01_01.bvh"], ids=["demo_box_turn", "fairmotion_01_01"]
)
@pytest.mark.parametrize("order", ["top-down", "bottom-up"])
@pytest.mark.parametrize("triangulate", [True, False])
def test_ik_reaches_targets(order, triangulate, name):
    # the decoded clip's feet pulled to the original's: targets a leg can reach
    clip = load(source(name))
    decoded = container.loads(compress(clip, "seam", 1.0, plants=False)).clip()
    c = contact.detect(clip)
    pos = fk.positions(clip)
    sk = clip.skeleton
    for k in c.of_parts(("foot",)):
        j = int(c.joints[k])
        frames = np.flatnonzero(c.mask[:, k])
        chain = ik.leg_chain(sk, j)
        wr, wp = fk.forward(sk, decoded.rotations[frames], decoded.translations[frames])
        p = sk.parents[chain[0]]
        sol = ik.ccd(
            wr[:, p],
            wp[:, p],
            decoded.rotations[frames][:, chain],
            decoded.translations[frames][:, chain],
            pos[frames, j],
            ik.TOLERANCE_CM / clip.cm_per_unit,
            order,
            max_iterations=30 if triangulate else 400,
            triangulate=triangulate,
        )
        assert sol.reached.mean() > (0.999 if triangulate else 0.97), f"{sol.reached.mean():.4f}"
        out, _ = ik.solve_targets(decoded, j, frames, pos[frames, j], order)
        got = fk.positions(out)[frames, j]
        assert (np.linalg.norm(got - pos[frames, j], axis=1) * clip.cm_per_unit).max() <= ik.TOLERANCE_CM


@pytest.mark.parametrize(
    "name", ["demo:demo_step_touch", "corpus:bvh/bvh11_131_03.bvh"], ids=["demo_step_touch", "bvh11_131_03"]
)
def test_lock_leaves_frames_away_from_contacts_alone(name):
    clip = load(source(name))
    c = contact.detect(clip)
    k = c.of_parts(("foot",))[0]
    j = int(c.joints[k])
    s, e = c.intervals(k)[len(c.intervals(k)) // 2]
    target = fk.positions(clip)[s:e, j] + np.array([1.0, 0, 0]) / clip.cm_per_unit
    out, _ = ik.lock(clip, {j: (np.arange(s, e), target)}, ramp=5)
    changed = np.flatnonzero(np.abs(out.rotations - clip.rotations).max(axis=(1, 2)) > 0)
    assert changed.min() >= s - 5 and changed.max() <= e - 1 + 5


@pytest.mark.parametrize(
    "name", ["demo:demo_box_turn", "corpus:bvh/dme_example.bvh"], ids=["demo_box_turn", "dme_example"]
)
def test_post_decode_repair_restores_the_slide(name):
    clip = load(source(name))
    c = contact.detect(clip)
    original = foot_slide(clip, c).cm_per_contact_frame
    packed = container.loads(compress(clip, "seam", 1.0))
    decoded = packed.clip()
    before = foot_slide(decoded, c).cm_per_contact_frame
    repaired, reached = ik.repair(decoded, packed.plants)
    after = foot_slide(repaired, c).cm_per_contact_frame
    assert after <= before and after <= original + 0.05
    assert min(reached.values()) > 0.95
