"""What a join cannot hide: warnings measured against A and B themselves.

check() looks at a joined clip (A's frames up to the cut, the transition, B placed) and
says where the transition does something neither source does. The sources are
metrics.sources(): up to metrics.SOURCE_S seconds of A that end at its out-point and of B
that start at its in-point, the phrase a person sees either side of the cut (a whole take
is misleading: a jump a minute before the cut would excuse a pop here). bench/seams.py and
the tests hold joins to the same frames. Every threshold is in cm, cm/s or s and converted
with the clip's own frame rate.

pop     a joint accelerates over the transition more than POP times its peak in A and B
        (metrics.pop_ratios; the reference chain above the body is not counted).
skate   the feet slide (LAFAN1's skate, metrics.skate) more than SKATE_FACTOR times the
        sources' own rate plus SKATE_MARGIN_CM_S.
floor   B's feet at its in-point stand more than FLOOR_CM off A's floor: a box, a step, a
        floor of another height.
flight  both feet are off the ground inside the transition for longer than the sources'
        longest flight plus FLIGHT_MARGIN_S.
speed   the body joint's horizontal speed changes faster (cm/s^2, over SPEED_SMOOTH_S) than
        anywhere in A or B, times SPEED_FACTOR.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .. import contact, fk
from ..clip import Clip
from ..motion_root import body_joint, body_joints
from ..resample import resample
from ..runs import longest_true_run
from . import metrics
from .ends import Legs

FLOOR_CM = contact.HEIGHT_ON  # B's feet this far off A's floor: contact would not call them down on it
OFF_CM = contact.HEIGHT_ON  # a foot whose joints are all this far above its ground is off it
FLIGHT_MARGIN_S = 0.15
SKATE_FACTOR = 2.0
SKATE_MARGIN_CM_S = 1.5  # 0.05 cm/frame at LAFAN1's 30 fps, the rate its skate is quoted at
SPEED_SMOOTH_S = 0.1  # speeds and their changes are taken over this long (capture jitter)
SPEED_FACTOR = 1.5
SPEED_FLOOR_CM_S2 = 100.0  # about 0.1 g: a change of pace slower than this is not a lurch
SHORT_S = 0.25  # a source shorter than this (an in-betweening target) cannot tell its own floor
KINDS = ("pop", "skate", "floor", "flight", "speed")


@dataclass(frozen=True)
class Warning:  # a report, never raised (the name the reports print)
    kind: str
    frames: tuple[int, int]  # first and last frame concerned, in the joined clip's numbering
    detail: str
    joint: str | None = None

    def as_json(self) -> dict:
        return {"kind": self.kind, "frames": [int(self.frames[0]), int(self.frames[1])], "detail": self.detail}

    def shifted(self, by: int) -> Warning:
        return replace(self, frames=(self.frames[0] + by, self.frames[1] + by))


@dataclass
class _Source:
    """A's or B's frames around the cut: world positions (n, J, 3) in cm, each foot
    joint's ground level (cm) and whether it is down (n, K)."""

    pos: np.ndarray
    fps: float
    ground: dict
    down: dict
    peak: np.ndarray  # each joint's peak acceleration, cm/frame^2 (metrics.peak_acceleration)


def _source(clip: Clip, pos_cm: np.ndarray, lo: int, hi: int, limbs, ground_cm: dict | None = None) -> _Source:
    """frames lo..hi - 1 of `clip`, whose world positions in cm are `pos_cm`; kept for the
    next check of the same cut, as source_positions_cm keeps its positions."""
    key = (id(clip), lo, hi, None if ground_cm is None else tuple(sorted(ground_cm.items())))
    hit = _SOURCE_FACTS.get(key)
    if hit is not None and hit[0] is clip and hit[1] is pos_cm:
        return hit[2]
    if len(_SOURCE_FACTS) > 64:
        _SOURCE_FACTS.clear()
    peak = metrics.peak_acceleration(pos_cm)
    if not limbs.foot:
        out = _Source(pos_cm, clip.fps, {}, {}, peak)
    else:
        cm = clip.cm_per_unit
        levels = None if ground_cm is None else {j: g / cm for j, g in ground_cm.items()}
        c = contact.detect(
            clip.slice(lo, hi), ("foot", "toe"), positions=pos_cm / cm, limbs=limbs, ground_levels=levels
        )
        ground = {int(j): float(g) * cm for j, g in zip(c.joints, c.ground)}
        down = {int(j): c.mask[:, k] for k, j in enumerate(c.joints)}
        out = _Source(pos_cm, clip.fps, ground, down, peak)
    _SOURCE_FACTS[key] = (clip, pos_cm, out)
    return out


