"""Stage 5 of a join: the feet. Before the frames are made, takes the Ends (stage 1) and B
placed (stage 2) and hands forward the leg schedule of foot alternation (leg_schedule: the
window of the transition in which each leg moves, thesis 5.1 (2)). After they are
assembled (stage 6), takes the joined clip and, per foot joint, the frames it should be
planted, and hands forward the clip with every planted foot held where it is planted by
CCD IK (core.ik), lifted clear of the floor where it moves (lock_feet, foot_offsets,
foot_turns), and the frames each foot joint is held.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from .. import fk, ik, quat
from ..clip import Clip
from ..runs import longest_true_run, true_runs
from .ends import Ends, Legs, positions_cm
from .seams import hermite

STEP_CM = 5.0  # a foot that must move more than this between A and B steps
STEP_S = 0.25  # the shortest step of foot alternation
STAGGER = ((0.0, 0.55), (0.45, 1.0))  # the legs' windows, first and second, in u
LOW_CM, SLOW_CM_S = 2.0, 30.0  # a foot this low (above its ground) and slower (cm/s) is down
CLEAR_CM = 3.0  # a foot in the air is kept this far above its ground
MIN_PLANT_S = 0.1  # a foot low and still for less than this is not planted
A_MAX_CM_S2 = 4000.0  # how hard a foot accelerates when the lock moves it (cm/s^2), at most
LOCK_SHARE, SOURCE_S = 0.75, 1.0  # and at most this share of its peak in this long of A and B
A_MIN_CM_S2 = 1500.0  # but may always accelerate this hard (a context of a planted foot shows no peak)
REACH = 0.97  # a foot is held only where the leg reaches, this nearly straight
ROUND_S = 0.025  # a foot's lift is rounded over this long (its corners would pop)
HOLD_CM = 10.0  # a planted foot is not held further than this from where it was


def leg_schedule(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    ends: Ends,
    alternate: bool,
    length_s: float,
):
    """Per side: the window (u0, u1) of the transition in which the leg moves, and whether
    its foot is planted before (at A's end) and after (at B's start) that window."""
    sched = {}
    legs, down_a, down_b = ends.legs, ends.down_a, ends.down_b
    feet = list(legs.foot.values())
    pa = positions_cm(a, [a_out], feet)[0]
    pb = positions_cm(b, [b_in], feet)[0]
    travel = {s: float(np.linalg.norm((pa[legs.foot[s]] - pb[legs.foot[s]])[[0, 2]])) for s in legs.foot}
    for s in legs.foot:
        sched[s] = [(0.0, 1.0), down_a[s], down_b[s]]
    # both feet planted at both ends, and both must get somewhere else: interpolated at once
    # they would slide (or fly) together, so one steps while the other stays, then the
    # other (thesis 5.1 (2)), given time for two steps
    stepping = [s for s in legs.foot if travel[s] > STEP_CM and down_a[s] and down_b[s]]
    if alternate and len(stepping) == 2 and length_s >= 2 * STEP_S:
        first = max(stepping, key=lambda s: travel[s])
        second = "R" if first == "L" else "L"
        sched[first][0] = STAGGER[0]
        sched[second][0] = STAGGER[1]
    return sched


# --- the foot lock -----------------------------------------------------------------------------------


def _runs_at_least(m: np.ndarray, k: int) -> np.ndarray:
    """m with its runs of True shorter than k frames cleared."""
    out = m.copy()
    for s, e in true_runs(m):
        if e - s < k:
            out[s:e] = False
    return out


def _plants(m: np.ndarray, from_a: bool, into_b: bool, step_far: np.ndarray, fps: float):
    """The contact runs [(s, e, anchor)] of a stretch of frames whose first is A's last (when
    from_a) and whose last is B's first (when into_b); anchor 'a' holds the foot where A has
    it, 'b' where B has it, 'land' where it lands. A run going on from A into B with the foot
    elsewhere in B (step_far) is a step: held at A, lifted, then held at B."""
    n = len(m)
    out = []
    for s, e in true_runs(m):
        touches_a, touches_b = from_a and s == 0, into_b and e == n
        if touches_a and touches_b:
            if step_far:
                swing = max(int(round(STEP_S * fps)), int(e - s) // 3)
                h = max(0, (int(e - s) - swing) // 2)
                if h:
                    out += [(s, s + h, "a"), (e - h, e, "b")]
            else:
                out.append((s, e, "ab"))
        elif touches_a:
            out.append((s, e, "a"))
        elif touches_b:
            out.append((s, e, "b"))
        else:
            out.append((s, e, "land"))
    return out


def _longest_run(m: np.ndarray) -> np.ndarray:
    """m with only its longest run of True left."""
    out = np.zeros_like(m)
    s, e = longest_true_run(m)
    out[s:e] = True
    return out


def _time_to_move(off: np.ndarray, cm_per_unit: float, fps: float, a_max_cm_s2: float = A_MAX_CM_S2, breaks=()) -> None:
    """Between two held stretches of `off` (NaN: not held), leave time for the change of
    offset to happen at no more than A_MAX_CM_S2: a smoothstep over g frames peaks at 6 d / g^2.
    Held frames next to a gap too short are let go (never the stretch's two ends)."""
    n = len(off)
    a_max = a_max_cm_s2 / fps**2
    known = ~np.isnan(off[:, 0])
    runs = [[s, e] for s, e in true_runs(known)]
    for k in breaks:  # known frames that are not one held stretch with their neighbours
        for i, (s, e) in enumerate(runs):
            if s < k < e:
                runs[i : i + 1] = [[s, k], [k, e]]
                break
    for r1, r2 in zip(runs[:-1], runs[1:]):
        while True:
            gap = r2[0] - (r1[1] - 1)
            delta = float(np.linalg.norm(off[r2[0]] - off[r1[1] - 1])) * cm_per_unit
            if gap >= np.sqrt(6.0 * delta / a_max) or delta < 1e-6:
                break
            can1 = r1[1] - r1[0] > 1 and r1[0] > 0 or (r1[0] == 0 and r1[1] - 1 > 0)
            can2 = r2[1] - r2[0] > 1 and r2[1] < n or (r2[1] == n and r2[0] < n - 1)
            if can1 and (not can2 or r1[1] - r1[0] >= r2[1] - r2[0]):
                r1[1] -= 1
                off[r1[1]] = np.nan
            elif can2:
                off[r2[0]] = np.nan
                r2[0] += 1
            else:
                break


def foot_offsets(
    ankle: np.ndarray,
    toe: np.ndarray | None,
    plants_: list,
    planted_toe: np.ndarray | None,
    cm_per_unit: float,
    ground_ankle=None,
    ground_toe=None,
    fps: float = 30.0,
    hip: np.ndarray | None = None,
    reach: float = 0.0,
    a_max_cm_s2: float = A_MAX_CM_S2,
):
    """How far (n, 3) the ankle must move at each frame of a stretch (its first and last
    frames fixed: A's last and B's first) so that the foot stays put while planted, moves
    smoothly between its plants, and clears the floor while it moves. While planted, the
    offset takes the ankle (or, with only the toe down, the toe) to its plant; between two
    plants the offset goes from the one's last to the other's first by a smoothstep; the
    stretch's ends have none. A plant is held only while that is within HOLD_CM."""
    n = len(ankle)
    hold = HOLD_CM / cm_per_unit
    off = np.full((n, 3), np.nan)
    off[0] = 0.0
    off[-1] = 0.0
    # the frame whose foot orientation a held frame keeps (-1: its own); a foot flat on the
    # ground does not roll, one on its toe does
    facing = np.full(n, -1, np.int64)
    for s, e, anchor in plants_:
        by_toe = toe is not None and planted_toe is not None and planted_toe[s:e].all() and anchor != "ab"
        pts = toe if by_toe and toe is not None else ankle
        if anchor == "a":
            goal = np.repeat(pts[0][None], e - s, 0)
        elif anchor == "b":
            goal = np.repeat(pts[-1][None], e - s, 0)
        elif anchor == "ab":
            u = np.linspace(0.0, 1.0, e - s)[:, None]
            goal = pts[s] + (pts[e - 1] - pts[s]) * u
        else:
            # a landing where the blend has none (the pieces' vote): where the foot is on
            # average over it, and none at all where the blended foot travels too far to
            # be standing there (catching it would pop the leg; the skate warning tells)
            goal = np.repeat(pts[s:e].mean(axis=0)[None], e - s, 0)
        o = goal - pts[s:e]
        far = np.hypot(o[:, 0], o[:, 2]) > hold
        if hip is not None:
            # a plant is held as long as the leg reaches it (not only HOLD_CM)
            far = np.linalg.norm(ankle[s:e] + o - hip[s:e], axis=-1) > REACH * reach
        if anchor == "land":
            # held where the blended foot comes within HOLD_CM of it (the longest such run)
            keep = _longest_run(~far & (np.hypot(o[:, 0], o[:, 2]) <= hold))
        elif anchor == "b":
            keep = np.ones(e - s, bool)
            bad = np.flatnonzero(far[::-1])
            if len(bad):
                keep[: e - s - int(bad[0])] = False
        else:
            keep = np.ones(e - s, bool)
            bad = np.flatnonzero(far)
            if len(bad) and anchor != "ab":
                keep[int(bad[0]) :] = False
        idx = np.arange(s, e)[keep]
        off[idx] = o[keep]
        if not by_toe and anchor != "ab":
            facing[idx] = {"a": 0, "b": n - 1}.get(anchor, s)
    # the stretch's fixed ends are stretches of their own unless a plant holds through them
    breaks = [
        k
        for k, through in ((1, any(s == 0 for s, _, _ in plants_)), (n - 1, any(e == n for _, e, _ in plants_)))
        if not through
    ]
    _time_to_move(off, cm_per_unit, fps, A_MAX_CM_S2, breaks)
    free = np.isnan(off[:, 0])  # not held: between plants, or a plant let go of
    held = ~free
    held[0] = held[-1] = False
    for s, e, _ in plants_:  # the stretch's ends count as held where a plant is
        held[s:e] |= ~free[s:e]
    facing[free] = -1
    free[0] = free[-1] = False
    _bridge(off)
    if ground_ankle is not None and CLEAR_CM > 0 and free.any():
        # a foot that moves clears the floor; the lift comes and goes with the swing
        clear = CLEAR_CM / cm_per_unit
        need = np.maximum(0.0, ground_ankle + clear - (ankle[:, 1] + off[:, 1]))
        if toe is not None and ground_toe is not None:
            need = np.maximum(need, ground_toe + clear - (toe[:, 1] + off[:, 1]))
        need = np.where(free, need, 0.0)
        a = a_max_cm_s2 / fps**2 / cm_per_unit  # the lift's largest acceleration, per frame^2
        for s, e in true_runs(free):
            if not need[s:e].any():
                continue
            # the lowest lift at least the need at every frame that accelerates no more than
            # a: the need dilated by a parabola, and rising from (and falling back to) the
            # ground at rest at the swing's ends
            t = np.arange(s, e, dtype=float)
            env = (need[s:e][None, :] - 0.5 * a * (t[:, None] - t[None, :]) ** 2).max(axis=1)
            # the corners where the pieces meet are rounded over ROUND_S; the lift starts and
            # ends that much inside the swing so that the rounding leaves it at rest there
            sigma = max(0.7, ROUND_S * fps)
            m = min(2.0 * sigma, (e - s) / 4.0)
            up = np.maximum(t - s + 1 - m, 0.0)
            down = np.maximum(e - t - m, 0.0)
            env = np.minimum(env, np.minimum(0.5 * a * up**2, 0.5 * a * down**2))
            env = np.clip(env, 0.0, 2.0 * clear)
            if len(env) > 2:
                env = gaussian_filter1d(env, sigma, mode="constant", cval=0.0)
            off[s:e, 1] += env
    return off, facing, held


def _bridge(off: np.ndarray) -> None:
    """Fill the NaN gaps of offsets (n, d) between known frames by cubic Hermite curves whose
    end tangents carry on the known runs' own rates (0 at the stretch's ends, where the
    offset stays 0): a planted foot lets go, and lands, with a continuous velocity (C1)
    rather than at once."""
    n = len(off)
    known = ~np.isnan(off[:, 0])
    k = np.flatnonzero(known)
    for k0, k1 in zip(k[:-1], k[1:]):
        if k1 - k0 < 2:
            continue
        m0 = off[k0] - off[k0 - 1] if 0 < k0 and known[k0 - 1] else np.zeros(off.shape[1])
        m1 = off[k1 + 1] - off[k1] if k1 < n - 1 and known[k1 + 1] else np.zeros(off.shape[1])
        T = float(k1 - k0)
        h00, h10, h01, h11 = hermite((np.arange(k0 + 1, k1) - k0) / T)
        off[k0 + 1 : k1] = (
            h00[:, None] * off[k0] + h10[:, None] * T * m0 + h01[:, None] * off[k1] + h11[:, None] * T * m1
        )


def foot_turns(world: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """World rotations (n, 4) of a foot that keeps the orientation of frame facing[t] where
    that is given; between, the offsets from its own orientation slerp from one held frame
    to the next (none at the stretch's ends)."""
    n = len(world)
    off = np.tile([1.0, 0.0, 0.0, 0.0], (n, 1))
    known = np.zeros(n, bool)
    known[0] = known[-1] = True
    held = facing >= 0
    off[held] = quat.mul_inv(world[facing[held]], world[held])
    known |= held
    # between held frames, the offsets' rotation vectors on C1 curves (_bridge)
    r = quat.log(quat.canonical(off)) * 2.0
    r[~known] = np.nan
    _bridge(r)
    return quat.mul(quat.exp(0.5 * r), world)


def _feet_accel_cm_s2(clip: Clip, lo: int, hi: int, feet: list[int]) -> dict:
    """How hard the lock may move each foot over frames [lo, hi) (cm/s^2): at most
    A_MAX_CM_S2, and no harder than LOCK_SHARE of the foot's own peak in the SOURCE_S around
    them (A's and B's frames), so that the lock never accelerates a leg more than its clips
    do (but always A_MIN_CM_S2). One FK of both stretches for all the feet."""
    k = max(3, int(round(SOURCE_S * clip.fps)))
    parts = [(f0, f1) for f0, f1 in ((max(0, lo - k), lo), (hi, min(clip.n_frames, hi + k))) if f1 - f0 >= 3]
    if not parts:
        return {f: A_MAX_CM_S2 for f in feet}
    pos = positions_cm(clip, np.concatenate([np.arange(f0, f1) for f0, f1 in parts]), feet)
    out = {}
    for f in feet:
        peak, at = 0.0, 0
        for f0, f1 in parts:
            p = pos[at : at + f1 - f0, f]
            peak = max(peak, float(np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max()) * clip.fps**2)
            at += f1 - f0
        out[f] = float(min(A_MAX_CM_S2, max(LOCK_SHARE * peak, A_MIN_CM_S2)))
    return out


def lock_feet(
    clip: Clip, lo: int, hi: int, planted_: dict, legs: Legs, ground: dict | None = None
) -> tuple[Clip, dict]:
    """Hold planted feet still over frames [lo, hi) of `clip` (the transition), the frames
    around them untouched (foot_offsets says where each ankle goes). A foot that is low and
    all but still is planted too, whatever `planted_` says. The leg (thigh, knee) takes the
    ankle there by CCD IK; the foot keeps the way it faced in the world (no twisting a foot to
    reach a toe). Returns the clip and, per foot and toe joint, the frames (F,) it is held."""
    a0, a1 = max(lo - 1, 0), min(hi + 1, clip.n_frames)
    sub = clip.slice(a0, a1)
    used = [j for side in legs.foot for j in legs.effectors(side) + [int(legs.joints[side][0])]]
    wrot, pos = fk.forward(sub.skeleton, sub.rotations, sub.translations, used)
    inner = slice(lo - a0, hi - a0)
    cm_ = clip.cm_per_unit
    targets = {}
    turned = {}
    held: dict = {}
    a_max = _feet_accel_cm_s2(clip, lo, hi, list(legs.foot.values()))
    for side, foot in legs.foot.items():
        toe = legs.toe.get(side)
        masks = {}
        for j in [x for x in (foot, toe) if x is not None]:
            m = planted_[j][a0:a1].copy() if j in planted_ else np.zeros(a1 - a0, bool)
            if ground is not None and j in ground:
                h = (pos[:, j, 1] - ground[j]) * cm_
                step = np.r_[np.inf, np.hypot(*np.diff(pos[:, j][:, [0, 2]], axis=0).T) * cm_]
                low = (h < LOW_CM) & (step < SLOW_CM_S / clip.fps)
                m[inner] |= _runs_at_least(low, max(2, int(round(MIN_PLANT_S * clip.fps))))[inner]
            masks[j] = m
        down = masks[foot] | (masks[toe] if toe is not None else False)
        far = np.hypot(*(pos[-1, foot] - pos[0, foot])[[0, 2]]) * cm_ > STEP_CM
        pl = _plants(down, a0 < lo, a1 > hi, far, clip.fps)
        off, facing, held_ = foot_offsets(
            pos[:, foot],
            pos[:, toe] if toe is not None else None,
            pl,
            masks[toe] & ~masks[foot] if toe is not None else None,
            cm_,
            ground.get(foot) if ground else None,
            ground.get(toe) if ground and toe is not None else None,
            clip.fps,
            pos[:, legs.joints[side][0]],
            legs.reach(clip.skeleton, side),
            a_max[foot],
        )
        turned[foot] = foot_turns(wrot[:, foot], facing)
        for j in [x for x in (foot, toe) if x is not None]:
            m = np.zeros(clip.n_frames, bool)
            m[a0:a1] = held_ & (masks[j] | (facing >= 0))
            held[j] = m
        f = np.arange(inner.start, inner.stop)
        f = f[np.linalg.norm(off[f], axis=-1) * cm_ > 1e-3]
        if len(f):
            targets[foot] = (f, pos[f, foot] + off[f])
    if targets:
        sub, _ = ik.lock(sub, targets, ramp=0, chain_length=3)  # the offsets ramp already
    # the feet face the world as foot_turns says (a held foot does not roll); the legs above
    # them took the ankles where they go
    parents = [int(clip.skeleton.parents[foot]) for foot in turned]
    new_rot = fk.forward(sub.skeleton, sub.rotations, sub.translations, parents)[0]
    rot = sub.rotations.copy()
    for foot, w in turned.items():
        p = int(clip.skeleton.parents[foot])
        rot[inner, foot] = quat.mul(quat.inv(new_rot[inner, p]), w[inner])
    sub = sub.with_motion(rot, sub.translations)
    rot = clip.rotations.copy()
    tr = clip.translations.copy()
    rot[lo:hi] = sub.rotations[inner]
    tr[lo:hi] = sub.translations[inner]
    return clip.with_motion(rot, tr), held
