"""Batched quaternion algebra. Quaternions are float arrays (..., 4) in (w, x, y, z).

Every function takes any leading shape and broadcasts; none loops over frames.
Rotations act on column vectors: mul(a, b) applies b first, then a.
"""

from __future__ import annotations

import warnings

import numpy as np

# scipy's Rotation is imported where it is used: loading scipy.spatial takes 0.4 s, half of a
# `seam info`'s run, and only matrices and Euler angles out need it

_EPS = 1e-12


def identity(shape=()) -> np.ndarray:
    shape = (shape,) if isinstance(shape, (int, np.integer)) else tuple(shape)
    q = np.zeros(shape + (4,))
    q[..., 0] = 1.0
    return q


def norm(v: np.ndarray) -> np.ndarray:
    """Euclidean length over the last axis, (...): np.linalg.norm's, at a third of its cost
    (no reduction machinery, one pass of products)."""
    v = np.asarray(v, float)
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def normalize(q: np.ndarray) -> np.ndarray:
    return q / np.maximum(norm(q), _EPS)[..., None]


def _product_table() -> np.ndarray:
    """T with (a b)_i = sum_jk T_ijk a_j b_k: the Hamilton product as one tensor."""
    t = np.zeros((4, 4, 4))
    for i, j, k, sign in (
        (0, 0, 0, 1), (0, 1, 1, -1), (0, 2, 2, -1), (0, 3, 3, -1),
        (1, 0, 1, 1), (1, 1, 0, 1), (1, 2, 3, 1), (1, 3, 2, -1),
        (2, 0, 2, 1), (2, 1, 3, -1), (2, 2, 0, 1), (2, 3, 1, 1),
        (3, 0, 3, 1), (3, 1, 2, 1), (3, 2, 1, -1), (3, 3, 0, 1),
    ):  # fmt: skip
        t[i, j, k] = sign
    return t


_PRODUCT = _product_table()
_SMALL = 256  # quaternions: below this, one einsum call beats thirty array operations


def mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size <= 4 * _SMALL and b.size <= 4 * _SMALL:
        return np.einsum("ijk,...j,...k->...i", _PRODUCT, a, b)
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def inv(q: np.ndarray) -> np.ndarray:
    """Inverse of a unit quaternion (its conjugate)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def inv_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return mul(inv(a), b)


def mul_inv(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return mul(a, inv(b))


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of vectors (..., 3), broadcast; what np.cross computes, without its axis
    handling, which costs more than the products on the small arrays of IK and FK."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = ay * bz - az * by
    out[..., 1] = az * bx - ax * bz
    out[..., 2] = ax * by - ay * bx
    return out


def mul_vec(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors v (..., 3) by q."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * cross(u, v)
    return v + w * t + cross(u, t)


def log(q: np.ndarray) -> np.ndarray:
    """Logarithm of a unit quaternion: axis * half angle, shape (..., 3)."""
    q = np.asarray(q, float)
    v = q[..., 1:]
    w = q[..., 0]
    n = norm(v)
    # half / n tends to 1 / w as n -> 0 (w is then close to +-1)
    small = n < 1e-9
    scale = np.divide(np.arctan2(n, w), n, out=np.ones_like(n), where=~small)
    if small.any():
        scale[small] = 1.0 / w[small]
    return v * scale[..., None]


def exp(v: np.ndarray) -> np.ndarray:
    """Exponential of a pure quaternion (..., 3): inverse of log."""
    v = np.asarray(v, float)
    n2 = np.einsum("...i,...i->...", v, v)
    n = np.sqrt(n2)
    # sin(n) / n, by its series where the division loses digits (the error is below n^4 / 120)
    small = n < 1e-4
    s = np.sin(n, out=np.empty_like(n))
    np.divide(s, n, out=s, where=~small)
    if small.any():
        s[small] = 1.0 - n2[small] / 6.0
    out = np.empty(v.shape[:-1] + (4,))
    out[..., 0] = np.cos(n)
    np.multiply(v, s[..., None], out=out[..., 1:])
    return out


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def slerp(a: np.ndarray, b: np.ndarray, t, shortest: bool = True) -> np.ndarray:
    """Spherical linear interpolation from a (t=0) to b (t=1)."""
    t = np.asarray(t, dtype=float)
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = np.einsum("...i,...i->...", a, b)
    sign = None
    if shortest:
        sign = np.where(d < 0, -1.0, 1.0)
        d = d * sign
    d = np.clip(d, -1.0, 1.0)
    theta = np.arccos(d)
    s = np.sqrt(np.maximum(1.0 - d * d, 0.0))  # sin(theta), theta in [0, pi]
    near = s < 1e-6
    s_safe = np.where(near, 1.0, s)
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / s_safe)
    wb = np.where(near, t, np.sin(t * theta) / s_safe)
    if sign is not None:
        wb = wb * sign
    out = wa[..., None] * a + wb[..., None] * b
    return normalize(out)


def squad_control(q_prev: np.ndarray, q: np.ndarray, q_next: np.ndarray) -> np.ndarray:
    """Squad inner control point s_i, seed eq. 3.1:
    s_i = exp(-(log(q_{i+1} q_i^-1) + log(q_{i-1} q_i^-1)) / 4) q_i."""
    return mul(exp(-(log(mul_inv(q_next, q)) + log(mul_inv(q_prev, q))) / 4.0), q)


def squad(q0: np.ndarray, q1: np.ndarray, s0: np.ndarray, s1: np.ndarray, t) -> np.ndarray:
    """Spherical quadrangle interpolation between q0 and q1 with controls s0, s1."""
    t = np.asarray(t, dtype=float)
    return slerp(
        slerp(q0, q1, t, shortest=False), slerp(s0, s1, t, shortest=False), 2.0 * t * (1.0 - t), shortest=False
    )


def unroll(q: np.ndarray, axis: int = 0) -> np.ndarray:
    """Flip signs along `axis` so that neighbours lie on the same hemisphere."""
    q = np.moveaxis(np.asarray(q, dtype=float), axis, 0)
    if q.shape[0] < 2:
        return np.moveaxis(q.copy(), 0, axis)
    d = np.sum(q[1:] * q[:-1], axis=-1)
    sign = np.concatenate([np.ones((1,) + d.shape[1:]), np.where(d < 0, -1.0, 1.0)], axis=0)
    out = q * np.cumprod(sign, axis=0)[..., None]
    return np.moveaxis(out, 0, axis)


def cumulative_mul(d: np.ndarray, axis: int = 0) -> np.ndarray:
    """Prefix products from the left along `axis`: P_k = d_k d_(k-1) ... d_0.
    A doubling scan: log2(n) vectorised steps instead of n sequential products."""
    p = np.moveaxis(np.asarray(d, dtype=float), axis, 0).copy()
    step = 1
    while step < p.shape[0]:
        p[step:] = mul(p[step:], p[:-step])
        step *= 2
    return np.moveaxis(p, 0, axis)


def canonical(q: np.ndarray) -> np.ndarray:
    """The representative with w >= 0."""
    return np.where(q[..., :1] < 0, -q, q)


def angle(q: np.ndarray) -> np.ndarray:
    """Rotation angle in radians, in [0, pi]."""
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle in radians of the rotation taking a to b."""
    return angle(inv_mul(a, b))


def to_matrix(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        axis=-1,
    ).reshape(q.shape[:-1] + (3, 3))


def from_matrix(m: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) to quaternions (scipy orthonormalises first)."""
    m = np.asarray(m, dtype=float)
    flat = m.reshape(-1, 3, 3)
    from scipy.spatial.transform import Rotation

    q = Rotation.from_matrix(flat).as_quat(scalar_first=True)
    return q.reshape(m.shape[:-2] + (4,))


def from_axis_angle(axis: np.ndarray, angle_rad) -> np.ndarray:
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), _EPS)
    half = 0.5 * np.asarray(angle_rad, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def to_axis_angle(q: np.ndarray):
    q = canonical(q)
    v = log(q)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    axis = np.where(n > 1e-12, v / np.maximum(n, 1e-300), np.array([1.0, 0.0, 0.0]))
    return axis, 2.0 * n[..., 0]


def between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Shortest rotation taking direction u to direction v."""
    u = u / np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), _EPS)
    v = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), _EPS)
    # by the half-way direction h: (u . h, u x h) is the rotation, exact to rounding even
    # when v is all but opposite to u (1 + u . v would lose every digit there)
    h = u + v
    n = np.linalg.norm(h, axis=-1, keepdims=True)
    h = h / np.maximum(n, _EPS)
    q = np.concatenate([np.sum(u * h, axis=-1, keepdims=True), cross(u, h)], axis=-1)
    # antiparallel: any axis orthogonal to u
    anti = n[..., 0] < 1e-12
    if np.any(anti):
        ortho = cross(u, np.array([1.0, 0.0, 0.0]))
        small = np.linalg.norm(ortho, axis=-1, keepdims=True) < 1e-6
        ortho = np.where(small, cross(u, np.array([0.0, 1.0, 0.0])), ortho)
        q = np.where(anti[..., None], np.concatenate([np.zeros(q.shape[:-1] + (1,)), ortho], axis=-1), q)
    return normalize(q)


