"""Training an in-betweening model with torch (the `train` extra; only `seam
train-inbetween` imports this module).

The network is core.learn.model's, weight for weight (the same names and shapes), so a
trained state is a model file that numpy runs. Windows of random length (core.learn.
windows.Source.sample); L1 losses on the missing frames' local quaternions, their global
quaternions and their global positions divided by the training windows' per-coordinate
spread (forward kinematics over the model's joints, as core.fk computes); Adam with a
linear warm-up and a cosine decay over the planned steps, and AdamW's decoupled weight
decay of the matrices.

Reproducible: the weights start from a numpy Generator of the seed, step k's windows come
from default_rng([seed, k]), and every torch operation used is deterministic on the CPU
(a test trains twice and compares the weights bit for bit); the same data,
seed and number of steps give the same weights (a time budget is turned into a number of
steps before training starts, and the file records it).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from .model import Architecture, Model, initial_weights, n_inputs, n_outputs, tokens
from .windows import Sizes, Source, positions

# the gap lengths a step's windows have: "uniform" over the sizes' range, or "by_length", as
# likely as they are long. Each missing frame weighs the same in the loss, so uniform gaps
# already weigh a gap by its length; by_length weighs the long gaps more again (one length
# a step, which weighs every length the same, trained short gaps better and long ones worse)
GAPS = ("by_length", "uniform")


@dataclass
class Settings:
    arch: Architecture = field(default_factory=Architecture)
    batch: int = 32
    lr: float = 1e-3
    warmup: int = 300  # steps (at most a tenth of the run)
    final_lr: float = 0.01  # the decay's end, as a share of lr
    clip: float = 1.0  # gradient norm
    seed: int = 0
    std_windows: int = 1024  # windows the position spread is measured on
    gaps: str = "by_length"  # the gap lengths drawn: GAPS
    # decoupled (AdamW's), of the matrices only, per unit of lr: the model fits subjects 1-3
    # far better than subject 4 (L2P 0.48x against 0.68x interpolation's at 1.5 s), and a
    # decay of 0.1 took subject 4's to 0.66x (bench/learned.py, the model alone)
    weight_decay: float = 0.1

    def as_json(self) -> dict:
        return {
            "architecture": self.arch.as_json(),
            "batch": self.batch,
            "lr": self.lr,
            "warmup": self.warmup,
            "final_lr": self.final_lr,
            "clip": self.clip,
            "seed": self.seed,
            "gaps": self.gaps,
            "weight_decay": self.weight_decay,
        }


# --- the network ---------------------------------------------------------------------------


class Layer(nn.Module):
    def __init__(self, arch: Architecture):
        super().__init__()
        d = arch.d_model
        self.heads = arch.heads
        self.ln1 = nn.LayerNorm(d)
        self.qkv = nn.Linear(d, 3 * d)
        self.proj = nn.Linear(d, d)
        self.ln2 = nn.LayerNorm(d)
        self.ff1 = nn.Linear(d, arch.ff)
        self.ff2 = nn.Linear(arch.ff, d)

    def forward(self, h: torch.Tensor, at: torch.Tensor, shape: tuple[int, int], bias, keep=None) -> torch.Tensor:
        """The layer on the rows (N, d) of the tokens at flat indices `at` of a (B, T)
        batch (the others are not keys: zeros in the attention's padded batch); with
        `keep` (a boolean mask of the N rows), the rows kept only."""
        B, T = shape
        d = h.shape[-1]
        H = self.heads
        a = self.qkv(self.ln1(h))
        a = a.new_zeros(B * T, 3 * d).index_copy(0, at, a)
        qkv = a.view(B, T, 3, H, d // H).permute(2, 0, 3, 1, 4)
        s = (qkv[0] @ qkv[1].transpose(-1, -2)) * (1.0 / math.sqrt(d // H))
        if bias is not None:
            s = s + bias
        o = (torch.softmax(s, dim=-1) @ qkv[2]).transpose(1, 2).reshape(B * T, d)[at]
        if keep is not None:
            h, o = h[keep], o[keep]
        h = h + self.proj(o)
        return h + self.ff2(nn.functional.gelu(self.ff1(self.ln2(h)), approximate="tanh"))


class Net(nn.Module):
    def __init__(self, arch: Architecture, n_joints: int):
        super().__init__()
        self.embed = nn.Linear(n_inputs(n_joints), arch.d_model)
        self.layers = nn.ModuleList([Layer(arch) for _ in range(arch.layers)])
        self.norm = nn.LayerNorm(arch.d_model)
        self.out = nn.Linear(arch.d_model, n_outputs(n_joints))

    def forward(self, x: torch.Tensor, key: torch.Tensor | None = None, rows: torch.Tensor | None = None):
        """The outputs (B, T, out) of tokens x (B, T, in) whose keys are `key` (B, T) (all
        when None); with `rows` (a boolean (B, T) mask, within the keys), the outputs of
        those tokens only (M, out), in row-major order.

        Tokens that are not keys (a short window's padding) are left out of every layer:
        a training batch of gaps 5..45 long has a quarter of its tokens padding. The last
        layer runs only for `rows` (the loss reads the missing frames only)."""
        B, T, _ = x.shape
        bias = None
        if key is None:
            at = torch.arange(B * T)
        else:
            at = key.reshape(-1).nonzero().squeeze(1)
            bias = torch.zeros(key.shape, dtype=x.dtype).masked_fill(~key, float("-inf"))[:, None, None, :]
        keep = None if rows is None else rows.reshape(-1)[at]
        h = self.embed(x.reshape(B * T, -1)[at])
        last = len(self.layers) - 1
        for i, layer in enumerate(self.layers):
            h = layer(h, at, (B, T), bias, keep if i == last else None)
        y = self.out(self.norm(h))
        if rows is not None:
            return y
        return y.new_zeros(B * T, y.shape[-1]).index_copy(0, at, y).view(B, T, -1)


def net_of(weights: dict[str, np.ndarray], arch: Architecture, n_joints: int) -> Net:
    net = Net(arch, n_joints)
    net.load_state_dict({k: torch.from_numpy(np.array(v, np.float32)) for k, v in weights.items()})
    return net


def weights_of(net: Net) -> dict[str, np.ndarray]:
    return {k: v.detach().cpu().numpy().astype(np.float32).copy() for k, v in net.state_dict().items()}


# --- quaternions and FK in torch -------------------------------------------------------------


def qmul(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        dim=-1,
    )


def qrot(q: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    u = q[..., 1:]
    t = 2.0 * torch.linalg.cross(u, v.expand_as(u), dim=-1)
    return v + q[..., :1] * t + torch.linalg.cross(u, t, dim=-1)


def qexp(v: torch.Tensor) -> torch.Tensor:
    """exp of pure quaternions (..., 3); sin(n)/n by its series near 0 (finite gradients)."""
    n2 = (v * v).sum(-1, keepdim=True)
    n = torch.sqrt(n2 + 1e-12)
    small = n2 < 1e-8
    s = torch.where(small, 1.0 - n2 / 6.0, torch.sin(n) / n)
    c = torch.where(small, 1.0 - n2 / 2.0, torch.cos(n))
    return torch.cat([c, v * s], dim=-1)


class Chain:
    """The model joints by depth, the roots first ("level order"), for forward kinematics
    in torch one level at a time: every joint of a level in one operation, its parents
    taken from the level before (a joint's parent is one level up)."""

    def __init__(self, parents, offsets: np.ndarray):
        parents = np.asarray(parents, np.int64)
        depth = np.zeros(len(parents), np.int64)
        for k, p in enumerate(parents):
            depth[k] = depth[p] + 1 if p >= 0 else 0
        by_depth = [np.flatnonzero(depth == d) for d in range(int(depth.max()) + 1)]
        self.order = np.concatenate(by_depth)  # level order -> joint
        self.index = torch.from_numpy(self.order)
        self.spans: list[tuple[int, int, torch.Tensor | None]] = []
        start, prev = 0, by_depth[0]
        for d, joints in enumerate(by_depth):
            up = None
            if d:
                at = {int(j): i for i, j in enumerate(prev)}
                where = [at[int(p)] for p in parents[joints]]
                up = None if where == list(range(len(prev))) else torch.tensor(where, dtype=torch.long)
            self.spans.append((start, start + len(joints), up))
            start, prev = start + len(joints), joints
        self.offsets = torch.tensor(np.asarray(offsets)[self.order], dtype=torch.float32)

    def world(self, rot: torch.Tensor, root: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """World rotations (..., J, 4) and positions (..., J, 3), in level order, of local
        rotations in level order (..., J, 4) and the root's translation (..., 3)."""
        s, e, _ = self.spans[0]
        wr = rot[..., s:e, :]
        off = self.offsets[s:e].expand(root.shape[:-1] + (e - s, 3))
        wp = torch.cat([root[..., None, :], off[..., 1:, :]], dim=-2)
        rs, ps = [wr], [wp]
        for s, e, up in self.spans[1:]:
            if up is not None:
                wr, wp = wr.index_select(-2, up), wp.index_select(-2, up)
            wr, wp = qmul(wr, rot[..., s:e, :]), wp + qrot(wr, self.offsets[s:e])
            rs.append(wr)
            ps.append(wp)
        return torch.cat(rs, dim=-2), torch.cat(ps, dim=-2)


def forward_kinematics(parents, offsets: torch.Tensor, rot: torch.Tensor, root: torch.Tensor):
    """World rotations (..., J, 4) and positions (..., J, 3) of model-joint motion
    (windows.positions, in torch), in the joints' own order."""
    chain = Chain(parents, offsets.numpy())
    wr, wp = chain.world(rot.index_select(-2, chain.index), root)
    back = torch.from_numpy(np.argsort(chain.order))
    return wr.index_select(-2, back), wp.index_select(-2, back)


def _aligned(q: torch.Tensor, to: torch.Tensor) -> torch.Tensor:
    """q with each quaternion's sign flipped onto the hemisphere of `to`'s."""
    return torch.where((q * to).sum(-1, keepdim=True) < 0, -q, q)


# --- training --------------------------------------------------------------------------------


def position_scale(source: Source, sizes: Sizes, seed: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    """The root's per-coordinate spread in canonical windows (3,) (a token's position unit)
    and the spread of every model joint's global position (Jm, 3) (the position loss's)."""
    rot, root, _ = source.sample(np.random.default_rng([seed, 1 << 30]), count, sizes)
    _, p = positions(source.rig, rot, root)
    scale = np.maximum(root.reshape(-1, 3).std(axis=0), 1e-6)
    std = np.maximum(p.reshape(-1, p.shape[-2], 3).std(axis=0), 1e-6)
    return scale, std


class Trainer:
    """The network, its optimiser and where the training is (step k of `total`)."""

    def __init__(
        self,
        source: Source,
        sizes: Sizes,
        settings: Settings,
        total: int,
        model: Model | None = None,
        state: dict | None = None,
    ):
        self.source, self.sizes, self.settings, self.total = source, sizes, settings, total
        if settings.gaps not in GAPS:
            raise ValueError(f"gaps {settings.gaps!r}: one of {', '.join(GAPS)}")
        torch.manual_seed(settings.seed)
        J = len(source.rig.joints)
        if model is None:
            self.pos_scale, self.std = position_scale(source, sizes, settings.seed, settings.std_windows)
            weights = initial_weights(settings.arch, J, np.random.default_rng(settings.seed))
        else:
            self.pos_scale = np.asarray(model.pos_scale, float)
            self.std = (
                np.asarray((state or {})["std"], float)
                if state
                else position_scale(source, sizes, settings.seed, settings.std_windows)[1]
            )
            weights = model.weights
        self.net = net_of(weights, settings.arch, J)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=settings.lr)
        self.step = 0
        self.losses: list[dict] = []
        if state is not None:
            self.step = int(state["step"])
            self._load_optimiser(state)
        self._chain = Chain(source.rig.parents, source.rig.offsets)
        self._std = torch.tensor(self.std[self._chain.order], dtype=torch.float32)
        self._scale = torch.tensor(self.pos_scale, dtype=torch.float32)

    def lr(self, k: int) -> float:
        s = self.settings
        warm = max(1, min(s.warmup, self.total // 10))
        if k < warm:
            return s.lr * (k + 1) / warm
        u = (k - warm) / max(1, self.total - warm)
        return s.lr * (s.final_lr + (1.0 - s.final_lr) * 0.5 * (1.0 + math.cos(math.pi * min(u, 1.0))))

    def batch(self, k: int):
        """Step k's windows as tensors: the tokens, their key and missing masks, and of
        the missing frames (M of them, row-major) the baseline, the truth and the truth's
        world rotations and positions (level order; numpy's FK: no gradient is needed)."""
        rng = np.random.default_rng([self.settings.seed, k])
        rot, root, n = self.source.sample(rng, self.settings.batch, self.sizes, self.settings.gaps == "by_length")
        t = tokens(rot, root, n, self.sizes, self.pos_scale)
        m = t.missing
        wr, wp = positions(self.source.rig, rot[m], root[m])
        o = self._chain.order
        f = lambda a: torch.from_numpy(np.ascontiguousarray(a, np.float32))
        return (
            *(f(t.x), torch.from_numpy(t.key), torch.from_numpy(m)),
            *(f(t.rot[m]), f(t.root[m]), f(rot[m]), f(root[m]), f(wr[:, o]), f(wp[:, o])),
        )

    def losses_of(self, batch) -> dict[str, torch.Tensor]:
        x, key, missing, base_r, base_p, tq, tp, twq, twp = batch
        J = len(self._chain.order)
        y = self.net(x, key, rows=missing)
        r = y[:, : 3 * J].reshape(-1, J, 3)
        q = qmul(base_r, qexp(0.5 * r))
        q = q / torch.linalg.norm(q, dim=-1, keepdim=True)
        p = base_p + y[:, 3 * J :] * self._scale
        wq, wp = self._chain.world(q.index_select(1, self._chain.index), p)
        local = (q - _aligned(tq, q)).abs().mean()
        glob = (wq - _aligned(twq, wq)).abs().mean()
        pos = ((wp - twp) / self._std).abs().mean()
        return {"local": local, "global": glob, "position": pos, "total": local + glob + pos}

    def train_step(self) -> dict[str, float]:
        """One step (the next one); its losses."""
        k = self.step
        for g in self.opt.param_groups:
            g["lr"] = self.lr(k)
        out = self.losses_of(self.batch(k))
        self.opt.zero_grad(set_to_none=True)
        out["total"].backward()
        nn.utils.clip_grad_norm_(self.net.parameters(), self.settings.clip)
        if self.settings.weight_decay:
            with torch.no_grad():
                for w in self.net.parameters():
                    if w.ndim == 2:
                        w.mul_(1.0 - self.lr(k) * self.settings.weight_decay)
        self.opt.step()
        self.step = k + 1
        got = {name: float(v.detach()) for name, v in out.items()}
        self.losses.append(got)
        return got

    def model(self, info: dict | None = None) -> Model:
        return Model(self.source.rig, self.sizes, self.settings.arch, self.pos_scale, weights_of(self.net), info or {})

    # the optimiser's state, as named float32 arrays and a header (a checkpoint file)
    def optimiser_state(self) -> tuple[dict, dict[str, np.ndarray]]:
        names = [k for k, _ in self.net.named_parameters()]
        st = self.opt.state_dict()["state"]
        arrays: dict[str, np.ndarray] = {}
        steps = {}
        for i, name in enumerate(names):
            if i in st:
                arrays[f"exp_avg.{name}"] = st[i]["exp_avg"].numpy().astype(np.float32)
                arrays[f"exp_avg_sq.{name}"] = st[i]["exp_avg_sq"].numpy().astype(np.float32)
                steps[name] = float(st[i]["step"])
        header = {"step": self.step, "total": self.total, "adam_steps": steps, "std": self.std.tolist()}
        return header, arrays

    def _load_optimiser(self, state: dict) -> None:
        names = [k for k, _ in self.net.named_parameters()]
        arrays = state["arrays"]
        sd = self.opt.state_dict()
        st = {}
        for i, name in enumerate(names):
            if f"exp_avg.{name}" in arrays:
                st[i] = {
                    "step": torch.tensor(float(state["adam_steps"][name])),
                    "exp_avg": torch.from_numpy(arrays[f"exp_avg.{name}"].copy()),
                    "exp_avg_sq": torch.from_numpy(arrays[f"exp_avg_sq.{name}"].copy()),
                }
        sd["state"] = st
        self.opt.load_state_dict(sd)


def seconds_per_step(trainer: Trainer, steps: int = 10) -> float:
    """What a step takes on this machine: measured on a copy (the trainer is not moved),
    after three steps that warm the allocator up (the first steps are the slowest: timed
    from the first, a budget of 2.8 min trained 2.4)."""
    twin = copy.copy(trainer)
    twin.net = copy.deepcopy(trainer.net)
    twin.opt = torch.optim.Adam(twin.net.parameters(), lr=trainer.settings.lr)
    twin.losses = []
    twin.step = trainer.step
    for _ in range(3):
        twin.train_step()
    t0 = time.perf_counter()
    for _ in range(steps):
        twin.train_step()
    return (time.perf_counter() - t0) / steps


def steps_for(trainer: Trainer, seconds: float) -> int:
    """How many steps fit in `seconds` of training (a short timing first)."""
    return max(1, int(seconds / seconds_per_step(trainer)))


@dataclass
class Run:
    """What a training loop reports and is told: `on_step(trainer, losses)` after each step,
    `stop()` asked before each (Ctrl+C), `checkpoint(trainer)` every `checkpoint_s` seconds
    and at the end, `measure(trainer)` (the learning curve) every `curve_s` seconds."""

    on_step: Callable[[Trainer, dict], None] | None = None
    stop: Callable[[], bool] | None = None
    checkpoint: Callable[[Trainer], None] | None = None
    checkpoint_s: float = 300.0
    measure: Callable[[Trainer], None] | None = None
    curve_s: float = 120.0


def run(trainer: Trainer, loop: Run) -> bool:
    """Train to trainer.total steps; True when it got there, False when stopped."""
    last_ck = last_curve = time.monotonic()
    if loop.measure and trainer.step == 0:
        loop.measure(trainer)
    while trainer.step < trainer.total:
        if loop.stop and loop.stop():
            return False
        got = trainer.train_step()
        if loop.on_step:
            loop.on_step(trainer, got)
        now = time.monotonic()
        if loop.measure and now - last_curve >= loop.curve_s:
            loop.measure(trainer)
            last_curve = time.monotonic()
        if loop.checkpoint and now - last_ck >= loop.checkpoint_s and trainer.step < trainer.total:
            loop.checkpoint(trainer)
            last_ck = time.monotonic()
    if loop.measure:
        loop.measure(trainer)
    return True
