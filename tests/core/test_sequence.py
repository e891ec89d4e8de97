"""The edit (core/sequence.py): cuts kept exactly, later cuts moved rigidly, transitions
between them, re-blending only what an edit touches, and the curves that flag a bad join.
On the project's own demo phrases."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core import demo, fk, io, quat
from core.resample import resample
from core.sequence import Cut, Renderer, Sequence, SequenceError, Transition, curves
from core.transition import database
from core.transition.distance import distance, joint_weights
from tests.core.transition_fixtures import CHAIN_BVH


@pytest.fixture(scope="module")
def clips():
    return [d.clip for d in demo.demos()]


@pytest.fixture(scope="module")
def db(clips):
    return database.build(clips, use_cache=False)


def three_cuts(mode="search", length=None):
    return Sequence(
        (Cut(0, 10, 200), Cut(1, 20, 300), Cut(0, 300, 500)),
        (Transition(mode, length, length), Transition("direct", 20)),
    )


def rigid_move(src_rot, src_tr, out_rot, out_tr, roots, cm_per_unit):
    """The yaw and ground shift taking the source's roots onto the output's, fitted on the
    first frame, and the worst miss (radians, cm) of that one move over every frame."""
    r = roots[0]
    q = quat.mul_inv(out_rot[0, r], src_rot[0, r])  # the yaw: out = yaw * src
    yaw = np.array([q[0], 0.0, q[2], 0.0])
    yaw /= np.linalg.norm(yaw)
    moved = quat.mul(yaw, src_rot[:, roots])
    ang = float(quat.angle_between(moved, out_rot[:, roots]).max())
    p = quat.mul_vec(yaw, src_tr[:, roots])
    shift = out_tr[0, roots] - p[0]
    miss = np.abs(out_tr[:, roots] - (p + shift)) * cm_per_unit
    return ang, float(miss.max()), shift


@pytest.mark.parametrize("mode", ["direct", "search", "graph"])
def test_cuts_are_kept_and_later_cuts_move_rigidly(clips, db, mode):
    seq = three_cuts(mode, 30)
    out = Renderer(db).render(seq, clips)
    assert len(out.cuts) == 3 and len(out.transitions) == 2
    roots = clips[0].skeleton.roots
    others = [j for j in range(clips[0].n_joints) if j not in roots]
    frame = 0
    for k, span in enumerate(out.cuts):
        cut = seq.cuts[span.cut]
        src = clips[cut.clip]
        assert span.start == frame and span.frames == cut.frames
        got_r = out.clip.rotations[span.start : span.start + span.frames]
        got_t = out.clip.translations[span.start : span.start + span.frames]
        want_r = src.rotations[cut.start : cut.end + 1]
        want_t = src.translations[cut.start : cut.end + 1]
        assert np.array_equal(got_r[:, others], want_r[:, others])  # exactly, in local rotations
        ang, miss, shift = rigid_move(want_r, want_t, got_r, got_t, roots, src.cm_per_unit)
        assert ang < 1e-9 and miss < 1e-9
        assert abs(shift[0, 1]) < 1e-9  # on the ground: no vertical move
        if k == 0:
            assert np.allclose(got_t, want_t) and np.allclose(got_r, want_r)
        frame += span.frames
        if k < 2:
            t = out.transitions[k]
            assert t.start == frame
            frame += t.frames
    assert frame == out.n_frames
    assert out.transitions[1].frames == 20 and out.transitions[1].mode == "direct"
    if mode != "direct":
        assert out.transitions[0].mode == mode and out.transitions[0].pieces


def test_each_cut_carries_on_from_where_the_transition_ends(clips, db):
    """The pose at a cut's first frame is near where the transition before it left off: the
    point-cloud distance of the two frames is a frame's step, not a jump across the floor."""
    out = Renderer(db).render(three_cuts("search", 30), clips)
    pos = fk.positions(out.clip) * out.clip.cm_per_unit
    w = joint_weights(out.clip.skeleton)
    for t in out.transitions:
        last, first = pos[t.start + t.frames - 1], pos[t.start + t.frames]
        plain = np.sqrt(np.average(np.sum((last - first) ** 2, axis=-1), weights=w))
        assert plain < 6.0, plain  # cm, no alignment allowed: it must already be there
        cost, _ = distance(last[None], first[None], w)
        assert np.sqrt(cost) < 6.0


def test_an_edit_reblends_only_the_transitions_it_touches(clips, db):
    r = Renderer(db)
    seq = three_cuts("search", 30)
    r.render(seq, clips)
    assert (r.blends_made, r.searches_made) == (2, 1)
    r.render(seq.with_transition(0, length=31), clips)  # the length tuned: no search again
    assert (r.blends_made, r.searches_made) == (3, 1)
    r.render(seq.with_cut(1, end=290), clips)  # cut 2's out-point: transition 2 only
    assert (r.blends_made, r.searches_made) == (4, 1)
    r.render(seq.with_cut(1, start=25), clips)  # cut 2's in-point: transition 1, searched anew
    assert (r.blends_made, r.searches_made) == (5, 2)
    r.render(seq, clips)  # back to the first: all remembered
    assert r.blends_made == 5
    r.render(seq.with_transition(0, searched=31, length=31), clips)  # "search again" at 31
    assert (r.blends_made, r.searches_made) == (6, 3)