_AXIS = {"X": 0, "Y": 1, "Z": 2}


def _check_order(order: str) -> str:
    if len(order) != 3 or not (order.isupper() or order.islower()) or any(ch.upper() not in _AXIS for ch in order):
        raise ValueError(
            f"Euler order must be three of X, Y, Z, all upper (intrinsic) or all lower (extrinsic) case, not {order!r}"
        )
    return order


def _lin(a, x, b, y):
    """a*x + b*y where x or y may be the scalar 0 (skipped: the product is known)."""
    if isinstance(y, float):
        return a * x
    if isinstance(x, float):
        return b * y
    return a * x + b * y


def _mul_axis(q: list, axis: int, c: np.ndarray, s: np.ndarray) -> list:
    """q * (c, s * e_axis) on split components; known zeros stay scalar 0.0."""
    w, v = q[0], q[1:]
    i, j = (axis + 1) % 3, (axis + 2) % 3
    out = [0.0, 0.0, 0.0, 0.0]
    out[0] = _lin(c, w, -s, v[axis])
    out[1 + axis] = _lin(c, v[axis], s, w)
    out[1 + i] = _lin(c, v[i], s, v[j])
    out[1 + j] = _lin(c, v[j], -s, v[i])
    return out


def from_euler(angles: np.ndarray, order: str, degrees: bool = False) -> np.ndarray:
    """Euler angles (..., 3) to quaternions, with scipy's order convention:
    'ZXY' (upper case) is intrinsic, R = Rz(a0) Rx(a1) Ry(a2); 'zxy' is extrinsic.
    Written out rather than calling Rotation.from_euler, which is an order of magnitude
    slower on whole clips; tests check it against scipy."""
    a = np.asarray(angles, dtype=float)
    if degrees:
        a = np.deg2rad(a)
    h = 0.5 * a
    return from_half_angle_trig(np.sin(h), np.cos(h), order)


def from_half_angle_trig(s, c, order: str, out: np.ndarray | None = None) -> np.ndarray:
    """from_euler given the sines and cosines of the half angles: arrays (..., 3), or
    lists of three arrays (the first, second and third angle) of any one shape.
    Writes into `out` (..., 4) when given."""
    order = _check_order(order)
    if not isinstance(s, (list, tuple)):
        s = [s[..., 0], s[..., 1], s[..., 2]]
        c = [c[..., 0], c[..., 1], c[..., 2]]
    axes = [_AXIS[ch.upper()] for ch in order]
    if order.islower():  # extrinsic: R = R3 R2 R1
        axes, s, c = axes[::-1], s[::-1], c[::-1]
    if out is None:
        out = np.empty(np.shape(c[0]) + (4,))
    a, b, d = axes
    if len({a, b, d}) == 3:
        # Tait-Bryan: (c0 + s0 e_a)(c1 + s1 e_b)(c2 + s2 e_d) expanded, with
        # e_a e_b = eps e_d (eps = +1 for a cyclic order XYZ, YZX, ZXY).
        plus, minus = (np.add, np.subtract) if (b - a) % 3 == 1 else (np.subtract, np.add)
        cc, ss, sc, cs = c[0] * c[1], s[0] * s[1], s[0] * c[1], c[0] * s[1]
        minus(cc * c[2], ss * s[2], out=out[..., 0])
        plus(sc * c[2], cs * s[2], out=out[..., 1 + a])
        minus(cs * c[2], sc * s[2], out=out[..., 1 + b])
        plus(cc * s[2], ss * c[2], out=out[..., 1 + d])
        return out
    q = [c[0], 0.0, 0.0, 0.0]
    q[1 + a] = s[0]
    q = _mul_axis(q, b, c[1], s[1])
    q = _mul_axis(q, d, c[2], s[2])
    for k in range(4):
        out[..., k] = q[k]
    return out


def to_euler(q: np.ndarray, order: str, degrees: bool = False) -> np.ndarray:
    """Quaternions to Euler angles (..., 3) in `order` (scipy's convention)."""
    order = _check_order(order)
    q = np.asarray(q, dtype=float)
    flat = q.reshape(-1, 4)
    if flat.shape[0] == 0:
        return np.zeros(q.shape[:-1] + (3,))
    from scipy.spatial.transform import Rotation

    with warnings.catch_warnings():  # gimbal lock is a fact of some poses, not news
        warnings.simplefilter("ignore", UserWarning)
        e = Rotation.from_quat(flat, scalar_first=True).as_euler(order, degrees=degrees)
    return e.reshape(q.shape[:-1] + (3,))