_SOURCE_FACTS: dict = {}  # (id(clip), lo, hi, ground) -> (clip, positions, _Source)


_LIMBS: dict = {}  # id(skeleton) -> (skeleton, Legs, Limbs): found once per rig


def _limbs(sk):
    hit = _LIMBS.get(id(sk))
    if hit is None or hit[0] is not sk:
        if len(_LIMBS) > 64:
            _LIMBS.clear()
        hit = _LIMBS[id(sk)] = (sk, Legs.of(sk), contact.find_limbs(sk))
    return hit[1], hit[2]


_SOURCES: dict = {}  # (id(clip), lo, hi) -> (clip, positions): a drag re-checks one cut's sources


def source_positions_cm(clip: Clip, lo: int, hi: int) -> np.ndarray:
    """World positions (hi - lo, J, 3) in cm of frames lo..hi - 1 of a source clip, kept for
    the next join of the same cut (tuning a transition's length changes none of them)."""
    key = (id(clip), lo, hi)
    hit = _SOURCES.get(key)
    if hit is not None and hit[0] is clip:
        return hit[1]
    if len(_SOURCES) > 64:
        _SOURCES.clear()
    pos = fk.forward(clip.skeleton, clip.rotations[lo:hi], clip.translations[lo:hi] * clip.cm_per_unit)[1]
    _SOURCES[key] = (clip, pos)
    return pos


def _positions_cm(parts: list) -> list[np.ndarray]:
    """World positions in cm of several (clip, lo, hi) of one skeleton's topology, in one
    pass of FK (positions are linear in the translations, so each part goes in cm)."""
    rot = np.concatenate([c.rotations[lo:hi] for c, lo, hi in parts])
    tr = np.concatenate([c.translations[lo:hi] * c.cm_per_unit for c, lo, hi in parts])
    pos = fk.forward(parts[0][0].skeleton, rot, tr)[1]
    cuts = np.cumsum([0] + [hi - lo for _, lo, hi in parts])
    return [pos[s:e] for s, e in zip(cuts[:-1], cuts[1:])]


def _off(pos: np.ndarray, feet: list[int], ground: np.ndarray, legs: Legs) -> np.ndarray:
    """(n,) both feet off the ground: every joint of every foot OFF_CM above its ground
    (`ground` (K,) or (n, K), in the order of `feet`)."""
    high = pos[:, feet, 1] - ground > OFF_CM
    k = {j: i for i, j in enumerate(feet)}
    per_side = [high[:, [k[j] for j in legs.effectors(s)]].all(axis=1) for s in legs.foot]
    return np.logical_and.reduce(per_side)


def _speed_change(xz: np.ndarray, fps: float) -> tuple[np.ndarray, int]:
    """|d speed / dt| (cm/s^2) of a horizontal path (n, 2) in cm, speeds and their change
    each taken over SPEED_SMOOTH_S, and the frame the first value belongs to."""
    w = max(1, int(round(SPEED_SMOOTH_S * fps)))
    if len(xz) <= 2 * w:
        return np.zeros(0), w
    speed = np.linalg.norm(xz[w:] - xz[:-w], axis=-1) * fps / w
    return np.abs(speed[w:] - speed[:-w]) * fps / w, w


