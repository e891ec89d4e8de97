"""CCD inverse kinematics (thesis section 3.4, eq. 3.3-3.4), vectorised over frames, and the
foot locking that repairs slide after decoding or blending.

CCD: for each joint C of a chain, with A the effector's position and B its target, the
rotation taking CA to CB (axis CA x CB, angle from CA . CB, eq. 3.3) is applied to C's world
rotation, Q_C = Quat * Q_C (eq. 3.4). The thesis goes top-down (root to tip) so that the
intermediate joints stay close to where they were; the usual bottom-up order is here too.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import fk, quat
from .clip import Clip
from .skeleton import Skeleton

TOLERANCE_CM = 0.01  # 0.1 mm
MAX_ITERATIONS = 30


@dataclass
class Solve:
    rotations: np.ndarray  # (n, len(chain), 4) new local rotations of the chain's joints
    reached: np.ndarray  # (n,) the effector is within tolerance of its target
    error: np.ndarray  # (n,) remaining distance, file units
    iterations: int


def _chain_world(parent_rot, parent_pos, local_rot, local_tr):
    """World rotations and positions (n, L, .) down a chain from its parent's world transform."""
    n, L = local_rot.shape[:2]
    wr = np.empty((n, L, 4))
    wp = np.empty((n, L, 3))
    r, p = parent_rot, parent_pos
    for i in range(L):  # a loop over the chain's joints (at most a few), never frames
        p = p + quat.mul_vec(r, local_tr[:, i])
        r = quat.mul(r, local_rot[:, i])
        wr[:, i], wp[:, i] = r, p
    return wr, wp


def _knee_step(wr_a, wp_a, target, c):
    """Bend joint c (the knee) in its current bend plane so that the effector is as far
    from joint c - 1 (the hip) as the target is: the law of cosines. The aiming CCD steps
    then converge in an iteration or two, where pure CCD crawls on a nearly straight leg."""
    H, K, A = wp_a[:, c - 1], wp_a[:, c], wp_a[:, -1]
    u, v = H - K, A - K
    a, b = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
    d = np.clip(np.linalg.norm(target - H, axis=-1), np.abs(a - b) + 1e-9, a + b - 1e-9)
    cos0 = np.clip(np.sum(u * v, -1) / np.maximum(a * b, 1e-300), -1, 1)
    cos1 = np.clip((a * a + b * b - d * d) / np.maximum(2 * a * b, 1e-300), -1, 1)
    n = quat.cross(u, v)
    nn = np.linalg.norm(n, axis=-1)
    straight = nn <= 1e-9 * np.maximum(a * b, 1e-300)
    if straight.any():  # a straight knee has no bend plane: bend towards the target's side
        alt = quat.cross(u, target - H)
        alt = np.where(
            (np.linalg.norm(alt, axis=-1) > 1e-12)[:, None], alt, quat.mul_vec(wr_a[:, c], np.array([1.0, 0, 0]))
        )
        n = np.where(straight[:, None], alt, n)
        nn = np.linalg.norm(n, axis=-1)
    angle = np.arccos(cos1) - np.arccos(cos0)
    return quat.mul(quat.from_axis_angle(n / np.maximum(nn, 1e-300)[:, None], angle), wr_a[:, c])


def ccd(
    parent_rot: np.ndarray,
    parent_pos: np.ndarray,
    local_rot: np.ndarray,
    local_tr: np.ndarray,
    target: np.ndarray,
    tolerance: float,
    order: str = "top-down",
    max_iterations: int = MAX_ITERATIONS,
    triangulate: bool = True,
) -> Solve:
    """Move the chain's last joint (the effector) to `target` (n, 3) by rotating the joints
    above it. parent_*: world transform of the chain's parent (n, 4) / (n, 3); local_rot
    (n, L, 4), local_tr (n, L, 3): the chain's local motion. With `triangulate`, the joint
    just above the effector's parent (a knee, in a hip-knee-ankle chain) bends to the
    target's distance (_knee_step) instead of aiming. The effector's own rotation is
    unchanged. Sweeps until every frame is within `tolerance` or `max_iterations`."""
    if order not in ("top-down", "bottom-up"):
        raise ValueError("order is 'top-down' or 'bottom-up'")
    rot = local_rot.copy()
    L = rot.shape[1]
    joints = list(range(L - 1)) if order == "top-down" else list(range(L - 2, -1, -1))
    knee = L - 2 if (triangulate and L >= 3) else -1
    it = 0
    wr, wp = _chain_world(parent_rot, parent_pos, rot, local_tr)
    err = np.linalg.norm(wp[:, -1] - target, axis=-1)
    while it < max_iterations:
        active = err > tolerance
        if not active.any():
            break
        it += 1
        a = np.flatnonzero(active)
        for c in joints:
            wr_a, wp_a = _chain_world(parent_rot[a], parent_pos[a], rot[a], local_tr[a])
            if c == knee:
                new_world = _knee_step(wr_a, wp_a, target[a], c)
            else:
                ca = wp_a[:, -1] - wp_a[:, c]
                cb = target[a] - wp_a[:, c]
                q = quat.between(ca, cb)  # eq. 3.3
                new_world = quat.mul(q, wr_a[:, c])  # eq. 3.4: Q_C = Quat * Q_C
            up = parent_rot[a] if c == 0 else wr_a[:, c - 1]
            rot[a, c] = quat.mul(quat.inv(up), new_world)
        wr, wp = _chain_world(parent_rot, parent_pos, rot, local_tr)
        err = np.linalg.norm(wp[:, -1] - target, axis=-1)
    return Solve(rot, err <= tolerance, err, it)


