"""ASE: the Biped capture reproduces its own *NODE_TM, keys are read by tick time."""

import re

import numpy as np
import pytest

from core import fk, quat
from core.io import FormatError, ase, load
from tests.conftest import ASE_FILES, FIX_ASE, data_file, fixture_file, ids, through_bvh

ALL_ASE = FIX_ASE + ASE_FILES

Z_TO_Y = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # (x, y, z) -> (x, z, -y)


@pytest.mark.parametrize("path", ALL_ASE, ids=ids(ALL_ASE))
def test_ase_loads(path):
    clip = load(path)
    assert clip.format == "ase"
    text = ase.decode(path.read_bytes())
    first = int(re.search(r"\*SCENE_FIRSTFRAME (\d+)", text).group(1))
    last = int(re.search(r"\*SCENE_LASTFRAME (\d+)", text).group(1))
    assert clip.n_frames == last - first + 1
    assert clip.n_joints == len(re.findall(r"\*NODE_TM \{", text))
    assert np.isfinite(clip.rotations).all() and np.isfinite(clip.translations).all()


def node_tms(path):
    text = ase.decode(path.read_bytes())
    out = {}
    for m in re.finditer(r'\*NODE_TM \{\s*\*NODE_NAME "([^"]*)"(.*?)\}', text, re.S):
        rows = [
            np.array(re.search(rf"\*TM_ROW{k}\s+(\S+)\s+(\S+)\s+(\S+)", m.group(2)).groups(), float) for k in range(4)
        ]
        out[m.group(1)] = (np.array(rows[:3]), rows[3])
    return out


SCENES = [("fixture", "biped.ase"), ("fixture", "biped_utf16.ase"), ("ase", "assimp_MotionCaptureROM.ase")]


def _scene_file(where, name):
    return fixture_file("ase", name) if where == "fixture" else data_file(where, name)


@pytest.mark.parametrize("where,name", SCENES, ids=[n for _, n in SCENES])
def test_frame0_is_the_node_tms(where, name):
    path = _scene_file(where, name)
    clip = load(path)
    pos0 = fk.positions(clip)[0]
    tms = node_tms(path)
    assert len(tms) == clip.n_joints
    for node, (_, tm_pos) in tms.items():
        err = np.linalg.norm(Z_TO_Y @ tm_pos - pos0[clip.skeleton.index(node)])
        assert err < 1e-3, f"{node}: frame 0 is {err} units from its *NODE_TM"


@pytest.mark.parametrize("where,name", SCENES, ids=[n for _, n in SCENES])
def test_rotations_match_node_tm_axes(where, name):
    path = _scene_file(where, name)
    clip = load(path)
    wrot = fk.world(clip)[0][0]
    for node, (rows, _) in node_tms(path).items():
        a = rows.T  # column-vector map; columns are the images of the local axes
        if np.linalg.det(a) < 0:
            continue  # the two mirrored helper nodes
        expect = Z_TO_Y @ a
        got = quat.to_matrix(wrot[clip.skeleton.index(node)])
        assert np.abs(got - expect).max() < 2e-3, node


def test_fixture_scene_samples_deltas_gaps_and_notes():
    """The fixture's rotations are written as deltas every 5 frames with equal ones skipped
    (frames 15-25 still): read by tick, they hold still there and the v110 absolute file
    reads the same motion."""
    a = load(fixture_file("ase", "biped.ase"))
    old = load(fixture_file("ase", "old_v110.ase"))
    assert any("scale tracks are ignored" in n for n in a.notes)
    assert a.skeleton.names[3] == "Bip01 L Thigh"
    still = quat.angle_between(a.rotations[15], a.rotations[25]).max()
    assert still < 1e-6
    assert quat.angle_between(a.rotations[0], a.rotations[40]).max() > 0.1
    assert quat.angle_between(a.rotations, old.rotations).max() < 2e-3  # printed to 4 decimals