def _span(frames: np.ndarray, lo: int, hi: int) -> tuple[int, int]:
    return (int(frames.min()), int(frames.max())) if len(frames) else (lo, hi)


def check(
    joined: Clip, first: int, length: int, a: Clip, a_out: int, b: Clip, b_in: int, report: dict | None = None
) -> list[Warning]:
    """The warnings of a join: `joined` (in A's units and frame rate) holds the transition
    at frames first..first + length - 1, A's frames before and B's after; `a` and `b` are
    the source clips (B as given, before it was placed), cut at a_out and b_in. Frames are
    in the joined clip's numbering, the warnings in the order of KINDS. `report`, if given,
    is filled with the figures the warnings are judged on (bench/seams.py prints them):
    'pop' (J,) ratios; 'skate', 'source_skate' and 'skate_limit' in cm/frame."""
    if length < 1 or first < 1 or first + length >= joined.n_frames:
        return []
    if abs(b.fps - joined.fps) > 1e-6 * joined.fps:  # held to B at the join's rate
        b_in = min(int(round(b_in * joined.fps / b.fps)), b.n_frames - 1)
        b = resample(b, joined.fps)
    sk = joined.skeleton
    fps = joined.fps
    legs, limbs = _limbs(sk)
    feet = [j for s in legs.foot for j in legs.effectors(s)]
    span_a, span_b = metrics.sources(a.n_frames, a_out, a.fps, b.n_frames, b_in, b.fps)
    a_lo, b_hi = span_a.start, span_b.stop
    w = max(1, int(round(SPEED_SMOOTH_S * fps)))
    lo = max(0, first - 2 * w - 2)
    hi = min(joined.n_frames, first + length + 2 * w + 2)
    pa, pb = source_positions_cm(a, a_lo, a_out + 1), source_positions_cm(b, b_in, b_hi)
    pj = _positions_cm([(joined, lo, hi)])[0]
    src_a = _source(a, pa, a_lo, a_out + 1, limbs)
    short_b = b_hi - b_in < max(3, SHORT_S * b.fps)
    src_b = _source(b, pb, b_in, b_hi, limbs, src_a.ground if short_b else None)
    f0 = first - lo  # the transition's first frame in pj
    tr = slice(f0, f0 + length)
    last = first + length - 1
    out: list[Warning] = []

    # pop
    body = body_joints(sk)
    ratios = metrics.pop_ratios(pj, f0, length, src_a.pos, src_b.pos, body, peaks=(src_a.peak, src_b.peak))
    if report is not None:
        report.update(pop=ratios, skate=0.0, source_skate=0.0, skate_limit=SKATE_MARGIN_CM_S / fps)
    j = int(np.argmax(ratios))
    if ratios[j] > metrics.POP:
        s0, s1 = max(f0 - 1, 1), min(f0 + length, len(pj) - 2)
        acc = np.linalg.norm(pj[s0 + 1 : s1 + 2] - 2 * pj[s0 : s1 + 1] + pj[s0 - 1 : s1], axis=-1)[:, j]
        over = np.flatnonzero(acc / (acc.max() / ratios[j]) > metrics.POP) + s0 + lo
        out.append(
            Warning(
                "pop",
                _span(over, first, last),
                f"{sk.names[j]} accelerates {ratios[j]:.1f}x its peak in A and B "
                f"({acc.max() * fps**2 / 100:.0f} m/s^2)",
                sk.names[j],
            )
        )

    if feet:
        k = len(feet)
        ga = np.array([src_a.ground[f] for f in feet])
        gb = np.array([src_b.ground[f] for f in feet])
        m = body_joint(sk)
        # where the join put B up or down (only turned and slid on the ground today)
        dy = float(pj[f0 + length, m, 1] - pb[0, m, 1])
        u = (np.arange(1, length + 1) / (length + 1))[:, None]
        ground_t = ga + (gb + dy - ga) * u  # the transition goes from A's floor to B's: (L, K)

        # skate
        def rate(pos, ground, f, prev=None) -> float:
            if len(pos) < (1 if prev is not None else 2):
                return 0.0
            return metrics.skate(pos[None], f, ground, None if prev is None else prev[None]) * fps

        own = max(rate(src_a.pos, ga, feet), rate(src_b.pos, gb, feet))
        limit = SKATE_FACTOR * own + SKATE_MARGIN_CM_S
        got = rate(pj[tr], ground_t, feet, pj[f0 - 1])
        if report is not None:
            report.update(skate=got / fps, source_skate=own / fps, skate_limit=limit / fps)
        if got > limit:
            per = metrics.skate_per_frame(pj[f0 - 1 : f0 + length], feet, ground_t)[1:] * fps
            worst = max(
                legs.foot,
                key=lambda s: rate(
                    pj[tr], ground_t[:, [feet.index(e) for e in legs.effectors(s)]], legs.effectors(s), pj[f0 - 1]
                ),
            )
            name = sk.names[legs.foot[worst]]
            out.append(
                Warning(
                    "skate",
                    _span(np.flatnonzero(per > limit) + first, first, last),
                    f"the feet slide {got:.1f} cm/s (worst {name}), A and B {own:.1f} cm/s",
                    name,
                )
            )

        # floor: B's lowest foot joint standing at its in-point (down, or still: a foot at
        # rest on a box is not down on B's floor, but it stands on something), else its floor
        pb0 = src_b.pos[:2, feet]
        still = (np.linalg.norm(pb0[1] - pb0[0], axis=-1) * src_b.fps < contact.SPEED_ON) if len(pb0) > 1 else []
        down = [i for i, f in enumerate(feet) if src_b.down[f][0] or (len(still) and still[i])]
        h_b = src_b.pos[0, feet, 1] if down else gb
        idx = down if down else list(range(k))
        off = h_b[idx] + dy - ga[idx]
        # a foot standing on B's floor has a joint at that joint's own ground: the offset
        # nearest zero (a joint whose ground level a window misjudged does not decide)
        d = float(off[np.argmin(np.abs(off))])
        if abs(d) > FLOOR_CM and not short_b:
            where = "above" if d > 0 else "below"
            out.append(
                Warning(
                    "floor",
                    (first, last),
                    f"B's feet at its in-point are {abs(d):.0f} cm {where} A's floor (a box, a step, another floor)",
                )
            )

        # flight
        def longest_s(pos, ground, f) -> float:
            s, e = longest_true_run(_off(pos, feet, ground, legs))
            return (e - s) / f

        own_s = max(longest_s(src_a.pos, ga, src_a.fps), longest_s(src_b.pos, gb, src_b.fps))
        s, e = longest_true_run(_off(pj[tr], feet, ground_t, legs))
        if (e - s) / fps > own_s + FLIGHT_MARGIN_S:
            out.append(
                Warning(
                    "flight",
                    (first + s, first + e - 1),
                    f"both feet off the ground for {(e - s) / fps:.2f} s; A and B at most {own_s:.2f} s",
                )
            )

    # speed
    m = body_joint(sk)
    own_acc = [_speed_change(p.pos[:, m][:, [0, 2]], p.fps)[0] for p in (src_a, src_b)]
    own_max = max((float(x.max()) for x in own_acc if len(x)), default=0.0)
    acc, off0 = _speed_change(pj[:, m][:, [0, 2]], fps)
    at = np.arange(len(acc)) + off0  # the frame of pj each value belongs to
    inside = (at >= f0) & (at < f0 + length)
    limit = max(SPEED_FACTOR * own_max, SPEED_FLOOR_CM_S2)
    if inside.any() and acc[inside].max() > limit:
        over = at[inside & (acc > limit)] + lo
        out.append(
            Warning(
                "speed",
                _span(over, first, last),
                f"{sk.names[m]}'s speed changes at {acc[inside].max() / 100:.1f} m/s^2; "
                f"A and B at most {own_max / 100:.1f} m/s^2",
                sk.names[m],
            )
        )
    return sorted(out, key=lambda x: KINDS.index(x.kind))