def test_tuning_a_length_reuses_the_pieces_and_changes_only_that_transition(clips, db):
    r = Renderer(db)
    seq = three_cuts("search", 30)
    a = r.render(seq, clips)
    b = r.render(seq.with_transition(0, length=40), clips)
    assert b.transitions[0].frames == 40 and b.n_frames == a.n_frames + 10
    assert [p.start for p in b.transitions[0].pieces] == [p.start for p in a.transitions[0].pieces]
    # the first cut is untouched; the second cut keeps its local motion
    n0 = a.cuts[0].frames
    assert np.array_equal(a.clip.rotations[:n0], b.clip.rotations[:n0])
    s_a, s_b = a.cuts[1].start, b.cuts[1].start
    f = a.cuts[1].frames
    assert np.array_equal(a.clip.rotations[s_a : s_a + f, 1:], b.clip.rotations[s_b : s_b + f, 1:])


def test_auto_length_and_a_picked_piece(clips, db):
    r = Renderer(db)
    seq = three_cuts("search", None)
    auto = r.render(seq, clips).transitions[0]
    assert auto.frames > 1 and auto.searched is None and len(auto.pieces) > 3
    picked = r.render(seq.with_transition(0, pick=2), clips).transitions[0]
    assert picked.chosen.start == auto.pieces[2].start  # the picked piece leads
    assert picked.frames == auto.frames  # the length the best piece chose stays
    assert r.searches_made == 1


def test_without_a_database_search_joins_directly_and_says_so(clips):
    out = Renderer(None).render(three_cuts("search", 30), clips)
    t = out.transitions[0]
    assert t.mode == "direct" and t.asked == "search" and any("no motion database" in n for n in t.notes)


def test_a_missing_clip_leaves_its_cut_out(clips, db):
    seq = three_cuts("direct", 20)
    out = Renderer(db).render(seq, [clips[0], None])
    assert out.missing == [1]
    assert [c.cut for c in out.cuts] == [0, 2] and len(out.transitions) == 1
    assert Renderer(db).render(seq, [None, None]).clip is None


def test_bad_sequences_are_one_error_naming_the_cut(clips, db):
    r = Renderer(db)
    with pytest.raises(SequenceError, match=r"cut 2: frames 20-9999 are outside"):
        r.render(three_cuts().with_cut(1, end=9999), clips)
    other = io.loads(CHAIN_BVH.encode(), "chain.bvh")  # two joints, not the dancer's 31
    with pytest.raises(SequenceError, match="another skeleton"):
        r.render(Sequence((Cut(0, 0, 40), Cut(1, 0, 2)), (Transition("direct", 5),)), [clips[0], other])


def test_other_frame_rates_and_units_are_conformed(clips, db):
    """A 30 fps copy of a clip in metres joins a 60 fps clip in centimetres: its cut is
    resampled and rescaled, and its poses are those of the 30 fps clip at 60 fps."""
    src = clips[1]
    slow = resample(src, 30.0)
    metres = slow.with_motion(
        slow.rotations,
        slow.translations * 0.01,
        meters_per_unit=1.0,
        unit="m",
        skeleton=replace(slow.skeleton, offsets=slow.skeleton.offsets * 0.01),
    )
    seq = Sequence((Cut(0, 10, 200), Cut(1, 10, 150)), (Transition("direct", 20),))
    out = Renderer(None).render(seq, [clips[0], metres])
    span = out.cuts[1]
    assert out.clip.fps == clips[0].fps and span.frames == 281  # 30 fps frames 10-150 at 60 fps
    got = fk.positions(out.clip)[span.start : span.start + span.frames] * out.clip.cm_per_unit
    again = resample(slow, 60.0)
    want = fk.positions(again)[20:301] * again.cm_per_unit
    # the same poses up to the rigid move: compare shapes of the clouds about their roots
    rel_got = got - got[:, :1]
    rel_want = want - want[:, :1]
    yaw_free = np.linalg.norm(rel_got, axis=-1) - np.linalg.norm(rel_want, axis=-1)
    assert np.abs(yaw_free).max() < 1e-6


def test_curves_flag_a_pop_and_not_a_seamless_join(clips):
    """Joining a clip to its own next frame is seamless: nothing beyond the cuts' level. A
    one-frame transition from a pose to one far across the clip pops: flagged."""
    c = clips[0]
    smooth = Sequence((Cut(0, 0, 200), Cut(0, 202, 400)), (Transition("direct", 1),))
    cv = curves(Renderer(None).render(smooth, [c]))
    assert len(cv.flagged[0]) == 0, cv.flagged
    pop = Sequence((Cut(0, 0, 200), Cut(1, 250, 450)), (Transition("direct", 1, foot_lock=False),))
    out = Renderer(None).render(pop, [c, clips[1]])
    cv = curves(out)
    t = out.transitions[0]
    assert len(cv.flagged[0]) > 0 and cv.jump_cm[t.start : t.start + 3].max() > cv.jump_level
    assert cv.skate_cm.shape == (out.n_frames,) and cv.jump_cm.shape == (out.n_frames,)
    to_a, to_b = cv.seam_cm[0]
    assert to_a.shape == (t.frames,) and np.all(to_a >= 0) and np.all(to_b >= 0)


