"""The in-betweening model, Δ-interpolator style (Oreshkin et al. 2022), and its numpy
inference.

One token per frame of a window: the known frames as they are, the missing ones as the
interpolation baseline (core.transition.protocol.interpolation: slerp of local rotations,
lerp of the root, between the last context frame and the target); each token holds the
pose (two columns of each joint's rotation matrix, the root's canonical position scaled),
a known/unknown flag and where it is in time (seconds from the last context frame and to
the target, raw and as sines). A pre-LN transformer encoder reads the tokens (padding
masked out as keys) and predicts, per missing frame, a rotation vector per joint applied
to the baseline's local rotation and an offset of the root. A zero output layer returns
the baseline exactly.

The same network in torch (core.learn.train) trains the weights; this module only runs
them, and matches the torch forward pass to float32 rounding.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from functools import cached_property

import numpy as np

from .. import quat
from ..transition import mirror
from .windows import Rig, Sizes

PERIODS_S = (4.0, 2.0, 1.0, 0.5, 0.25, 0.125)  # the time encoding's sines, in seconds
TIME_SCALE_S = 1.5  # seconds of raw time per unit in a token


@dataclass(frozen=True)
class Architecture:
    d_model: int = 128
    layers: int = 3
    heads: int = 4
    ff: int = 512

    def as_json(self) -> dict:
        return asdict(self)


def n_inputs(n_joints: int) -> int:
    return 6 * n_joints + 3 + 1 + 2 + 4 * len(PERIODS_S)


def n_outputs(n_joints: int) -> int:
    return 3 * n_joints + 3


def parameter_shapes(arch: Architecture, n_joints: int) -> dict[str, tuple[int, ...]]:
    """Every weight's name and shape: the torch module's state_dict, in its order."""
    d, f = arch.d_model, arch.ff
    out: dict[str, tuple[int, ...]] = {"embed.weight": (d, n_inputs(n_joints)), "embed.bias": (d,)}
    for i in range(arch.layers):
        p = f"layers.{i}."
        out.update(
            {
                p + "ln1.weight": (d,),
                p + "ln1.bias": (d,),
                p + "qkv.weight": (3 * d, d),
                p + "qkv.bias": (3 * d,),
                p + "proj.weight": (d, d),
                p + "proj.bias": (d,),
                p + "ln2.weight": (d,),
                p + "ln2.bias": (d,),
                p + "ff1.weight": (f, d),
                p + "ff1.bias": (f,),
                p + "ff2.weight": (d, f),
                p + "ff2.bias": (d,),
            }
        )
    out.update({"norm.weight": (d,), "norm.bias": (d,), "out.weight": (n_outputs(n_joints), d)})
    out["out.bias"] = (n_outputs(n_joints),)
    return out


def six_d(q: np.ndarray) -> np.ndarray:
    """The first two columns of each rotation's matrix (..., 6): continuous, sign-free."""
    m = quat.to_matrix(q)
    return np.concatenate([m[..., :, 0], m[..., :, 1]], axis=-1)


def time_features(after_s: np.ndarray, before_s: np.ndarray) -> np.ndarray:
    """(..., 2 + 4 P): seconds after the last context frame and before the target."""
    w = 2.0 * np.pi / np.array(PERIODS_S)
    a, b = after_s[..., None] * w, before_s[..., None] * w
    return np.concatenate(
        [
            after_s[..., None] / TIME_SCALE_S,
            before_s[..., None] / TIME_SCALE_S,
            np.sin(a),
            np.cos(a),
            np.sin(b),
            np.cos(b),
        ],
        axis=-1,
    )


@dataclass
class Tokens:
    """The network's input for windows (B, T): tokens x (B, T, d_in), key (B, T) (real
    frames), missing (B, T) and the baseline pose of every token, rot (B, T, Jm, 4) and
    root (B, T, 3)."""

    x: np.ndarray
    key: np.ndarray
    missing: np.ndarray
    rot: np.ndarray
    root: np.ndarray


