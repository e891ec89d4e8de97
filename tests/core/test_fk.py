"""FK against an independent oracle: the file's numbers read by a small parser written
here, and explicit per-joint 4x4 matrices, seed formulas 4.1-4.6:
T_i translation (4.1), R_i rotation (4.4), M_i = M_parent (T_i R_i) (4.5), pos = M_i [0 0 0 1]^T (4.6)."""

import numpy as np
import pytest

from core import fk, quat
from core.io import load
from tests.conftest import BVH_FILES, FIX_BVH, LAFAN_FILES, demo_file, fixture_file, ids


def _axis_matrix(axis: str, deg: np.ndarray) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros(deg.shape + (4, 4))
    m[..., 3, 3] = 1
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    m[..., k, k] = 1
    m[..., i, i] = c
    m[..., j, j] = c
    m[..., i, j] = -s
    m[..., j, i] = s
    return m


def oracle_positions(path):
    """World positions (F, J, 3) straight from the text, End Sites included."""
    tokens = path.read_text(errors="replace").replace("{", " { ").replace("}", " } ").split()
    joints = []  # (parent, offset, channels)
    stack, i = [], 0
    while tokens[i] != "MOTION":
        t = tokens[i]
        if t in ("ROOT", "JOINT") or t == "End":
            joints.append([stack[-1] if stack else -1, None, []])
            i += 2
        elif t == "{":
            stack.append(len(joints) - 1)
            i += 1
        elif t == "}":
            stack.pop()
            i += 1
        elif t == "OFFSET":
            joints[stack[-1]][1] = np.array(tokens[i + 1 : i + 4], float)
            i += 4
        elif t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]][2] = tokens[i + 2 : i + 2 + n]
            i += 2 + n
        else:
            i += 1
    frames = int(tokens[i + 2])
    values = np.array(tokens[i + 6 :], float).reshape(frames, -1)
    M = []
    col = 0
    for parent, offset, chans in joints:
        T = np.tile(np.eye(4), (frames, 1, 1))
        T[:, :3, 3] = offset
        R = np.tile(np.eye(4), (frames, 1, 1))
        for ch in chans:
            v = values[:, col]
            col += 1
            if ch.endswith("position"):
                T[:, "XYZ".index(ch[0]), 3] = v  # position channels replace the offset
            else:
                R = R @ _axis_matrix(ch[0], v)
        local = T @ R
        M.append(local if parent < 0 else M[parent] @ local)
    return np.stack([m[:, :3, 3] for m in M], axis=1)


ORACLE = FIX_BVH + [demo_file("demo_box_turn")] + BVH_FILES + LAFAN_FILES[:1]


@pytest.mark.parametrize("path", ORACLE, ids=ids(ORACLE))
def test_fk_matches_matrix_oracle(path):
    clip = load(path)
    expected = oracle_positions(path)
    scale = np.abs(expected).max()
    wrot, wpos = fk.world(clip)
    np.testing.assert_allclose(wpos, expected, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(fk.positions(clip), expected, rtol=0, atol=1e-6 * scale)
    for f in {0, clip.n_frames // 2, clip.n_frames - 1}:  # the scrubbing path
        np.testing.assert_allclose(fk.frame(clip, f), expected[f], rtol=0, atol=1e-6 * scale)


def test_world_rotation_is_product_of_locals():
    clip = load(fixture_file("bvh", "orders.bvh"))
    wrot, _ = fk.world(clip)
    sk = clip.skeleton
    for j in range(sk.n_joints):
        p = sk.parents[j]
        expect = clip.rotations[:, j] if p < 0 else quat.mul(wrot[:, p], clip.rotations[:, j])
        assert np.all(np.abs(np.abs(np.sum(expect * wrot[:, j], -1)) - 1) < 1e-12)


def test_any_leading_shape_and_several_roots():
    from core.skeleton import Skeleton

    sk = Skeleton(["a", "b", "c", "d"], [-1, 0, -1, 2], np.eye(4, 3), [("Zrotation", "Xrotation", "Yrotation")] * 4)
    rng = np.random.default_rng(3)
    rot = quat.normalize(rng.normal(size=(2, 5, 4, 4)))
    tr = rng.normal(size=(2, 5, 4, 3))
    wr, wp = fk.forward(sk, rot, tr)
    assert wr.shape == rot.shape and wp.shape == tr.shape
    np.testing.assert_allclose(wp[..., 2, :], tr[..., 2, :])
    np.testing.assert_allclose(wp[..., 3, :], tr[..., 2, :] + quat.mul_vec(rot[..., 2, :], tr[..., 3, :]))


@pytest.mark.parametrize("path", FIX_BVH + [fixture_file("ase", "biped.ase")], ids=ids(FIX_BVH) + ["biped.ase"])
def test_joint_path_is_that_joint_of_the_full_fk(path):
    """One joint's trail through its chain only, against the FK of the whole skeleton (and
    so against the matrix oracle above), for every joint, several roots included."""
    clip = load(path)
    expected = fk.positions(clip)
    scale = np.abs(expected).max()
    for j in range(clip.n_joints):
        np.testing.assert_allclose(fk.joint_path(clip, j), expected[:, j], rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("name", ["demo_step_touch", "demo_box_turn"])
def test_fk_of_some_joints_is_fk_of_all_on_those(name):
    """forward(joints=...) computes those joints and their ancestors only: the same numbers
    as for every joint there, NaN elsewhere, and nothing for no joint."""
    from core import demo

    clip = next(d.clip for d in demo.demos() if d.clip.name == name)
    sk = clip.skeleton
    rot, pos = fk.forward(sk, clip.rotations, clip.translations)
    for joints in ([4], [9, 20], list(sk.end_sites[:3]), [0]):
        r2, p2 = fk.forward(sk, clip.rotations, clip.translations, joints)
        need = sorted({a for j in joints for a in sk.chain(int(j))})
        assert np.array_equal(r2[:, need], rot[:, need]) and np.array_equal(p2[:, need], pos[:, need])
        rest = [j for j in range(sk.n_joints) if j not in need]
        assert np.isnan(p2[:, rest]).all()
    r3, p3 = fk.forward(sk, clip.rotations[:4], clip.translations[:4], [])
    assert r3.shape == (4, sk.n_joints, 4) and np.isnan(p3).all()