def test_footsteps_node_stays_vertical():
    clip = load(data_file("ase", "assimp_MotionCaptureROM.ase"))
    j = clip.skeleton.index("Bip01 Schritte")
    wrot = fk.world(clip)[0][:, j]
    up = quat.mul_vec(wrot, np.array([0.0, 0.0, 1.0]))  # the node's own up axis (Max's z)
    tilt = np.degrees(np.arccos(np.clip(up[:, 1], -1, 1)))
    assert tilt.max() < 0.1


def test_utf16_file_loads():
    clip = load(data_file("ase", "assimp_ThreeCubesGreen_UTF16LE.ASE"))
    assert clip.n_joints == 3 and clip.n_frames == 101


def test_utf16_fixture_reads_as_its_utf8_twin():
    a = load(fixture_file("ase", "biped.ase"))
    b = load(fixture_file("ase", "biped_utf16.ase"))
    assert b.skeleton.names == a.skeleton.names
    np.testing.assert_array_equal(b.rotations, a.rotations)


def _scene(body: str, version=200, first=0, last=10) -> bytes:
    return (
        f"*3DSMAX_ASCIIEXPORT\t{version}\n*SCENE {{\n\t*SCENE_FIRSTFRAME {first}\n"
        f"\t*SCENE_LASTFRAME {last}\n\t*SCENE_FRAMESPEED 30\n\t*SCENE_TICKSPERFRAME 160\n}}\n" + body
    ).encode()


def _node(name, anim="", parent=None, pos=(0, 0, 0)):
    par = f'\t*NODE_PARENT "{parent}"\n' if parent else ""
    return (
        f'*HELPEROBJECT {{\n\t*NODE_NAME "{name}"\n{par}\t*NODE_TM {{\n\t\t*NODE_NAME "{name}"\n'
        f"\t\t*TM_ROW0 1 0 0\n\t\t*TM_ROW1 0 1 0\n\t\t*TM_ROW2 0 0 1\n"
        f"\t\t*TM_ROW3 {pos[0]} {pos[1]} {pos[2]}\n\t}}\n"
        + (f'\t*TM_ANIMATION {{\n\t\t*NODE_NAME "{name}"\n{anim}\t}}\n' if anim else "")
        + "}\n"
    )


def test_skipped_samples_hold_then_move_over_one_step():
    # samples every 5 frames (800 ticks); 800..2400 equal to 0 were not written
    anim = (
        "\t\t*CONTROL_POS_TRACK {\n\t\t\t*CONTROL_POS_SAMPLE 0 0 0 0\n"
        "\t\t\t*CONTROL_POS_SAMPLE 800 0 0 0\n\t\t\t*CONTROL_POS_SAMPLE 3200 5 0 0\n\t\t}\n"
    )
    clip = ase.parse(_scene(_node("n", anim), last=20), "gap.ase")
    x = clip.translations[:, 0, 0]
    np.testing.assert_allclose(x[:16], 0.0, atol=1e-12)  # held until tick 2400 = frame 15
    np.testing.assert_allclose(x[16:21], [1, 2, 3, 4, 5], atol=1e-12)  # then over one step


def test_rotation_samples_are_deltas_with_negated_angle():
    a = 0.3
    anim = (
        "\t\t*CONTROL_ROT_TRACK {\n\t\t\t*CONTROL_ROT_SAMPLE 0 0 0 1 0\n"
        f"\t\t\t*CONTROL_ROT_SAMPLE 160 0 0 1 {a}\n\t\t\t*CONTROL_ROT_SAMPLE 320 0 0 1 {a}\n\t\t}}\n"
    )
    clip = ase.parse(_scene(_node("n", anim), last=2), "rot.ase")
    # local rotation about Max's z by -a per sample, accumulated: -2a at frame 2
    _, ang = quat.to_axis_angle(quat.mul(quat.inv(clip.rotations[0, 0]), clip.rotations[2, 0]))
    assert abs(ang - 2 * a) < 1e-9
    axis_world = quat.mul_vec(clip.rotations[2, 0], np.array([1.0, 0, 0]))
    expect = Z_TO_Y @ np.array([np.cos(-2 * a), np.sin(-2 * a), 0])
    np.testing.assert_allclose(axis_world, expect, atol=1e-9)