def leg_chain(skeleton: Skeleton, effector: int, length: int = 3) -> list[int]:
    """The effector and its parent, grandparent ...: up to `length` joints, top first."""
    chain = [effector]
    while len(chain) < length and skeleton.parents[chain[-1]] >= 0:
        chain.append(int(skeleton.parents[chain[-1]]))
    return chain[::-1]


def solve_targets(
    clip: Clip,
    effector: int,
    frames: np.ndarray,
    targets: np.ndarray,
    order: str = "top-down",
    chain_length: int = 3,
    tolerance_cm: float = TOLERANCE_CM,
) -> tuple[Clip, Solve]:
    """A copy of `clip` whose `effector` reaches `targets` (n, 3, file units) at `frames`."""
    out, sols = solve_many(clip, [(effector, frames, targets)], order, chain_length, tolerance_cm)
    return out, sols[0]


def solve_many(
    clip: Clip, items: list, order: str = "top-down", chain_length: int = 3, tolerance_cm: float = TOLERANCE_CM
) -> tuple[Clip, list[Solve]]:
    """solve_targets() of several effectors at once, `items` = [(effector, frames, targets)]:
    their chains must share no joint and none may hold another's effector below it (two
    legs). Their frames are solved side by side in one CCD run, each frame as it would be
    alone (a frame stops when it is within tolerance)."""
    sk = clip.skeleton
    chains = [leg_chain(sk, int(e), chain_length) for e, _, _ in items]
    if len({len(c) for c in chains}) > 1:
        raise ValueError("solve_many: the chains are not of one length")
    frames = [np.asarray(f, int) for _, f, _ in items]
    tops = [int(sk.parents[c[0]]) for c in chains]
    every = np.unique(np.concatenate(frames))  # the chains' parents, at the frames solved
    wrot, wpos = fk.forward(sk, clip.rotations[every], clip.translations[every], [max(t, 0) for t in tops])
    pr, pp, lr, lt = [], [], [], []
    for chain, f, top in zip(chains, frames, tops):
        if top >= 0:
            k = np.searchsorted(every, f)
            pr.append(wrot[k, top])
            pp.append(wpos[k, top])
        else:
            pr.append(np.tile([1.0, 0, 0, 0], (len(f), 1)))
            pp.append(np.zeros((len(f), 3)))
        lr.append(clip.rotations[f][:, chain])
        lt.append(clip.translations[f][:, chain])
    sol = ccd(
        np.concatenate(pr),
        np.concatenate(pp),
        np.concatenate(lr),
        np.concatenate(lt),
        np.concatenate([np.asarray(t, float).reshape(-1, 3) for _, _, t in items]),
        tolerance_cm / clip.cm_per_unit,
        order,
    )
    rot = clip.rotations.copy()
    sols = []
    at = 0
    for chain, f in zip(chains, frames):
        part = slice(at, at + len(f))
        at += len(f)
        rot[np.ix_(f, np.asarray(chain))] = sol.rotations[part]
        sols.append(Solve(sol.rotations[part], sol.reached[part], sol.error[part], sol.iterations))
    return clip.with_motion(rot, clip.translations.copy()), sols


def _batches(sk: Skeleton, effectors: list[int], chain_length: int) -> bool:
    """Whether the effectors' chains can be solved in one solve_many() run."""
    chains = [leg_chain(sk, j, chain_length) for j in effectors]
    return len({len(c) for c in chains}) == 1 and _independent(sk, chains)


def _independent(sk: Skeleton, chains: list[list[int]]) -> bool:
    """No chain's joint lies on another's way from the root to its effector: solving one
    moves neither the other's joints nor its effector (two legs)."""
    for c in chains:
        above = set(sk.chain(c[-1]))
        if any(above & set(d) for d in chains if d is not c):
            return False
    return True


# --- foot locking after decoding or blending ----------------------------------------------------


@dataclass
class Plant:
    """A contact of joint `joint` over frames [start, stop): where it was at its first and
    last frame (file units). In between, the joint goes straight from one to the other: a
    planted foot stays put, a rolling one (heel to toe) drifts as it did."""

    joint: int
    start: int
    stop: int
    first: np.ndarray
    last: np.ndarray

    def path(self) -> np.ndarray:
        n = self.stop - self.start
        t = np.arange(n)[:, None] / max(n - 1, 1)
        return self.first[None] + (self.last - self.first)[None] * t