def tokens(
    rot: np.ndarray, root: np.ndarray, n, sizes: Sizes, pos_scale: np.ndarray, baseline_given: bool = False
) -> Tokens:
    """The tokens of canonical windows: local rotations (B, T, Jm, 4) and root positions
    (B, T, 3) whose frames 0..C-1 are the context and C + n[b] the target; n (B,) or one
    int. The missing frames' baseline is the interpolation (their values are not read),
    or, with `baseline_given`, the missing frames' values themselves (a searched piece's
    frames to refine)."""
    B, T = rot.shape[:2]
    C = sizes.context
    n = np.broadcast_to(np.asarray(n, np.int64), (B,))
    t = np.arange(T)[None]
    target = C + n[:, None]
    missing = (t >= C) & (t < target)
    key = t <= target
    b = np.arange(B)
    last_r, tgt_r = rot[:, C - 1], rot[b, C + n]
    last_p, tgt_p = root[:, C - 1], root[b, C + n]
    u = np.clip((t - (C - 1)) / (n[:, None] + 1.0), 0.0, 1.0)
    if baseline_given:
        base_r, base_p = rot, root
    else:
        bi, ti = np.nonzero(missing)  # the interpolation at the missing frames only
        w = u[bi, ti][:, None]
        base_r, base_p = rot.copy(), root.copy()
        base_r[bi, ti] = quat.slerp(last_r[bi], tgt_r[bi], w)
        base_p[bi, ti] = last_p[bi] + (tgt_p - last_p)[bi] * w
    ki, kt = np.nonzero(key)  # the tokens of real frames (the rest, padding, stay 0)
    after = (kt - (C - 1)) / sizes.fps
    before = (target[ki, 0] - kt) / sizes.fps
    parts = [
        six_d(base_r[ki, kt]).reshape(len(ki), -1),
        base_p[ki, kt] / pos_scale,
        (~missing[ki, kt])[:, None].astype(float),
        time_features(after, before),
    ]
    x = np.zeros((B, T, sum(a.shape[-1] for a in parts)))
    x[ki, kt] = np.concatenate(parts, axis=-1)
    return Tokens(x, key, missing, base_r, base_p)


