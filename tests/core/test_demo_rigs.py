"""The generated rigs of core.demo_rigs: a reference joint above the hips keeps the body's
world pose and is named as the reference by core.motion_root and `seam info`; the rates
agree in seconds; the hands have five three-joint fingers moving fast and small; a raised
clip stands higher and nothing else changes; all of them survive a BVH round trip."""

import numpy as np
import pytest

from core import demo, demo_rigs, fk
from core.io import bvh, load
from core.motion_root import body_joint, motion_root, reference_chain
from tests.conftest import seam


@pytest.fixture(scope="module")
def plain():
    return demo.step_touch(30.0).clip


def reference(clip, kind):
    return demo_rigs.with_reference(clip, kind=kind, offset=(5.0, 0.0, -4.0) if kind == "offset" else (0.0, 0.0, 0.0))


@pytest.mark.parametrize("kind", demo_rigs.REFERENCE_KINDS)
def test_a_reference_above_the_hips_keeps_the_body_where_it_was(plain, kind):
    r = reference(plain, kind)
    assert r.skeleton.names[0] == "Reference" and r.skeleton.names[1:] == plain.skeleton.names
    assert reference_chain(r.skeleton) == [0] and body_joint(r.skeleton) == 1
    p0, p = fk.positions(plain) * plain.cm_per_unit, fk.positions(r) * r.cm_per_unit
    assert np.abs(p[:, 1:] - p0).max() <= 1e-9
    values = bvh.channel_values(r)
    if kind == "static":  # Bandai's joint_Root: six channels, zero on every frame
        assert r.skeleton.channels[0] == demo.ROOT
        np.testing.assert_array_equal(values[:, :6], 0.0)
    elif kind == "offset":  # no channels, only an offset
        assert r.skeleton.channels[0] == ()
        np.testing.assert_array_equal(r.skeleton.offsets[0], [5.0, 0.0, -4.0])
        np.testing.assert_allclose(p[:, 0], np.tile([5.0, 0.0, -4.0], (r.n_frames, 1)))
    else:  # the reference carries the ground travel, the hips their height
        assert np.ptp(values[:, 0]) > 50.0 and np.abs(values[:, 1]).max() == 0.0
        assert np.abs(r.translations[:, 1, [0, 2]]).max() == 0.0


@pytest.mark.parametrize(
    "kind, name, reason",
    [
        (None, "Hips", "the top joint, and it moves"),
        ("static", "Hips", "Reference above it never moves"),
        ("offset", "Hips", "Reference above it never moves"),
        ("moving", "Reference", "the top joint, and it moves"),
    ],
)
def test_the_motion_root_is_the_joint_that_moves(plain, kind, name, reason):
    r = plain if kind is None else reference(plain, kind)
    m = motion_root(r)
    assert (m.name, m.reason) == (name, reason)


def test_seam_info_prints_the_body_line(plain, tmp_path):
    paths = demo_rigs.write(
        [demo_rigs.named(reference(plain, "static"), "static"), demo_rigs.named(plain, "plain")], tmp_path
    )
    r = seam("info", *paths)
    assert r.returncode == 0, r.stderr
    assert "  body       Hips (joint 1): Reference above it never moves" in r.stdout
    assert "  body       Hips (joint 0): the top joint, and it moves" in r.stdout


