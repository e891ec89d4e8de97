"""Quaternion algebra against scipy's Rotation (an independent implementation)."""

import itertools

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from core import quat

finite = st.floats(-1e3, 1e3, allow_nan=False)
quats = (
    arrays(np.float64, (5, 4), elements=st.floats(-1, 1))
    .filter(lambda a: np.all(np.linalg.norm(a, axis=-1) > 0.1))
    .map(quat.normalize)
)
vecs = arrays(np.float64, (5, 3), elements=finite)
angles = arrays(np.float64, (5, 3), elements=st.floats(-720, 720))


def R(q):
    return Rotation.from_quat(q, scalar_first=True)


def same_rotation(a, b, tol=1e-9):
    return np.all(np.abs(np.abs(np.sum(a * b, axis=-1)) - 1) < tol)


@given(quats, quats)
def test_mul_matches_scipy_composition(a, b):
    assert same_rotation(quat.mul(a, b), (R(a) * R(b)).as_quat(scalar_first=True))


@given(quats, vecs)
def test_mul_vec_matches_scipy_apply(q, v):
    np.testing.assert_allclose(quat.mul_vec(q, v), R(q).apply(v), atol=1e-9 * (1 + np.abs(v).max()))


@given(quats)
def test_inverse_and_matrix(q):
    np.testing.assert_allclose(quat.mul(q, quat.inv(q)), quat.identity(5), atol=1e-12)
    np.testing.assert_allclose(quat.to_matrix(q), R(q).as_matrix(), atol=1e-12)
    assert same_rotation(quat.from_matrix(quat.to_matrix(q)), q)


@given(quats)
def test_log_exp_inverse(q):
    q = quat.canonical(q)
    np.testing.assert_allclose(quat.exp(quat.log(q)), q, atol=1e-12)
    assert same_rotation(Rotation.from_rotvec(2 * quat.log(q)).as_quat(scalar_first=True), q)


@pytest.mark.parametrize(
    "order",
    ["".join(p) for p in itertools.permutations("XYZ")]
    + ["".join(p).lower() for p in itertools.permutations("XYZ")]
    + ["ZXZ", "XYX", "YZY", "zyz"],
)
@settings(max_examples=30)
@given(a=angles)
def test_euler_every_order_matches_scipy(order, a):
    ours = quat.from_euler(a, order, degrees=True)
    assert same_rotation(ours, Rotation.from_euler(order, a, degrees=True).as_quat(scalar_first=True))
    back = quat.from_euler(quat.to_euler(ours, order, degrees=True), order, degrees=True)
    assert same_rotation(back, ours, 1e-8)


def test_bvh_channel_order_is_intrinsic():
    # FORMATS.md: 'Zrotation Xrotation Yrotation' is Rz . Rx . Ry on column vectors
    z, x, y = 30.0, -50.0, 70.0
    q = quat.from_euler(np.array([z, x, y]), "ZXY", degrees=True)
    rz = Rotation.from_euler("z", z, degrees=True).as_matrix()
    rx = Rotation.from_euler("x", x, degrees=True).as_matrix()
    ry = Rotation.from_euler("y", y, degrees=True).as_matrix()
    np.testing.assert_allclose(quat.to_matrix(q), rz @ rx @ ry, atol=1e-12)


@given(quats, quats, st.floats(0, 1))
def test_slerp_endpoints_and_constant_speed(a, b, t):
    np.testing.assert_allclose(np.abs(np.sum(quat.slerp(a, b, 0.0) * a, -1)), 1, atol=1e-9)
    assert same_rotation(quat.slerp(a, b, 1.0), b, 1e-9)
    full = quat.angle_between(a, b)
    part = quat.angle_between(a, quat.slerp(a, b, t))
    np.testing.assert_allclose(part, t * full, atol=1e-6)


@given(quats, quats, quats, quats)
def test_squad_passes_through_its_keys(q0, q1, q2, q3):
    q = quat.unroll(np.stack([q0, q1, q2, q3]))
    s1 = quat.squad_control(q[0], q[1], q[2])
    s2 = quat.squad_control(q[1], q[2], q[3])
    assert same_rotation(quat.squad(q[1], q[2], s1, s2, 0.0), q[1], 1e-9)
    assert same_rotation(quat.squad(q[1], q[2], s1, s2, 1.0), q[2], 1e-9)


def test_squad_control_is_seed_eq_3_1():
    # s_i = exp(-(log(q_{i+1} q_i^-1) + log(q_{i-1} q_i^-1)) / 4) q_i, written with scipy
    rng = np.random.default_rng(1)
    qp, qi, qn = (Rotation.from_rotvec(rng.normal(size=3) * 0.5) for _ in range(3))
    lg = lambda r: r.as_rotvec() / 2  # quaternion log of a rotation: half its rotation vector
    expected = Rotation.from_rotvec(-2 * (lg(qn * qi.inv()) + lg(qp * qi.inv())) / 4) * qi
    ours = quat.squad_control(*(r.as_quat(scalar_first=True) for r in (qp, qi, qn)))
    assert same_rotation(ours, expected.as_quat(scalar_first=True))


@given(quats)
def test_unroll_keeps_rotations_and_neighbours_on_one_hemisphere(q):
    signs = np.where(np.arange(5) % 2, -1.0, 1.0)[:, None]
    u = quat.unroll(q * signs)
    assert same_rotation(u, q)
    assert np.all(np.sum(u[1:] * u[:-1], -1) >= 0)


@given(quats)
def test_cumulative_mul_is_the_sequential_product(d):
    p = quat.cumulative_mul(d)
    acc = d[0]
    for k in range(1, len(d)):
        acc = quat.mul(d[k], acc)
        assert same_rotation(p[k], acc)


@given(vecs, vecs)
@example(np.array([[1.0, 0.0, 0.0]]), np.array([[-1.0, 1e-5, 1e-5]]))  # all but opposite: found by hypothesis
@example(np.array([[1.0, 0.0, 0.0]]), np.array([[-1.0, 0.0, 0.0]]))
def test_between_takes_u_to_v(u, v):
    ok = (np.linalg.norm(u, axis=-1) > 1e-3) & (np.linalg.norm(v, axis=-1) > 1e-3)
    u, v = u[ok], v[ok]
    q = quat.between(u, v)
    un = u / np.linalg.norm(u, axis=-1, keepdims=True)
    vn = v / np.linalg.norm(v, axis=-1, keepdims=True)
    np.testing.assert_allclose(quat.mul_vec(q, un), vn, atol=1e-6)


def test_any_leading_shape():
    q = quat.normalize(np.random.default_rng(0).normal(size=(3, 4, 2, 4)))
    assert quat.mul(q, q).shape == q.shape
    assert quat.mul_vec(q, np.ones((3, 4, 2, 3))).shape == (3, 4, 2, 3)
    assert quat.to_euler(q, "ZXY").shape == (3, 4, 2, 3)
    assert quat.from_euler(np.zeros((3, 4, 2, 3)), "ZXY").shape == (3, 4, 2, 4)


@given(arrays(np.float64, (6, 3), elements=finite), arrays(np.float64, (6, 3), elements=finite))
def test_cross_is_numpys(a, b):
    assert np.array_equal(quat.cross(a, b), np.cross(a, b))
    assert np.array_equal(quat.cross(a[:1], b), np.cross(a[:1], b))  # broadcast
