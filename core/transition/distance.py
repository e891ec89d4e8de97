"""Kovar & Gleicher's point-cloud distance between windows of poses (thesis eq. 5.1):

    D(A, B) = min over theta, x0, z0 of  sum_t sum_j w_j |a_tj - T b_tj|^2

with T a rotation by theta about the vertical (Y) axis followed by a ground translation
(x0, 0, z0). On the ground plane a point (x, z) is the complex number z + i x; then
T b = e^(i theta) b + (z0 + i x0) and the minimum is a weighted 2-D Procrustes problem
in closed form (Kovar & Gleicher 2002): with centred clouds, theta is the argument of
the weighted cross sum X = sum w a conj(b), and the horizontal residual is
|a|^2 + |b|^2 - 2|X|. Heights are not moved, so they add sum w (y_a - y_b)^2.

Costs here are D divided by the window's total weight (sum over frames and joints of
w_j): a weighted mean square in cm^2, comparable across window lengths and skeletons.
`cm` of a cost is its square root: the typical distance of a point after alignment.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from ..motion_root import body_joint, reference_chain

# Default weight of a joint by what it is (documented: feet and hips carry the pose, fingers
# barely change it). End Sites take their parent's weight times END_SITE_SHARE.
WEIGHTS = {
    "root": 4.0,
    "foot": 4.0,
    "toe": 2.0,
    "leg": 2.0,
    "spine": 1.5,
    "head": 1.0,
    "arm": 1.0,
    "hand": 0.5,
    "finger": 0.05,
}
END_SITE_SHARE = 0.5

_KIND = [
    ("finger", re.compile(r"index|thumb|finger|pinky|ring|middle|carpal|hand.+\d", re.I)),
    ("toe", re.compile(r"toe|zeh", re.I)),
    ("foot", re.compile(r"foot|ankle|heel", re.I)),
    ("leg", re.compile(r"leg|thigh|knee|calf|shin|hip(?!s)|upleg", re.I)),
    ("hand", re.compile(r"hand|wrist", re.I)),
    ("arm", re.compile(r"arm|shoulder|clav|elbow|collar", re.I)),
    ("head", re.compile(r"head|neck|skull|jaw|eye", re.I)),
    ("spine", re.compile(r"spine|back|chest|torso|abdomen|pelvis|hips?$|waist|thorax", re.I)),
]


def joint_kind(name: str) -> str:
    for kind, pattern in _KIND:
        if pattern.search(name):
            return kind
    return "spine"


def joint_weights(skeleton, overrides: dict | None = None) -> np.ndarray:
    """Per-joint weights of the distance (J,): WEIGHTS by the joint's kind from its name,
    the roots as 'root', End Sites a share of their parent's; `overrides` maps a kind or
    a joint name to a weight."""
    table = dict(WEIGHTS, **(overrides or {}))
    ends = set(int(e) for e in skeleton.end_sites)
    body = body_joint(skeleton)
    w = np.empty(skeleton.n_joints)
    for j, name in enumerate(skeleton.names):
        p = int(skeleton.parents[j])
        if name in table:
            w[j] = table[name]
        elif j in ends and p >= 0:
            w[j] = w[p] * END_SITE_SHARE
        elif p < 0 or j == body:
            w[j] = table["root"]
        else:
            w[j] = table[joint_kind(name)]
    # a reference above the body is no part of it (nor, once lifted, a root without children)
    w[reference_chain(skeleton)] = 0.0
    w[[r for r in skeleton.roots if not skeleton.children(r)]] = 0.0
    return w


@dataclass
class Alignment:
    """T(p) = R_y(theta) p + (x, 0, z): a yaw about the world's vertical axis, then a ground
    translation (cm). Arrays broadcast: one alignment per window."""

    theta: np.ndarray
    x: np.ndarray
    z: np.ndarray

    @classmethod
    def identity(cls) -> Alignment:
        return cls(np.zeros(()), np.zeros(()), np.zeros(()))

    def __getitem__(self, i) -> Alignment:
        return Alignment(np.asarray(self.theta)[i], np.asarray(self.x)[i], np.asarray(self.z)[i])

    @property
    def rotation(self) -> np.ndarray:
        """The yaw as a quaternion (..., 4)."""
        h = 0.5 * np.asarray(self.theta, float)
        return np.stack([np.cos(h), np.zeros_like(h), np.sin(h), np.zeros_like(h)], -1)

    def apply(self, points: np.ndarray, scale: float = 1.0) -> np.ndarray:
        """T applied to points (..., 3) whose leading shape starts with the alignment's
        (one alignment per window, or one for all); `scale` turns the translation (cm)
        into the points' unit (file units: scale = 1 / cm_per_unit)."""
        p = np.asarray(points, float)
        theta, x, z = (_expand(v, p.ndim - 1) for v in (self.theta, self.x, self.z))
        c, s = np.cos(theta), np.sin(theta)
        out = np.empty(np.broadcast_shapes(p.shape, c.shape + (1,)))
        out[..., 0] = c * p[..., 0] + s * p[..., 2] + x * scale
        out[..., 1] = p[..., 1]
        out[..., 2] = -s * p[..., 0] + c * p[..., 2] + z * scale
        return out

    def then(self, other: Alignment) -> Alignment:
        """other after self: p -> other(self(p))."""
        c, s = np.cos(other.theta), np.sin(other.theta)
        return Alignment(
            self.theta + other.theta, c * self.x + s * self.z + other.x, -s * self.x + c * self.z + other.z
        )

    def inverse(self) -> Alignment:
        c, s = np.cos(self.theta), np.sin(self.theta)
        return Alignment(-self.theta, -(c * self.x - s * self.z), -(s * self.x + c * self.z))


