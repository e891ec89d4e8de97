"""Cut points the data suggests (core.transition.match): the grid against the plain
distance, its minima against a brute-force loop, coarse to fine against full, and the
errors a user meets."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core import demo, fk
from core.resample import resample
from core.transition import distance as D
from core.transition import match as M
from core.transition.ends import window_frames
from core.transition.metrics import POP


@pytest.fixture(scope="module")
def clips():
    return demo.step_touch(30.0).clip, demo.box_turn(30.0).clip


def _brute(a, b, rows, cols, top, gap):
    """Every cell by distance.distance on the windows centred on its frames (the search's
    function), its local minima by a loop over the 8 neighbours, then the greedy pick."""
    k = window_frames(a.fps)
    h = (k - 1) // 2
    pa = fk.positions(a) * a.cm_per_unit
    pb = fk.positions(b) * b.cm_per_unit
    w = D.joint_weights(a.skeleton)
    g = np.empty((len(rows), len(cols)))
    for i, f in enumerate(rows):
        for j, e in enumerate(cols):
            g[i, j] = D.distance(pa[f - h : f - h + k], pb[e - h : e - h + k], w)[0]
    found = []
    for i in range(len(rows)):
        for j in range(len(cols)):
            near = [
                g[i + di, j + dj]
                for di in (-1, 0, 1)
                for dj in (-1, 0, 1)
                if (di or dj) and 0 <= i + di < len(rows) and 0 <= j + dj < len(cols)
            ]
            if all(g[i, j] <= v for v in near):
                found.append((g[i, j], rows[i], cols[j]))
    found.sort()
    out: list[tuple[int, int, float]] = []
    for v, f, e in found:
        if len(out) >= top:
            break
        if all(abs(f - o[0]) >= gap and abs(e - o[1]) >= gap for o in out):
            out.append((f, e, float(np.sqrt(v))))
    return g, out


def test_the_grid_is_the_plain_distance_at_every_step():
    rng = np.random.default_rng(3)
    P = np.cumsum(rng.normal(size=(70, 6, 3)) * 8, 0) + np.array([3000.0, 90.0, -2000.0])
    Q = np.cumsum(rng.normal(size=(60, 6, 3)) * 8, 0) + np.array([-400.0, 90.0, 250.0])
    w = rng.uniform(0.0, 2.0, 6)
    for k, step in ((1, 1), (5, 1), (12, 1), (5, 2), (12, 5), (3, 5)):
        g = D.Frames(P, w).grid(D.Frames(Q, w), 3, 7, 2, 6, k, step)
        ref = [[D.distance(P[3 + step * i :][:k], Q[2 + step * j :][:k], w)[0] for j in range(6)] for i in range(7)]
        np.testing.assert_allclose(g, ref, rtol=1e-6, atol=1e-3)


def test_the_minima_are_those_of_a_brute_force_loop(clips):
    a, b = clips
    rows, cols = np.arange(40, 100), np.arange(70, 125)
    _, want = _brute(a, b, rows, cols, top=6, gap=8)
    got = M.compute(a, b, (40, 99), (70, 124), top=6, min_gap_s=8 / 30)
    assert [(m.a_out, m.b_in) for m in got.matches] == [(f, e) for f, e, _ in want]
    assert [m.distance_cm for m in got.matches] == pytest.approx([d for _, _, d in want], rel=1e-9)
    assert got.stride == 1 and got.cost.shape == (60, 55)


@settings(max_examples=12, deadline=None)
@given(st.integers(1, 60), st.integers(0, 60), st.integers(60, 3000))
def test_coarse_to_fine_finds_the_minima_of_the_full_grid(clips, a0, b0, work):
    a, b = clips
    full = M.compute(a, b, (a0, a0 + 80), (b0, b0 + 90), top=5, min_gap_s=0.25)
    coarse = M.compute(a, b, (a0, a0 + 80), (b0, b0 + 90), top=5, min_gap_s=0.25, work=work)
    assert coarse.stride > 1
    assert [(m.a_out, m.b_in) for m in coarse.matches] == [(m.a_out, m.b_in) for m in full.matches]
    assert [m.distance_cm for m in coarse.matches] == pytest.approx([m.distance_cm for m in full.matches])


def test_matches_are_apart_best_first_and_in_the_ranges(clips):
    a, b = clips
    r = M.compute(a, b, top=8, min_gap_s=0.5)
    assert len(r.matches) == 8
    d = [m.distance_cm for m in r.matches]
    assert d == sorted(d)
    for i, m in enumerate(r.matches):
        assert r.a_range[0] <= m.a_out <= r.a_range[1] and r.b_range[0] <= m.b_in <= r.b_range[1]
        for o in r.matches[:i]:
            assert abs(m.a_out - o.a_out) >= 15 and abs(m.b_in - o.b_in) >= 15
    # a frame whose centred window does not fit has no distance: the ranges say so
    h = (window_frames(30.0) - 1) // 2
    assert r.a_range == (h, a.n_frames - window_frames(30.0) + h)


def test_a_take_against_itself_matches_other_moments_not_the_same_one(clips):
    a, _ = clips
    r = M.compute(a, a, (40, 200), (40, 200), top=4, min_gap_s=0.3)
    assert r.cm[np.arange(len(r.a_frames)), np.arange(len(r.b_frames))] == pytest.approx(0.0, abs=1e-3)
    assert r.matches and all(abs(m.a_out - m.b_in) >= 9 for m in r.matches)
    # a copy of the take is another clip: its same moments are matches
    other = resample(a, 30.0).slice(0, a.n_frames)
    other.source = None
    r2 = M.compute(a, other, (40, 200), (40, 200), top=10, min_gap_s=0.3)
    assert any(m.a_out == m.b_in and m.distance_cm < 1e-3 for m in r2.matches)


def test_b_at_another_rate_is_matched_at_a_s_and_reported_in_its_own_frames(clips):
    a, b = clips
    b60 = resample(b, 60.0)
    r30 = M.compute(a, b, (40, 99), (70, 124), top=4)
    r60 = M.compute(a, b60, (40, 99), (140, 248), top=4)
    for m, n in zip(r30.matches, r60.matches):
        assert n.a_out == m.a_out and abs(n.b_in - 2 * m.b_in) <= 1
        assert n.distance_cm == pytest.approx(m.distance_cm, abs=0.5)


def test_different_skeletons_and_empty_ranges_say_so(clips):
    a, _ = clips
    other = resample(demo.step_touch(30.0).clip, 30.0)
    other.skeleton.parents = other.skeleton.parents.copy()
    other.skeleton.parents[-1] = 0
    with pytest.raises(ValueError, match="different skeletons"):
        M.compute(a, other)
    with pytest.raises(ValueError, match="no frame in A's range 0:1"):
        M.compute(a, a, (0, 1), None)
    with pytest.raises(ValueError, match="no frame in B's range"):
        M.compute(a, a, None, (a.n_frames + 5, a.n_frames + 9))


def test_snap_finds_the_best_match_within_a_second(clips):
    a, b = clips
    r = M.compute(a, b, (60, 120), (60, 120), top=1)
    best = r.matches[0]
    got = M.snap(a, 90, b, 90, within_s=1.0).match
    assert got is not None and got.pop is not None
    if got.pop <= POP:  # the best match, unless its direct join pops
        assert (got.a_out, got.b_in) == (best.a_out, best.b_in)
