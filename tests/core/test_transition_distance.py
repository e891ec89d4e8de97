"""The Kovar-Gleicher distance (thesis eq. 5.1) against a brute-force minimisation, its
invariances, the fast paths against the plain one, and the mirror."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

from core import demo, fk
from core.transition import distance as D
from core.transition import mirror


def _brute(a, b, w):
    """min over theta, x0, z0 of the weighted mean square, by search: for each yaw the best
    slide is the weighted mean of what is left in x and z (least squares), the yaw sampled
    every 0.1 degree, then refined by a bounded scalar search around the best sample."""
    k = a.shape[0]
    ww = np.broadcast_to(w, a.shape[:2])

    def at(theta):
        t = np.asarray(theta, float)[..., None, None]
        c, s = np.cos(t), np.sin(t)
        dx = a[..., 0] - (c * b[..., 0] + s * b[..., 2])  # b yawed by theta about +y
        dz = a[..., 2] - (-s * b[..., 0] + c * b[..., 2])
        dy = a[..., 1] - b[..., 1]
        mean = lambda d: (ww * d).sum(axis=(-2, -1), keepdims=True) / ww.sum()  # noqa: E731
        r = (dx - mean(dx)) ** 2 + (dz - mean(dz)) ** 2 + dy**2
        return (ww * r).sum(axis=(-2, -1)) / (w.sum() * k)

    grid = np.linspace(-np.pi, np.pi, 3600, endpoint=False)
    costs = at(grid)
    t0 = grid[int(np.argmin(costs))]
    step = grid[1] - grid[0]
    r = minimize_scalar(
        lambda t: float(at(t)), bounds=(t0 - step, t0 + step), method="bounded", options={"xatol": 1e-12}
    )
    return min(float(r.fun), float(costs.min()))


clouds = st.tuples(st.integers(1, 4), st.integers(2, 6), st.integers(0, 2**32 - 1))


@settings(max_examples=25, deadline=None)
@given(clouds)
def test_closed_form_equals_brute_force_minimum(shape):
    k, J, seed = shape
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(k, J, 3)) * 40 + rng.normal(size=3) * 100
    b = rng.normal(size=(k, J, 3)) * 40 + rng.normal(size=3) * 100
    w = rng.uniform(0.1, 3.0, J)
    cost, al = D.distance(a, b, w)
    best = _brute(a, b, w)
    assert cost == pytest.approx(best, rel=1e-6, abs=1e-6)
    # the alignment returned attains the cost
    attained = (w * ((a - al.apply(b)) ** 2).sum(-1)).sum() / (w.sum() * k)
    assert attained == pytest.approx(cost, rel=1e-9, abs=1e-9)


@settings(max_examples=25, deadline=None)
@given(clouds, st.floats(-np.pi, np.pi), st.floats(-500, 500), st.floats(-500, 500), st.booleans())
def test_invariant_to_yawing_and_sliding_either_cloud(shape, theta, x, z, which):
    k, J, seed = shape
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(k, J, 3)) * 40
    b = rng.normal(size=(k, J, 3)) * 40
    w = rng.uniform(0.1, 3.0, J)
    cost, _ = D.distance(a, b, w)
    move = D.Alignment(np.array(theta), np.array(x), np.array(z))
    if which:
        cost2, _ = D.distance(move.apply(a), b, w)
    else:
        cost2, _ = D.distance(a, move.apply(b), w)
    assert cost2 == pytest.approx(cost, rel=1e-7, abs=1e-7)


def test_a_cloud_against_itself_moved_is_zero_and_the_move_is_found():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(5, 8, 3)) * 30
    move = D.Alignment(np.array(0.7), np.array(120.0), np.array(-45.0))
    cost, al = D.distance(a, move.apply(a), np.ones(8))
    assert cost == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(al.apply(move.apply(a)), a, atol=1e-9)
    # composition and inverse
    np.testing.assert_allclose(move.inverse().apply(move.apply(a)), a, atol=1e-9)
    other = D.Alignment(np.array(-1.9), np.array(3.0), np.array(7.0))
    np.testing.assert_allclose(move.then(other).apply(a), other.apply(move.apply(a)), atol=1e-9)


def test_sliding_and_frames_equal_the_plain_distance():
    rng = np.random.default_rng(1)
    P = rng.normal(size=(120, 7, 3)) * 40 + np.array([300.0, 90.0, -200.0])
    w = rng.uniform(0.2, 2.0, 7)
    q = rng.normal(size=(4, 7, 3)) * 40
    cost, al = D.sliding(q, P, w)
    for f in range(0, 117, 7):
        c, a = D.distance(q, P[f : f + 4], w)
        assert cost[f] == pytest.approx(c, rel=1e-9, abs=1e-8)
        assert np.angle(np.exp(1j * (al.theta[f] - a.theta))) == pytest.approx(0.0, abs=1e-9)
    assert np.isinf(cost[-3:]).all()  # windows running past the end
    fr = D.Frames(P, w)
    ia, ib = rng.integers(0, 115, 40), rng.integers(0, 115, 40)
    c2, a2 = fr.between(ia, ib, 5)
    for i in range(40):
        c, a = D.distance(P[ia[i] : ia[i] + 5], P[ib[i] : ib[i] + 5], w)
        assert c2[i] == pytest.approx(c, rel=1e-7, abs=1e-7)
        assert a2.x[i] == pytest.approx(float(a.x), abs=1e-6)


def test_default_weights_feet_and_hips_over_fingers():
    sk = demo.skeleton()
    w = D.joint_weights(sk)
    by = dict(zip(sk.names, w))
    assert by["Hips"] > by["LeftHandIndex1"] and by["LeftFoot"] > by["LThumb"]
    assert by["LeftFoot"] >= by["LeftArm"] and by["RightFoot"] == by["LeftFoot"]
    assert by["LeftToeBase_End"] < by["LeftToeBase"]  # End Sites: a share of their parent's
    w2 = D.joint_weights(sk, {"foot": 9.0})
    assert dict(zip(sk.names, w2))["LeftFoot"] == 9.0


def test_mirror_of_the_demo_clip():
    clip = demo.step_touch().clip.slice(0, 60)
    sym = mirror.symmetry(clip.skeleton)
    assert sym is not None and sym.axis == 0  # left and right differ in X
    m = mirror.clip(clip, sym)
    np.testing.assert_allclose(fk.positions(m), mirror.vectors(fk.positions(clip), sym), atol=1e-9)
    back = mirror.clip(m, sym)
    np.testing.assert_allclose(np.abs(np.sum(back.rotations * clip.rotations, -1)), 1.0, atol=1e-12)
    names = clip.skeleton.names
    assert names[sym.twin[names.index("LHipJoint")]] == "RHipJoint"
    assert names[sym.twin[names.index("LThumb_End")]] == "RThumb_End"