def _layer_norm(h: np.ndarray, g: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Layer norm of rows (N, d), in place of one temporary."""
    c = h - h.mean(axis=-1, keepdims=True)
    var = np.einsum("ij,ij->i", c, c)
    var *= np.float32(1.0 / h.shape[-1])
    var += np.float32(1e-5)
    c *= (np.float32(1.0) / np.sqrt(var))[:, None]
    c *= g
    c += b
    return c


def _gelu(x: np.ndarray) -> np.ndarray:
    """GELU, tanh form (torch's approximate='tanh'): 0.5 x (1 + tanh z) = x / (1 + exp(-2 z)),
    z = k (x + c x^3), in place of one temporary (exp is faster than tanh here: 0.19
    against 0.30 ms on a 30-frame gap's 82 x 512 values; the same to 5e-7)."""
    t = x * x
    t *= np.float32(-2.0 * 0.7978845608028654 * 0.044715)
    t += np.float32(-2.0 * 0.7978845608028654)
    t *= x
    np.minimum(t, np.float32(80.0), out=t)  # exp(80) is finite in float32
    np.exp(t, out=t)
    t += np.float32(1.0)
    return np.divide(x, t, out=t)


@dataclass
class Model:
    """A trained model: the rig and frame rate it is for, its window sizes, the scale of
    the root's position in a token, the weights (float32, by name) and what the file
    records of its training."""

    rig: Rig
    sizes: Sizes
    arch: Architecture
    pos_scale: np.ndarray  # (3,)
    weights: dict[str, np.ndarray]
    info: dict = field(default_factory=dict)
    source: str = "<model>"
    _run: dict | None = field(default=None, repr=False)

    @property
    def n_joints(self) -> int:
        return len(self.rig.joints)

    @cached_property
    def symmetry(self) -> mirror.Symmetry | None:
        """The skeleton's left/right symmetry, or None."""
        return mirror.symmetry(self.rig.skeleton)

    @property
    def n_parameters(self) -> int:
        return int(sum(w.size for w in self.weights.values()))

    def _prepared(self) -> dict:
        """The weights with matrices transposed for x @ W (made once). The network runs in
        float32, as it trained: twice the speed of float64 on this size (tanh three times),
        and as close to torch's output as float32 rounding allows."""
        if self._run is None:
            self._run = {
                k: (np.ascontiguousarray(v.T, np.float32) if v.ndim == 2 else v.astype(np.float32))
                for k, v in self.weights.items()
            }
        return self._run

    def forward(self, x: np.ndarray, key: np.ndarray | None = None, rows: slice | None = None) -> np.ndarray:
        """The network's output (B, T, d_out) for tokens (B, T, d_in); `key` (B, T) marks
        the real tokens (None: all); `rows`: only these tokens' output (B, len, d_out),
        the last layer run for them alone (the gap's: a fifth of that layer less at 30)."""
        w = self._prepared()
        arch = self.arch
        B, T, _ = x.shape
        H = arch.heads
        dh = arch.d_model // H
        scale = np.float32(1.0 / np.sqrt(dh))
        # the linear layers on all B * T tokens at once (one matrix product each)
        h = x.reshape(B * T, -1).astype(np.float32) @ w["embed.weight"] + w["embed.bias"]
        bias = None
        if key is not None and not key.all():
            bias = np.where(key, np.float32(0.0), np.float32(-np.inf))[:, None, None, :]
        for i in range(arch.layers):
            p = f"layers.{i}."
            a = _layer_norm(h, w[p + "ln1.weight"], w[p + "ln1.bias"])
            qkv = (a @ w[p + "qkv.weight"] + w[p + "qkv.bias"]).reshape(B, T, 3, H, dh).transpose(2, 0, 3, 1, 4)
            q = qkv[0]
            if rows is not None and i == arch.layers - 1:
                q = q[:, :, rows]
                h = h.reshape(B, T, -1)[:, rows].reshape(-1, arch.d_model)
            s = q @ qkv[1].transpose(0, 1, 3, 2)
            s *= scale
            if bias is not None:
                s += bias
            s -= s.max(axis=-1, keepdims=True)
            np.exp(s, out=s)
            s /= s.sum(axis=-1, keepdims=True)
            o = (s @ qkv[2]).transpose(0, 2, 1, 3).reshape(-1, arch.d_model)
            h = h + o @ w[p + "proj.weight"] + w[p + "proj.bias"]
            a = _layer_norm(h, w[p + "ln2.weight"], w[p + "ln2.bias"])
            h = h + _gelu(a @ w[p + "ff1.weight"] + w[p + "ff1.bias"]) @ w[p + "ff2.weight"] + w[p + "ff2.bias"]
        h = _layer_norm(h, w["norm.weight"], w["norm.bias"])
        return (h @ w["out.weight"] + w["out.bias"]).astype(float).reshape(B, -1, w["out.bias"].shape[0])

    def apply(self, out: np.ndarray, rot: np.ndarray, root: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The baseline pose (..., Jm, 4), (..., 3) moved by the network's output (..., d_out)."""
        J = self.n_joints
        r = out[..., : 3 * J].reshape(out.shape[:-1] + (J, 3))
        q = quat.normalize(quat.mul(rot, quat.exp(0.5 * r)))
        return q, root + out[..., 3 * J :] * self.pos_scale

    def predict(self, t: Tokens) -> tuple[np.ndarray, np.ndarray]:
        """Every token's pose (B, T, Jm, 4), (B, T, 3): the missing frames predicted, the
        known ones as given."""
        q, p = self.apply(self.forward(t.x, t.key), t.rot, t.root)
        m = t.missing
        return np.where(m[..., None, None], q, t.rot), np.where(m[..., None], p, t.root)


def initial_weights(arch: Architecture, n_joints: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Weights to start from (what tests and the torch module's first step use): layer
    norms at one, biases at zero, matrices at small random values, the output at zero."""
    out = {}
    for name, shape in parameter_shapes(arch, n_joints).items():
        if name.endswith("bias"):
            out[name] = np.zeros(shape, np.float32)
        elif len(shape) == 1:
            out[name] = np.ones(shape, np.float32)
        elif name == "out.weight":
            out[name] = np.zeros(shape, np.float32)
        else:
            out[name] = (rng.standard_normal(shape) * 0.02).astype(np.float32)
    return out