def test_each_transition_carries_its_warnings_in_the_outputs_frames(clips):
    """A join within one take says nothing of floors; a cut onto a B 30 cm up says floor,
    over its own transition's frames of the output; the warnings come back with a cached
    blend, moved with it."""
    c = clips[0]
    tr = clips[1].translations.copy()
    tr[:, 0, 1] += 30.0 / clips[1].cm_per_unit
    box = clips[1].with_motion(clips[1].rotations, tr)
    seq = Sequence(
        (Cut(0, 0, 200), Cut(0, 202, 400), Cut(1, 250, 450)),
        (Transition("direct", 1), Transition("direct", 30)),
    )
    r = Renderer(None)
    out = r.render(seq, [c, box])
    smooth, onto_box = out.transitions
    assert not {"floor", "flight"} & {w.kind for w in smooth.warnings}, smooth.warnings
    floor = [w for w in onto_box.warnings if w.kind == "floor"]
    assert len(floor) == 1 and floor[0].frames == (onto_box.start, onto_box.start + onto_box.frames - 1)
    for w in onto_box.warnings:
        assert onto_box.start - 1 <= w.frames[0] <= w.frames[1] <= onto_box.start + onto_box.frames
    rep = out.report()["transitions"]
    assert rep[1]["warnings"] == [w.as_json() for w in onto_box.warnings]
    made = r.blends_made
    # cut 1 one frame shorter: transition 2 is the same blend, its warnings one frame earlier
    again = r.render(seq.with_cut(0, end=199), [c, box])
    assert r.blends_made == made + 1  # only transition 1 re-blended
    assert [w.shifted(-1) for w in onto_box.warnings] == again.transitions[1].warnings


cut_st = st.builds(Cut, st.integers(0, 1), st.integers(0, 50), st.integers(60, 200))
trans_st = st.builds(
    Transition, st.sampled_from(["direct", "search", "graph"]), st.one_of(st.none(), st.integers(1, 90))
)


@settings(max_examples=200, deadline=None)
@given(st.lists(cut_st, min_size=1, max_size=6), st.data())
def test_edits_keep_one_transition_between_each_two_cuts(cuts, data):
    seq = Sequence()
    for c in cuts:
        seq = seq.append(c, data.draw(trans_st))
    ops = data.draw(st.lists(st.sampled_from(["insert", "remove", "move", "without"]), max_size=6))
    for op in ops:
        n = len(seq.cuts)
        if op == "insert":
            seq = seq.insert(data.draw(st.integers(0, n)), data.draw(cut_st), data.draw(trans_st))
        elif op == "remove" and n:
            seq = seq.remove(data.draw(st.integers(0, n - 1)))
        elif op == "move" and n:
            seq = seq.move(data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, n - 1)))
        elif op == "without":
            seq = seq.without_clip(data.draw(st.integers(0, 1)))
        assert len(seq.transitions) == max(len(seq.cuts) - 1, 0)
        assert all(c.clip >= 0 for c in seq.cuts)


def test_moving_a_cut_keeps_the_others_in_order():
    seq = Sequence().append(Cut(0, 0, 10)).append(Cut(1, 0, 10)).append(Cut(0, 20, 30))
    moved = seq.move(2, 0)
    assert [c.start for c in moved.cuts] == [20, 0, 0] and moved.cuts[1].clip == 0
    assert seq.remove(0).cuts == seq.cuts[1:]
    assert seq.without_clip(0).cuts == (Cut(0, 0, 10),)


def test_a_cut_of_another_rig_is_retargeted_onto_the_first_cuts(clips, db):
    """A clip of another humanoid rig (other names, no hip joints or fingers, an A-pose,
    1.1 times the size) cut into a sequence is put on the first cut's rig, and says so."""
    from tests.core.test_rigs_database import _bandai_like

    other = _bandai_like(clips[1])
    seq = Sequence((Cut(0, 0, 150), Cut(1, 20, 180)), (Transition("direct", 20),))
    out = Renderer(db).render(seq, [clips[0], other])
    assert out.clip is not None and out.clip.skeleton.names == clips[0].skeleton.names
    assert any("cut 2:" in n and "retargeted onto cut 1's" in n for n in out.notes)
    same = Renderer(db).render(seq, [clips[0], clips[1]])
    span = out.cuts[1]
    mine = fk.positions(out.clip)[span.start : span.start + span.frames]
    theirs = fk.positions(same.clip)[span.start : span.start + span.frames]
    # the same dance on the first cut's rig: within the feet's hold of the round trip
    assert np.percentile(np.linalg.norm(mine - theirs, axis=-1) * out.clip.cm_per_unit, 95) < 2.0