def _expand(v, ndim: int) -> np.ndarray:
    """v (lead...) shaped to broadcast against arrays with `ndim` leading axes."""
    v = np.asarray(v, float)
    return v.reshape(v.shape + (1,) * (ndim - v.ndim))


def _plane(p: np.ndarray) -> np.ndarray:
    """Ground-plane coordinates as complex numbers z + i x."""
    return p[..., 2] + 1j * p[..., 0]


def distance(a: np.ndarray, b: np.ndarray, weights: np.ndarray):
    """Cost (weighted mean square, cm^2) and the Alignment taking windows b onto windows a.
    a, b: (..., k, J, 3) in cm, broadcast against each other; weights (J,)."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    w = np.broadcast_to(np.asarray(weights, float), a.shape[-2:-1])[None, :]  # (1, J)
    W = w.sum() * a.shape[-3]
    ca, cb = _plane(a), _plane(b)
    ma = (ca * w).sum(axis=(-2, -1)) / W
    mb = (cb * w).sum(axis=(-2, -1)) / W
    da = ca - ma[..., None, None]
    db = cb - mb[..., None, None]
    cross = (w * da * np.conj(db)).sum(axis=(-2, -1))
    horiz = (
        (w * (da.real**2 + da.imag**2)).sum(axis=(-2, -1))
        + (w * (db.real**2 + db.imag**2)).sum(axis=(-2, -1))
        - 2.0 * np.abs(cross)
    )
    vert = (w * (a[..., 1] - b[..., 1]) ** 2).sum(axis=(-2, -1))
    cost = np.maximum(horiz + vert, 0.0) / W
    theta = np.angle(cross)
    t = ma - np.exp(1j * theta) * mb
    return cost, Alignment(theta, t.imag, t.real)


def sliding(query: np.ndarray, frames: np.ndarray, weights: np.ndarray, valid: np.ndarray | None = None):
    """One query window (k, J, 3) against the window starting at every frame of `frames`
    (N, J, 3), both in cm: costs (N,) and Alignments (N,) taking each frame window onto the
    query. Starts whose window would run past the end, or where `valid` (N,) is False, cost
    inf. Loops over the k frames of the window, never over the N frames."""
    q = np.asarray(query, float)
    P = np.asarray(frames)
    k, J = q.shape[:2]
    N = P.shape[0]
    w = np.asarray(weights, float)
    W = w.sum() * k
    n = N - k + 1
    if n <= 0:
        return np.full(N, np.inf), Alignment(np.zeros(N), np.zeros(N), np.zeros(N))
    cq = _plane(q)
    mq = (cq * w).sum() / W
    dq = cq - mq
    # the database side: per-frame weighted sums, slid over k frames by prefix sums
    cb = _plane(P.astype(float, copy=False))
    yb = P[..., 1].astype(float, copy=False)
    sum_b = np.concatenate([[0], np.cumsum(cb @ w)])
    sum_bb = np.concatenate([[0], np.cumsum((cb.real**2 + cb.imag**2) @ w)])
    sum_yy = np.concatenate([[0], np.cumsum((yb**2) @ w)])
    Sb = sum_b[k : k + n] - sum_b[:n]
    Sbb = sum_bb[k : k + n] - sum_bb[:n]
    Syy = sum_yy[k : k + n] - sum_yy[:n]
    cross = np.zeros(n, complex)
    ycross = np.zeros(n)
    for t in range(k):
        cross += cb[t : t + n] @ (w * np.conj(dq[t]))
        ycross += yb[t : t + n] @ (w * q[t, :, 1])
    # sum w dq conj(b) = sum w dq conj(b - mb) since sum w dq = 0
    cross = np.conj(cross)
    var_b = Sbb - (Sb.real**2 + Sb.imag**2) / W
    var_q = (w * (dq.real**2 + dq.imag**2)).sum()
    vert = (w * q[..., 1] ** 2).sum() + Syy - 2.0 * ycross
    cost = np.full(N, np.inf)
    cost[:n] = np.maximum(var_q + var_b - 2.0 * np.abs(cross) + vert, 0.0) / W
    theta = np.zeros(N)
    theta[:n] = np.angle(cross)
    shift = np.zeros(N, complex)
    shift[:n] = mq - np.exp(1j * theta[:n]) * Sb / W
    if valid is not None:
        cost[~np.asarray(valid, bool)] = np.inf
    return cost, Alignment(theta, shift.imag, shift.real)


class Frames:
    """Many frames prepared for window distances between any two of their windows: the
    ground-plane coordinates, heights and prefix sums of the weighted sums, so that a pair of
    windows costs k weighted dot products (pairs go in chunks that stay in cache)."""

    CHUNK = 8192

    def __init__(self, positions_cm: np.ndarray, weights: np.ndarray):
        p = np.asarray(positions_cm)
        self.w = np.asarray(weights, float)
        self.c = _plane(p.astype(float, copy=False))
        self.y = p[..., 1].astype(float)
        zero = np.zeros(1)
        self.s = np.concatenate([zero.astype(complex), np.cumsum(self.c @ self.w)])
        self.ss = np.concatenate([zero, np.cumsum((self.c.real**2 + self.c.imag**2) @ self.w)])
        self.sy = np.concatenate([zero, np.cumsum((self.y**2) @ self.w)])

    def between(self, a_first: np.ndarray, b_first: np.ndarray, k: int, other: Frames | None = None):
        """Cost and Alignment taking the windows of k frames from b_first onto those from
        a_first (frame indices, (n,) each); b_first in `other`'s frames if given (the same
        weights)."""
        o = self if other is None else other
        a_first = np.asarray(a_first, np.int64)
        b_first = np.asarray(b_first, np.int64)
        n = len(a_first)
        W = self.w.sum() * k
        cost = np.empty(n)
        theta = np.empty(n)
        tx = np.empty(n)
        tz = np.empty(n)
        wc = self.w.astype(complex)
        for c0 in range(0, n, self.CHUNK):
            ia = a_first[c0 : c0 + self.CHUNK]
            ib = b_first[c0 : c0 + self.CHUNK]
            Sa = self.s[ia + k] - self.s[ia]
            Sb = o.s[ib + k] - o.s[ib]
            cross = np.zeros(len(ia), complex)
            ycross = np.zeros(len(ia))
            for t in range(k):
                cross += (self.c[ia + t] * np.conj(o.c[ib + t])) @ wc
                ycross += (self.y[ia + t] * o.y[ib + t]) @ self.w
            X = cross - Sa * np.conj(Sb) / W
            va = self.ss[ia + k] - self.ss[ia] - (Sa.real**2 + Sa.imag**2) / W
            vb = o.ss[ib + k] - o.ss[ib] - (Sb.real**2 + Sb.imag**2) / W
            vert = self.sy[ia + k] - self.sy[ia] + o.sy[ib + k] - o.sy[ib] - 2.0 * ycross
            sl = slice(c0, c0 + len(ia))
            cost[sl] = np.maximum(va + vb - 2.0 * np.abs(X) + vert, 0.0) / W
            th = np.angle(X)
            t_ = (Sa - np.exp(1j * th) * Sb) / W
            theta[sl], tx[sl], tz[sl] = th, t_.imag, t_.real
        return cost, Alignment(theta, tx, tz)

    def grid(
        self, other: Frames, a0: int, n: int, b0: int, m: int, k: int, step: int = 1, dtype=np.float32
    ) -> np.ndarray:
        """Costs (n, m) as `dtype` of the windows of k frames starting at a0 + step * i here
        (i < n) against those starting at b0 + step * j in `other` (the same weights):
        between() for every pair at once, in float64 to the end.

        The sums over a window's frames of the two clouds' products (Re and Im of
        sum w a conj(b), and sum w y_a y_b) are sums down the diagonals of matrices of frame
        products, one per offset of a frame in its window modulo `step` (a coarse grid costs
        1 / step of the full one). Each block's points are taken from its own middle so that
        the sums stay small beside their float64 digits."""
        out = np.empty((n, m), dtype)
        W = self.w.sum() * k
        sw = np.sqrt(self.w)
        J = len(self.w)
        starts_b = b0 + step * np.arange(m)
        rb = slice(b0, b0 + step * (m - 1) + k)
        cb = other.c[rb]
        ob = cb.mean()
        cb = (cb - ob) * sw
        B = np.concatenate([cb.real, cb.imag, other.y[rb] * sw], axis=1)  # (frames, 3J)
        sb = other.s[starts_b + k] - other.s[starts_b]
        vb = other.ss[starts_b + k] - other.ss[starts_b] - (sb.real**2 + sb.imag**2) / W
        vb += other.sy[starts_b + k] - other.sy[starts_b]
        sb = sb - W * ob
        rows = max(1, min(n, 1_000_000 // max(1, m)))
        for r0 in range(0, n, rows):
            r = min(rows, n - r0)
            lo = a0 + step * r0
            ra = slice(lo, lo + step * (r - 1) + k)
            ca = self.c[ra]
            oa = ca.mean()
            ca = (ca - oa) * sw
            ya = self.y[ra] * sw
            acc = None
            for off in range(min(step, k)):
                kr = (k - off + step - 1) // step  # the window's frames at this offset
                ia = np.arange(r + kr - 1) * step + off  # in ra: all there, as (kr - 1) step + off < k
                ib = np.arange(m + kr - 1) * step + off  # in rb
                # Re(a conj b) = ar br + ai bi and Im = ai br - ar bi, as one product
                A = np.block([[ca.real[ia], ca.imag[ia]], [ca.imag[ia], -ca.real[ia]]])
                Bo = B[ib]
                prod = np.empty((3, len(ia), len(ib)))
                np.matmul(A, Bo[:, : 2 * J].T, out=prod[:2].reshape(2 * len(ia), len(ib)))
                np.matmul(ya[ia], Bo[:, 2 * J :].T, out=prod[2])
                part = _window_sums(prod, kr)
                acc = part if acc is None else acc.__iadd__(part)
            assert acc is not None  # min(step, k) >= 1 offsets
            re, im, yy = acc
            starts_a = lo + step * np.arange(r)
            sa = self.s[starts_a + k] - self.s[starts_a]
            va = self.ss[starts_a + k] - self.ss[starts_a] - (sa.real**2 + sa.imag**2) / W
            va += self.sy[starts_a + k] - self.sy[starts_a]
            sa = (sa - W * oa) / W
            # the centred clouds' cross sum: sum w a conj(b) - Sa conj(Sb) / W, a rank-2 update
            re -= np.stack([sa.real, sa.imag], 1) @ np.stack([sb.real, sb.imag])
            im -= np.stack([sa.imag, -sa.real], 1) @ np.stack([sb.real, sb.imag])
            re *= re
            im *= im
            re += im
            cost = np.sqrt(re, out=re)
            cost += yy
            cost *= -2.0 / W
            cost += (va / W)[:, None]
            cost += (vb / W)[None, :]
            np.maximum(cost, 0.0, out=out[r0 : r0 + r])
        return out


def _window_sums(p: np.ndarray, k: int) -> np.ndarray:
    """(..., n, m) sums of p (..., n + k - 1, m + k - 1) over k steps down its diagonals:
    out[..., i, j] = sum over t < k of p[..., i + t, j + t], as running sums a row at a time
    (fewer passes over memory than adding k shifted copies). p is overwritten."""
    R, C = p.shape[-2:]
    n, m = R - k + 1, C - k + 1
    if k == 1:
        return p
    run = p  # in place: the caller's products are not used again
    for i in range(1, R):
        run[..., i, 1:] += run[..., i - 1, :-1]
    # out[i, j] = run[i + k - 1, j + k - 1] - run[i - 1, j - 1] (nothing before row or column 0)
    out = np.empty(p.shape[:-2] + (n, m))
    out[..., 0, :] = run[..., k - 1, k - 1 :]
    out[..., 1:, 0] = run[..., k:, k - 1]
    np.subtract(run[..., k:, k:], run[..., : n - 1, : m - 1], out=out[..., 1:, 1:])
    return out


def cm(cost) -> np.ndarray:
    """A cost's root: the typical distance in cm of a point after alignment."""
    return np.sqrt(np.maximum(cost, 0.0))