@pytest.mark.parametrize("phrase", [demo.step_touch, demo.box_turn], ids=["step_touch", "box_turn"])
def test_the_rates_are_one_motion_in_seconds(phrase):
    takes = demo_rigs.at_rates(phrase)
    assert sorted(takes) == [30.0, 60.0, 120.0]
    pos = {r: fk.positions(d.clip) * d.clip.cm_per_unit for r, d in takes.items()}
    k = np.arange(takes[30.0].clip.n_frames)
    for r in (60.0, 120.0):
        c = takes[r].clip
        assert c.fps == pytest.approx(r) and abs(c.duration - takes[30.0].clip.duration) < 1 / 30
        n = int(r // 30)
        assert np.abs(pos[r][k * n] - pos[30.0]).max() <= 1e-9  # frame k / 30 s is the same pose
        for j, m in takes[30.0].contacts.items():
            np.testing.assert_array_equal(takes[r].contacts[j][k * n], m)
    # made natively at each rate, the box step's 0.45 s beat rounds to whole frames: that is
    # why at_rates makes one take and keeps every n-th frame
    native = fk.positions(demo.box_turn(30.0).clip)
    assert np.abs(native[: len(k)] - pos[30.0][: len(native)]).max() > 10.0


def test_hands_have_five_fingers_of_three_joints_moving_fast_and_small(plain):
    h = demo_rigs.with_hands(plain)
    sk = h.skeleton
    for side in ("Left", "Right"):
        hand = sk.index(f"{side}Hand")
        kids = sk.children(hand)
        assert sorted(sk.names[k] for k in kids) == sorted(f"{side}Hand{f}1" for f in demo_rigs.FINGERS)
        for k in kids:
            chain = [k]
            while sk.children(chain[-1]):
                (nxt,) = sk.children(chain[-1])
                chain.append(nxt)
            assert len(chain) == 4 and chain[-1] in sk.end_sites  # three joints and an End Site
            assert all(sk.channels[j] == demo.ROT for j in chain[:3])
    # the body moves as it did
    same = [n for n in plain.skeleton.names if n in sk.names and "Finger" not in n and "Thumb" not in n]
    same = [n for n in same if not n.startswith(("LeftHandIndex", "RightHandIndex"))]
    p0, p = fk.positions(plain), fk.positions(h)
    i0, i1 = [plain.skeleton.index(n) for n in same], [sk.index(n) for n in same]
    assert len(same) == plain.n_joints - 10
    assert np.abs(p[:, i1] - p0[:, i0]).max() <= 1e-9
    # fast and small: the fingertips stay within a hand's length of the wrist, and curl at a
    # few hertz (the main frequency of each finger's base joint angle)
    hand = sk.index("LeftHand")
    tips = [sk.index(f"LeftHand{f}3_End") for f in demo_rigs.FINGERS]
    assert np.linalg.norm(p[:, tips] - p[:, [hand]], axis=-1).max() < 20.0
    for f, hz in zip(demo_rigs.FINGERS, demo_rigs.CURL_HZ):
        q = h.rotations[:, sk.index(f"LeftHand{f}1")]
        ang = 2 * np.arccos(np.clip(np.abs(q[:, 0]), 0, 1))
        spec = np.abs(np.fft.rfft(ang - ang.mean()))
        freq = np.fft.rfftfreq(len(ang), 1 / h.fps)
        assert freq[np.argmax(spec)] == pytest.approx(hz, abs=0.2)
        assert 2.0 <= hz <= 5.0


@pytest.mark.parametrize("kind", [None, "static"])
def test_raised_stands_higher_and_nothing_else_changes(plain, kind):
    c = plain if kind is None else reference(plain, kind)
    up = demo_rigs.raised(c, 30.0)
    p0, p = fk.positions(c), fk.positions(up)
    body = body_joint(c.skeleton)
    np.testing.assert_allclose(p[:, body:] - p0[:, body:], np.broadcast_to([0.0, 30.0, 0.0], p0[:, body:].shape))
    np.testing.assert_array_equal(p[:, :body], p0[:, :body])  # the reference stays
    np.testing.assert_array_equal(up.rotations, c.rotations)


def _rigs(plain):
    up = demo_rigs.at_rates(demo.step_touch, [120.0])[120.0].clip
    return {
        "static": reference(plain, "static"),
        "offset": reference(plain, "offset"),
        "moving": reference(plain, "moving"),
        "hands": demo_rigs.with_hands(plain),
        "raised": demo_rigs.raised(reference(plain, "static"), 30.0),
        "120fps": up,
    }


@pytest.mark.parametrize("rig", ["static", "offset", "moving", "hands", "raised", "120fps"])
def test_bvh_round_trip(plain, rig, tmp_path):
    c = demo_rigs.named(_rigs(plain)[rig], rig)
    (path,) = demo_rigs.write([c], tmp_path)
    back = load(path)
    assert back.skeleton.names == c.skeleton.names and back.skeleton.channels == c.skeleton.channels
    np.testing.assert_array_equal(back.skeleton.parents, c.skeleton.parents)
    assert back.n_frames == c.n_frames and back.fps == pytest.approx(c.fps, rel=1e-9)
    p0, p = fk.positions(c), fk.positions(back)
    assert np.abs(p - p0).max() < 1e-6  # cm: the file keeps 10 significant digits
    assert motion_root(back) == motion_root(c)
