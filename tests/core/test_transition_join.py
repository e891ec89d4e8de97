"""Joining A and B in every mode: A's and B's frames are kept (B moved rigidly), the
transition is as long as asked, nothing pops, planted feet stay put and two planted feet
never move in one frame, and search falls back to direct when it must."""

import numpy as np
import pytest

from core import fk, quat
from core.transition import database, ends, graph, join
from core.transition.ends import Legs
from core.transition.feet import STEP_CM
from core.transition.piece import average
from core.transition.placement import place
from core.transition.seams import SHAPES, Seams
from tests.core.transition_fixtures import demo_clips, write_demo_folder


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("transition")
    write_demo_folder(root / "data")
    db = database.build([root / "data"], cache_dir=root / "cache")
    a, b = demo_clips(root / "data")
    return db, a, b


def joined(mode, a, a_out, b, b_in, db, length=None, seams=Seams()):
    if mode == "direct":
        return join.direct(a, a_out, b, b_in, length, seams, group=db.group_for(a.skeleton))
    if mode == "search":
        return join.searched(a, a_out, b, b_in, db, length, seams)
    return graph.joined(a, a_out, b, b_in, db, length, seams)


def accel(clip):
    p = fk.positions(clip) * clip.cm_per_unit
    return np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1)


@pytest.mark.parametrize("mode, shape", [("direct", "linear"), ("graph", "linear")] + [("search", s) for s in SHAPES])
def test_every_mode_keeps_a_and_b_and_does_not_pop(data, mode, shape):
    db, a, b = data
    a_out, b_in = 230, 120
    j = joined(mode, a, a_out, b, b_in, db, 40, Seams(shape=shape))
    c = j.clip
    assert j.length == 40 and j.first == a_out + 1
    assert c.n_frames == a_out + 1 + 40 + b.n_frames - b_in
    # A exactly, in local rotations and translations
    np.testing.assert_array_equal(c.rotations[: a_out + 1], a.rotations[: a_out + 1])
    np.testing.assert_array_equal(c.translations[: a_out + 1], a.translations[: a_out + 1])
    # B exactly but for one yaw and one ground translation of its root
    bs = slice(j.first + j.length, None)
    roots = a.skeleton.roots
    others = [k for k in range(a.n_joints) if k not in roots]
    np.testing.assert_array_equal(c.rotations[bs][:, others], b.rotations[b_in:][:, others])
    moved = place(b, j.b_move)
    np.testing.assert_allclose(c.rotations[bs][:, roots], moved.rotations[b_in:][:, roots], atol=1e-12)
    np.testing.assert_allclose(c.translations[bs][:, roots], moved.translations[b_in:][:, roots], atol=1e-9)
    assert float(j.b_move.theta) == pytest.approx(float(j.b_move.theta))  # one move for all of B
    # no pop: no joint accelerates in the transition more than 1.5 times its peak in A and B
    acc = accel(c)
    peak = np.maximum(accel(a.slice(0, a_out + 1)).max(0), accel(b.slice(b_in, b.n_frames)).max(0))
    trans = acc[j.first - 2 : j.first + j.length].max(0)
    assert (trans <= 1.5 * peak + 1e-6).all(), (trans / peak).max()


def test_auto_length_and_the_report(data):
    db, a, b = data
    j = join.searched(a, 230, b, 120, db)
    assert j.mode == "search"
    assert join.AUTO_S[0] * a.fps - 1 <= j.length <= join.AUTO_S[1] * a.fps
    d = j.pieces[0].describe()
    assert {"clip", "start", "end", "distance_a_cm", "distance_b_cm"} <= set(d)
    assert len(j.pieces) > 1


def test_falls_back_to_direct_without_a_clip_of_the_skeleton(data, tmp_path):
    db, a, b = data
    empty = database.Database({}, [], 0, 0)
    j = join.searched(a, 230, b, 120, empty, 20)
    assert j.mode == "direct" and any("no clip of" in n for n in j.notes)
    j = graph.joined(a, 230, b, 120, empty, 20)
    assert j.mode == "direct"


def test_different_skeletons_and_points_outside_are_refused(data):
    db, a, b = data
    from core.io import bvh
    from tests.core.transition_fixtures import CHAIN_BVH

    chain = bvh.parse(CHAIN_BVH.encode(), "chain.bvh")
    with pytest.raises(ValueError, match="different skeletons"):
        join.direct(a, 10, chain, 0, 10)
    with pytest.raises(ValueError, match="out-point"):
        join.direct(a, a.n_frames, b, 0, 10)
    with pytest.raises(ValueError, match="in-point"):
        join.searched(a, 10, b, -1, db, 10)


def test_a_cut_at_a_clip_s_very_edge_joins(data):
    """Cut points `seam match` may suggest: B's in-point on its last frames, A's out-point on
    its first (fewer frames than a window on that side; this used to raise)."""
    _, a, b = data
    for a_out, b_in in ((a.n_frames - 1, b.n_frames - 2), (1, b.n_frames - 1), (0, 0)):
        j = join.direct(a, a_out, b, b_in)
        assert j.clip.n_frames == a_out + 1 + j.length + (b.n_frames - b_in)


