"""The in-betweening benchmark's metrics and protocol (one definition each), and transitions
on real dance pairs of the corpus."""

import numpy as np
import pytest

from core import fk, quat
from core.io import load
from core.transition import database, graph, join, metrics, protocol
from core.transition.placement import place
from tests.conftest import DATA, data_file
from tests.core.transition_fixtures import demo_clips, write_demo_folder


def test_metrics_of_a_perfect_prediction_are_zero_and_grow_with_error():
    rng = np.random.default_rng(0)
    q = quat.normalize(rng.normal(size=(4, 30, 5, 4)))
    p = rng.normal(size=(4, 30, 5, 3)) * 20
    std = np.full((5, 3), 10.0)
    assert metrics.l2q(q, q) == 0 and metrics.l2p(p, p, std) == 0 and metrics.npss(q, q) == 0
    q2 = quat.normalize(q + 0.05 * rng.normal(size=q.shape))
    assert metrics.l2q(q2, q) > 0 and metrics.npss(q2, q) > 0
    assert metrics.l2p(p + 10.0, p, std) == pytest.approx(np.sqrt(15.0))  # 1 std on 15 coordinates
    assert metrics.l2q(q, -q) > 1.0  # sign-continuous quaternions are compared as they are


def test_l2p_leaves_out_a_coordinate_that_never_moves():
    """A static reference joint (Bandai Namco's joint_Root) has std 0 in the data: no spread
    to scale an error by. It was a 0/0 and made the curve of a training on such a rig nan."""
    rng = np.random.default_rng(1)
    p = rng.normal(size=(3, 10, 4, 3)) * 20
    std = np.full((4, 3), 10.0)
    std[0] = 0.0  # joint 0 never moves
    q = p + 10.0
    q[..., 0, :] = p[..., 0, :]
    assert metrics.l2p(q, p, std) == pytest.approx(np.sqrt(9.0))  # 1 std on the 9 that move
    assert metrics.l2p(p, p, std) == 0


def test_skate_counts_low_moving_feet_only():
    assert metrics.skate_weight(np.array([0.0, 2.5, 5.0, -1.0])).tolist() == [1.0, 0.0, 0.0, 1.0]
    pos = np.zeros((1, 5, 1, 3))
    pos[0, :, 0, 0] = np.arange(5) * 2.0  # 2 cm a frame, on the ground
    assert metrics.skate(pos, [0], np.zeros(1)) == pytest.approx(2.0)
    pos[..., 1] = 10.0  # in the air
    assert metrics.skate(pos, [0], np.zeros(1)) == 0.0
    still = np.zeros((1, 5, 1, 3))
    assert metrics.skate(still, [0], np.zeros(1)) == 0.0


def test_protocol_windows_are_centred_and_face_x(tmp_path):
    write_demo_folder(tmp_path)
    clip = demo_clips(tmp_path)[1]
    ws = protocol.windows(clip)
    assert len(ws) == len(range(0, clip.n_frames - 65, 40))
    root = clip.skeleton.roots[0]
    np.testing.assert_allclose(ws.translations[:, :, root, [0, 2]].mean(axis=1), 0.0, atol=1e-9)
    y = quat.mul_vec(ws.rotations[:, protocol.CONTEXT - 1, root], np.array([0.0, 1.0, 0.0]))
    flat = y[:, [0, 2]] / np.linalg.norm(y[:, [0, 2]], axis=1, keepdims=True)
    np.testing.assert_allclose(flat, np.tile([1.0, 0.0], (len(ws), 1)), atol=1e-9)
    # the window's own motion is unchanged (a rigid move of the whole window)
    w0 = fk.positions(clip.slice(0, 65))
    p0 = fk.forward(clip.skeleton, ws.rotations[0], ws.translations[0])[1]
    d0 = np.linalg.norm(w0[:, None] - w0[:, :, None], axis=-1)
    d1 = np.linalg.norm(p0[:, None] - p0[:, :, None], axis=-1)
    np.testing.assert_allclose(d0, d1, atol=1e-9)
    # baselines meet the target frame's neighbours as they should
    r, _ = protocol.interpolation(ws.rotations[:1], ws.translations[:1], 5)
    assert r.shape == (1, 5) + ws.rotations.shape[2:]
    z, _ = protocol.zero_velocity(ws.rotations[:1], ws.translations[:1], 5)
    np.testing.assert_array_equal(z[0, 0], ws.rotations[0, protocol.CONTEXT - 1])


def _corpus_pair(a, b):
    return load(data_file("bvh", a)), load(data_file("bvh", b))


@pytest.mark.parametrize("mode", ["direct", "search", "graph"])
def test_salsa_pair_of_the_corpus(tmp_path, mode):
    a, b = _corpus_pair("beemsoft_60_05_scaled.bvh", "beemsoft_61_05_scaled.bvh")
    db = database.build(
        [DATA / "bvh" / "beemsoft_60_05_scaled.bvh", DATA / "bvh" / "beemsoft_61_05_scaled.bvh"], cache_dir=tmp_path
    )
    a_out, b_in = int(0.45 * a.n_frames), int(0.3 * b.n_frames)
    j = {
        "direct": lambda: join.direct(a, a_out, b, b_in, None, group=db.group_for(a.skeleton)),
        "search": lambda: join.searched(a, a_out, b, b_in, db),
        "graph": lambda: graph.joined(a, a_out, b, b_in, db),
    }[mode]()
    assert j.mode == mode
    c = j.clip
    np.testing.assert_array_equal(c.rotations[: a_out + 1], a.rotations[: a_out + 1])
    others = [k for k in range(a.n_joints) if k not in a.skeleton.roots]
    np.testing.assert_array_equal(c.rotations[j.first + j.length :, others], b.rotations[b_in:, others])
    moved = place(b, j.b_move)
    np.testing.assert_allclose(c.translations[j.first + j.length :, 0], moved.translations[b_in:, 0], atol=1e-9)

    def acc(clip):
        p = fk.positions(clip) * clip.cm_per_unit
        return np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1)

    peak = np.maximum(acc(a.slice(0, a_out + 1)).max(0), acc(b.slice(b_in, b.n_frames)).max(0))
    assert (acc(c)[j.first - 2 : j.first + j.length].max(0) <= 1.5 * peak + 1e-9).all()