def plants(clip: Clip, contacts, positions: np.ndarray | None = None, parts=("foot", "toe")) -> list[Plant]:
    """Where each contact of `clip` began and ended (the few bytes a .seamz file keeps)."""
    pos = fk.positions(clip) if positions is None else positions
    out = []
    for k in contacts.of_parts(parts):
        j = int(contacts.joints[k])
        for s, e in contacts.intervals(k):
            out.append(Plant(j, s, e, pos[s, j].copy(), pos[e - 1, j].copy()))
    return out


def _smoothstep(x):
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def lock(
    clip: Clip, targets: dict, ramp: int | None = None, order: str = "top-down", chain_length: int = 3
) -> tuple[Clip, dict]:
    """Pull joints onto targets: `targets` maps a joint to (frames, positions (n, 3)) of its
    contact frames. Around each run of frames, the correction ramps in and out over `ramp`
    frames (smoothstep, default 0.1 s); other frames are not touched. Joints are solved
    parents first (an ankle before its toe). Returns the clip and, per joint, the share of
    target frames reached within 0.1 mm."""
    ramp = max(1, int(round(0.1 * clip.fps))) if ramp is None else ramp
    sk = clip.skeleton
    depth = sk.depth
    out = clip
    reached = {}
    todo_joints = [j for j in sorted(targets, key=lambda j: depth[j]) if len(targets[j][0])]
    while todo_joints:
        # joints whose chains do not touch are solved together, in one CCD run (two feet)
        batch = [todo_joints.pop(0)]
        while todo_joints and _batches(sk, batch + todo_joints[:1], chain_length):
            batch.append(todo_joints.pop(0))
        pos_all = fk.forward(sk, out.rotations, out.translations, batch)[1]
        items, inside = [], []
        for j in batch:
            frames, tgt = targets[j]
            frames = np.asarray(frames, int)
            pos = pos_all[:, j]
            goal = pos.copy()
            weight = np.zeros(clip.n_frames)
            goal[frames] = tgt
            weight[frames] = 1.0
            # ramps: before each run's first frame and after its last, the run's offset fades
            runs = np.split(frames, np.flatnonzero(np.diff(frames) > 1) + 1)
            for run in runs:
                s, e = int(run[0]), int(run[-1])
                for r in range(1, ramp + 1):
                    w = _smoothstep(1.0 - r / (ramp + 1))
                    for f, edge in ((s - r, s), (e + r, e)):
                        if 0 <= f < clip.n_frames and weight[f] < w:
                            weight[f] = w
                            goal[f] = pos[f] + w * (goal[edge] - pos[edge])
            todo = np.flatnonzero(weight > 0)
            items.append((j, todo, goal[todo]))
            inside.append(np.isin(todo, frames))
        out, sols = solve_many(out, items, order, chain_length)
        for (j, _, _), sol, ins in zip(items, sols, inside):
            reached[j] = float(sol.reached[ins].mean()) if ins.any() else 1.0
    return out, reached


def stored_targets(plants_: Sequence[Plant]) -> dict:
    """lock() targets from planted contacts: each joint on its plant's path."""
    by_joint: dict[int, tuple[list[np.ndarray], list[np.ndarray]]] = {}
    for p in plants_:
        f, t = by_joint.setdefault(p.joint, ([], []))
        f.append(np.arange(p.start, p.stop))
        t.append(p.path())
    return {j: (np.concatenate(f), np.concatenate(t)) for j, (f, t) in by_joint.items()}


def spline_targets(
    clip: Clip, contacts, kept: np.ndarray, positions: np.ndarray | None = None, parts=("foot", "toe")
) -> dict:
    """lock() targets the thesis' way: at the contact frames, the feet where a cubic spline
    through their positions at the kept frames puts them."""
    from scipy.interpolate import CubicSpline

    pos = fk.positions(clip) if positions is None else positions
    kept = np.asarray(kept, int)
    out = {}
    for k in contacts.of_parts(parts):
        j = int(contacts.joints[k])
        frames = np.flatnonzero(contacts.mask[:, k])
        if len(frames) and len(kept) >= 2:
            out[j] = (frames, CubicSpline(kept, pos[kept, j], axis=0)(frames))
    return out


def repair(
    decoded: Clip,
    plants_: Sequence[Plant] | None = None,
    kept: np.ndarray | None = None,
    method: str = "stored",
    order: str = "top-down",
) -> tuple[Clip, dict]:
    """Foot slide repaired after decoding: the feet pulled back to where the original
    planted them (`plants_`, stored in the .seamz file), or, the thesis' way, to a cubic
    spline through their positions at the `kept` frames on the contacts found in the
    decoded clip. Frames away from contacts are unchanged."""
    from . import contact

    if method == "stored":
        if not plants_:
            return decoded, {}
        targets = stored_targets(plants_)
    elif method == "spline":
        if kept is None:
            kept = np.arange(0, decoded.n_frames, 4)
        targets = spline_targets(decoded, contact.detect(decoded), kept)
    else:
        raise ValueError("method is 'stored' or 'spline'")
    return lock(decoded, targets, order=order)
