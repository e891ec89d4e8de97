"""Ground contacts per joint per frame, and the support-point states they make (thesis 5.2).

A joint is in contact while it is low and still: it enters contact when its height above
its ground level is under `height_on` and its speed under `speed_on`, and leaves when either
goes over `height_off` / `speed_off` (hysteresis: no flicker at the thresholds). Speed at a
frame is the smaller of the speeds arriving and leaving, so the frame a foot lands on and
the frame it lifts from both count as planted. Thresholds are in real centimetres.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from . import fk
from .clip import Clip

HEIGHT_ON, HEIGHT_OFF = 4.0, 7.0  # cm above the joint's own ground level
SPEED_ON, SPEED_OFF = 20.0, 35.0  # cm/s
HAND_CLEARANCE = 8.0  # cm above the floor for hands, knees and hips

PARTS = ("foot", "toe", "hand", "knee", "hip")
_LEFT = re.compile(r"(^|[^a-z])(l|left)([^a-z]|$)|^l(?=[A-Z])|left", re.I)
_RIGHT = re.compile(r"(^|[^a-z])(r|right)([^a-z]|$)|^r(?=[A-Z])|right", re.I)
_FINGER = re.compile(r"index|thumb|finger|pinky|ring|middle|mid|carpal|_end$", re.I)
_KEYS = {
    "foot": re.compile(r"foot|ankle|fu_|fuss", re.I),
    "toe": re.compile(r"toe|zeh", re.I),
    "hand": re.compile(r"hand|wrist", re.I),
    "knee": re.compile(r"knee|shin|calf|lowleg|unterschenkel|^(l|r|left|right)_?leg$|[a-z]_leg$", re.I),
}


def _side(name: str) -> str | None:
    n = re.sub(r"^(mixamorig:|cc_base_|bip0?1 ?)", "", name, flags=re.I)
    if _LEFT.search(n) and not _RIGHT.search(n):
        return "L"
    if _RIGHT.search(n) and not _LEFT.search(n):
        return "R"
    return None


@dataclass
class Limbs:
    """Joint indices of the body parts that can carry the body, per side ('L', 'R')."""

    foot: dict = field(default_factory=dict)
    toe: dict = field(default_factory=dict)
    hand: dict = field(default_factory=dict)
    knee: dict = field(default_factory=dict)
    hip: int | None = None

    def joints(self, parts=PARTS) -> list[tuple[str, str, int]]:
        """(part, side, joint) for the parts found, feet and toes first."""
        out = []
        for part in parts:
            if part == "hip":
                if self.hip is not None:
                    out.append(("hip", "", self.hip))
                continue
            for side in ("L", "R"):
                j = getattr(self, part).get(side)
                if j is not None:
                    out.append((part, side, j))
        return out


def find_limbs(skeleton, rest: np.ndarray | None = None) -> Limbs:
    """Feet, toes, hands, knees and hips from joint names (CMU, Biped, Mixamo, iClone,
    SecondLife, LAFAN styles), with a geometric fallback for feet and toes."""
    names = skeleton.names
    ends = set(int(e) for e in skeleton.end_sites)
    limbs = Limbs()
    for j, n in enumerate(names):
        if j in ends:
            continue
        side = _side(n)
        if side is None:
            continue
        for part in ("toe", "foot", "hand", "knee"):
            if not _KEYS[part].search(n):
                continue
            if part == "hand" and _FINGER.search(n):
                break
            if part == "foot" and re.search(r"schritte|step", n, re.I):
                break
            slot = getattr(limbs, part)
            if part == "toe" and side in slot and "base" not in n.lower() and "toebase" in names[slot[side]].lower():
                break  # keep ToeBase over the individual toes
            if side not in slot or (part == "toe" and "base" in n.lower()):
                slot[side] = j
            break
    # a foot's toe must hang below it; a hand found by 'wrist' yields to one found by 'hand'
    for side, t in list(limbs.toe.items()):
        f = limbs.foot.get(side)
        if f is not None and f not in skeleton.chain(t):
            del limbs.toe[side]
    roots = skeleton.roots
    limbs.hip = next(
        (j for j, n in enumerate(names) if re.search(r"^(hips?|pelvis|.*becken|.*_hip)$", n, re.I)),
        roots[0] if roots else None,
    )
    if len(limbs.foot) < 2:
        _geometric_feet(skeleton, limbs, fk.rest_positions(skeleton) if rest is None else rest)
    return limbs


def _geometric_feet(skeleton, limbs: Limbs, rest: np.ndarray) -> None:
    """No names to go by: per side of the root, the lowest joint with children is the foot
    and its lowest child the toe."""
    root = rest[skeleton.roots[0]] if skeleton.roots else rest.mean(axis=0)
    has_child = np.zeros(skeleton.n_joints, bool)
    has_child[skeleton.parents[skeleton.parents >= 0]] = True
    lo = rest[:, 1].min()
    height = max(rest[:, 1].max() - lo, 1e-9)
    for side, sign in (("L", 1.0), ("R", -1.0)):
        cand = [
            j
            for j in range(skeleton.n_joints)
            if has_child[j]
            and skeleton.parents[j] >= 0
            and sign * (rest[j, 0] - root[0]) > 0.02 * height
            and rest[j, 1] - lo < 0.2 * height
        ]
        if not cand or side in limbs.foot:
            continue
        foot = min(cand, key=lambda j: (rest[j, 1], -j))
        limbs.foot[side] = foot
        kids = skeleton.children(foot)
        if kids:
            limbs.toe.setdefault(side, min(kids, key=lambda j: rest[j, 1]))


@dataclass
class Contacts:
    """Which joints touch the ground at which frames."""

    joints: np.ndarray  # (K,) joint indices
    parts: list[str]  # (K,) 'foot', 'toe', 'hand', 'knee' or 'hip'
    sides: list[str]  # (K,) 'L', 'R' or ''
    mask: np.ndarray  # (F, K) bool
    ground: np.ndarray  # (K,) each joint's ground level (file units): its height when down
    floor: float  # the floor (file units)

    def intervals(self, k: int) -> list[tuple[int, int]]:
        """[start, stop) frame runs in which contact joint k is down."""
        m = np.r_[False, self.mask[:, k], False].astype(np.int8)
        d = np.diff(m)
        return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))

    def of_parts(self, parts) -> np.ndarray:
        return np.array([k for k, p in enumerate(self.parts) if p in parts], int)


def speeds(pos: np.ndarray, fps: float) -> np.ndarray:
    """(F, K) speed of each point: the smaller of arriving and leaving (file units per s)."""
    if len(pos) < 2:
        return np.zeros(pos.shape[:-1])
    step = np.linalg.norm(np.diff(pos, axis=0), axis=-1) * fps
    back = np.r_[step[:1], step]
    fwd = np.r_[step, step[-1:]]
    return np.minimum(back, fwd)


def hysteresis(on: np.ndarray, off: np.ndarray) -> np.ndarray:
    """State per frame (along axis 0): set where `on`, cleared where `off`, else kept; starts
    cleared. Vectorised: each frame takes the state of the last frame that decided."""
    F = on.shape[0]
    decided = on | off
    idx = np.where(decided, np.arange(F)[:, None], -1)
    last = np.maximum.accumulate(idx, axis=0)
    state = np.take_along_axis(on, np.maximum(last, 0), axis=0)
    return state & (last >= 0)


def detect(
    clip: Clip,
    parts=("foot", "toe"),
    positions: np.ndarray | None = None,
    limbs: Limbs | None = None,
    height_on=HEIGHT_ON,
    height_off=HEIGHT_OFF,
    speed_on=SPEED_ON,
    speed_off=SPEED_OFF,
    ground_levels: dict | None = None,
) -> Contacts:
    """Contacts of the joints of `parts` over the clip. `ground_levels` maps joints to their
    ground level (file units) where the clip is too short to tell it (a few frames of context)."""
    limbs = limbs or find_limbs(clip.skeleton)
    found = limbs.joints(parts)
    pos = fk.positions(clip) if positions is None else positions
    cm = clip.cm_per_unit
    joints = np.array([j for _, _, j in found], int)
    if not len(joints):
        return Contacts(joints, [], [], np.zeros((clip.n_frames, 0), bool), np.zeros(0), 0.0)
    y = pos[:, joints, 1]
    feet = [k for k, (p, _, _) in enumerate(found) if p in ("foot", "toe")]
    low = np.percentile(y, 5, axis=0)  # each joint's height when down
    floor = float(low[feet].min()) if feet else float(np.percentile(pos[..., 1].min(axis=1), 2))
    ground = np.array(
        [low[k] if p in ("foot", "toe") else floor + HAND_CLEARANCE / cm for k, (p, _, _) in enumerate(found)]
    )
    # a foot whose 'down' height is far above the floor is never really down: floor it
    ground = np.minimum(ground, floor + 15.0 / cm)
    if ground_levels is not None:
        ground = np.array([ground_levels.get(int(j), g) for j, g in zip(joints, ground)])
        floor = min(ground_levels.values(), default=floor)
    h = (y - ground) * cm
    v = speeds(pos[:, joints], clip.fps) * cm
    mask = hysteresis((h < height_on) & (v < speed_on), (h > height_off) | (v > speed_off))
    return Contacts(joints, [p for p, _, _ in found], [s for _, s, _ in found], mask, ground, floor)


# --- support-point states (thesis 5.2) --------------------------------------------------------

_PART_NAMES = {"foot": "foot", "toe": "foot", "hand": "hand", "knee": "knee", "hip": "hips"}


def support_states(contacts: Contacts) -> list[str]:
    """Per frame, which parts carry the body: 'both feet', 'left foot', 'left foot + right
    hand', 'hips + both feet', 'none' (in the air) ..."""
    groups: dict[tuple[str, str], list[int]] = {}
    for k, (p, s) in enumerate(zip(contacts.parts, contacts.sides)):
        groups.setdefault((_PART_NAMES[p], s), []).append(k)
    keys = list(groups)
    down = (
        np.stack([contacts.mask[:, groups[g]].any(axis=1) for g in keys], axis=1)
        if keys
        else np.zeros((contacts.mask.shape[0], 0), bool)
    )
    codes = (
        down.astype(np.int64) @ (1 << np.arange(len(keys), dtype=np.int64))
        if keys
        else np.zeros(contacts.mask.shape[0], np.int64)
    )
    names = {}
    for code in np.unique(codes):  # one label per distinct combination, not per frame
        on = [keys[i] for i in range(len(keys)) if code >> i & 1]
        parts = []
        for part in ("hips", "foot", "knee", "hand"):
            sides = [s for p, s in on if p == part]
            if not sides:
                continue
            if part == "hips":
                parts.append("hips")
            elif len(sides) == 2:
                parts.append("both feet" if part == "foot" else f"both {part}s")
            else:
                parts.append(f"{'left' if sides[0] == 'L' else 'right'} {part}")
        names[int(code)] = " + ".join(parts) if parts else "none"
    return [names[int(c)] for c in codes]


def segments(labels: list[str]) -> list[tuple[str, int, int]]:
    """(state, start, stop) runs of the per-frame support states."""
    out = []
    start = 0
    for f in range(1, len(labels) + 1):
        if f == len(labels) or labels[f] != labels[start]:
            out.append((labels[start], start, f))
            start = f
    return out