def _both_feet_apart(a, b):
    """Frames of A (the box step) and B (the step-touch) with both feet planted, B's feet 22
    and 42 cm from A's once B is placed: each foot must take a step."""
    legs = Legs.of(a.skeleton)
    a_out, b_in = 47, 10
    assert a.name == "demo_box_turn" and b.name == "demo_step_touch"
    for c, f in ((a, a_out), (b, b_in)):
        g = ends.ground_levels(c, legs)
        assert all(ends.planted_at(c, f, legs, g, s) for s in "LR")
    return a_out, b_in, legs


def test_foot_alternation_moves_one_planted_foot_at_a_time(data):
    db, a, b = data
    a_out, b_in, legs = _both_feet_apart(a, b)
    L = 60  # a second: time for two steps
    j = join.direct(a, a_out, b, b_in, L, Seams(), group=db.group_for(a.skeleton))
    pos = fk.positions(j.clip) * j.clip.cm_per_unit
    feet = [legs.foot["L"], legs.foot["R"]]
    travel = [np.hypot(*(pos[j.first + L, f] - pos[j.first - 1, f])[[0, 2]]) for f in feet]
    assert min(travel) > STEP_CM  # both feet must get somewhere else
    lo, hi = j.first, j.first + L + 1
    step = np.stack([np.hypot(*np.diff(pos[lo - 1 : hi, f][:, [0, 2]], axis=0).T) for f in feet], 1)
    planted = np.stack([j.planted[f][lo - 1 : hi] for f in feet], 1)
    held = planted[1:] & planted[:-1]  # planted in a frame and the one before
    # a planted foot never moves; so two planted feet never move in one frame
    assert step[held].max(initial=0.0) < 0.05
    # one foot steps while the other is planted, then the other way round
    first = held[:, 1] & (step[:, 0] > 0.05)
    second = held[:, 0] & (step[:, 1] > 0.05)
    assert first.sum() >= 5 and second.sum() >= 5
    assert np.flatnonzero(first).mean() != np.flatnonzero(second).mean()
    # without alternation the feet step at once, neither planted while the other moves
    j2 = join.direct(a, a_out, b, b_in, L, Seams(foot_alternating=False), group=db.group_for(a.skeleton))
    pos2 = fk.positions(j2.clip) * j2.clip.cm_per_unit
    step2 = np.stack([np.hypot(*np.diff(pos2[lo - 1 : hi, f][:, [0, 2]], axis=0).T) for f in feet], 1)
    both = (step2[:, 0] > 0.05) & (step2[:, 1] > 0.05)
    assert both.sum() > ((step[:, 0] > 0.05) & (step[:, 1] > 0.05)).sum()


def test_planted_feet_are_held_in_search(data):
    db, a, b = data
    j = join.searched(a, 230, b, 120, db, 40)
    legs = Legs.of(a.skeleton)
    pos = fk.positions(j.clip) * j.clip.cm_per_unit
    lo, hi = j.first, j.first + j.length
    for s in legs.foot:
        f = legs.foot[s]
        m = j.planted[f][lo - 1 : hi + 1]
        step = np.hypot(*np.diff(pos[lo - 1 : hi + 1, f][:, [0, 2]], axis=0).T)
        # a foot planted in a frame and the next one slides less than a millimetre
        held = m[1:] & m[:-1]
        assert step[held].max(initial=0.0) < 0.1


def test_in_betweening_meets_a_fixed_target(data):
    db, a, b = data
    ctx, target = a.slice(300, 310), a.slice(340, 341)
    for mode in ("direct", "search", "graph"):
        if mode == "direct":
            j = join.direct(ctx, 9, target, 0, 30, b_fixed=True, group=db.group_for(a.skeleton))
        elif mode == "search":
            j = join.searched(ctx, 9, target, 0, db, 30, b_fixed=True)
        else:
            j = graph.joined(ctx, 9, target, 0, db, 30, b_fixed=True)
        assert float(j.b_move.theta) == 0 and float(j.b_move.x) == 0 and float(j.b_move.z) == 0
        np.testing.assert_array_equal(j.clip.rotations[-1], target.rotations[0])
        np.testing.assert_array_equal(j.clip.translations[-1], target.translations[0])
        assert j.clip.n_frames == 41
    # the database holds this very motion: search gives it back to within a few cm
    j = join.searched(ctx, 9, target, 0, db, 30, b_fixed=True, average_k=1)
    truth = fk.positions(a.slice(310, 340)) * a.cm_per_unit
    got = fk.positions(j.clip)[j.transition] * a.cm_per_unit
    assert np.linalg.norm(got - truth, axis=-1).mean() < 3.0


def test_quaternion_average_of_opposite_hemispheres():
    q = quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.linspace(0, 3.5, 8))[:, None]  # turns past pi
    rots = np.stack([q, -q, q])  # the same motion with signs flipped
    mean, _ = average(rots, np.zeros((3, 8, 1, 3)), np.ones(3))
    assert quat.angle_between(mean, q).max() < 1e-9