def test_old_files_store_absolute_rotations():
    anim = (
        "\t\t*CONTROL_ROT_TRACK {\n\t\t\t*CONTROL_ROT_SAMPLE 0 0 0 1 0.2\n"
        "\t\t\t*CONTROL_ROT_SAMPLE 160 0 0 1 0.2\n\t\t}\n"
    )
    clip = ase.parse(_scene(_node("n", anim), version=110, last=1), "old.ase")
    assert quat.angle_between(clip.rotations[0, 0], clip.rotations[1, 0]) < 1e-12


def test_keyed_controllers_are_read_by_value():
    anim = (
        "\t\t*CONTROL_POS_TCB {\n\t\t\t*CONTROL_TCB_POS_KEY 0 0 0 0 0 0 0 0 0\n"
        "\t\t\t*CONTROL_TCB_POS_KEY 1600 10 0 0 0 0 0 0 0\n\t\t}\n"
    )
    clip = ase.parse(_scene(_node("n", anim), last=10), "tcb.ase")
    np.testing.assert_allclose(clip.translations[:, 0, 0], np.arange(11), atol=1e-9)
    assert any("tangents are ignored" in n for n in clip.notes)


def test_z_up_becomes_y_up():
    clip = ase.parse(_scene(_node("root", pos=(1, 2, 3)), last=0), "up.ase")
    np.testing.assert_allclose(fk.positions(clip)[0, 0], [1, 3, -2], atol=1e-12)


def test_sample_outside_scene_range_is_refused():
    anim = "\t\t*CONTROL_POS_TRACK {\n\t\t\t*CONTROL_POS_SAMPLE 0 0 0 0\n\t\t\t*CONTROL_POS_SAMPLE 99999 5 0 0\n\t\t}\n"
    data = _scene(_node("n", anim), last=10)
    with pytest.raises(FormatError) as e:
        ase.parse(data, "range.ase")
    assert e.value.line == data.decode().splitlines().index("\t\t\t*CONTROL_POS_SAMPLE 99999 5 0 0") + 1
    assert "outside the scene range" in str(e.value)


def test_parent_after_child_and_missing_parent():
    body = _node("child", parent="root", pos=(0, 0, 5)) + _node("root") + _node("orphan", parent="nobody")
    clip = ase.parse(_scene(body, last=0), "order.ase")
    sk = clip.skeleton
    assert sk.parents[sk.index("child")] == sk.index("root")
    assert sk.parents[sk.index("orphan")] == -1
    assert any("nobody" in n for n in clip.notes)


@pytest.mark.parametrize("path", ALL_ASE, ids=ids(ALL_ASE))
def test_bvh_of_an_ase_scene_keeps_its_joint_order(path, tmp_path):
    clip = load(path)
    again = through_bvh(clip, tmp_path)
    assert list(again.skeleton.parents) == list(clip.skeleton.parents)
    np.testing.assert_allclose(
        fk.positions(again), fk.positions(clip), atol=1e-6 * (1 + np.abs(fk.positions(clip)).max())
    )
    # orientations too, but for a leaf node's static one: a BVH End Site has none of its own
    from core.codec import metrics

    sk = clip.skeleton
    err = metrics.error(clip, again).per_joint_frame.max(axis=0)
    lost = [
        j
        for j in range(sk.n_joints)
        if not sk.channels[j] and abs(abs(sk.rest_rotations[j][0]) - 1) > 1e-9 and not np.any(sk.parents == j)
    ]
    kept = [j for j in range(sk.n_joints) if j not in lost]
    assert err[kept].max(initial=0) < 1e-4, [(sk.names[j], err[j]) for j in kept if err[j] >= 1e-4]
