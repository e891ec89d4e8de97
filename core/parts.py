"""Body-part maps: which joint of a rig is which humanoid bone, named as VRM names them.

find(skeleton) reads the names first: the families real captures come in (CMU, its ASF
names, LAFAN1, Mixamo with or without `mixamorig:`, Reallusion's `CC_Base_`, Bandai
Namco's `_L`/`_R`, 3ds Max Biped, also in German, DAZ/Poser's `lThigh`, Blender Rigify's
`DEF-thigh.L`, Rokoko, Axis Neuron), their sides (`Left`, `L_`, `_l`, `.L`, `l`, ` L `) and
spellings. Then the structure places what names leave open and checks what they said:

- the hips are an ancestor of both legs and of the head; the spine chain is the path from
  the hips to the neck, the legs and arms are the paths from it to the feet and hands, and
  on each path the bones come in their order (a rig's `LeftShoulder` is its upper arm when
  a `LeftCollar` comes before it, its clavicle otherwise);
- the feet stand below the hips, the two legs and the two arms are about as long as each
  other (within MIRROR_RATIO) and lie on either side of the body.

Names that say nothing (`joint1`) are read from the rest pose alone: the lowest ends are
feet, the farthest ones sideways hands, the highest the head. What neither decides raises
PartsError naming the joints in doubt. A user's map (`--map FILE`: rig joint -> bone, JSON
or TOML) overrides both.

Fingers are not mapped: a retarget keeps a target's fingers at rest unless the two rigs
share them by name.
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import fk
from .skeleton import Skeleton

SIDES = ("left", "right")
LEG = ("UpperLeg", "LowerLeg", "Foot", "Toes")
ARM = ("Shoulder", "UpperArm", "LowerArm", "Hand")
CENTRE = ("hips", "spine", "chest", "upperChest", "neck", "head")
BONES = CENTRE + tuple(s + b for s in SIDES for b in LEG + ARM)
REQUIRED = ("hips", "spine", "head") + tuple(
    s + b for s in SIDES for b in ("UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot")
)  # the 15 bones VRM 1.0 requires
MIRROR_RATIO = 1.25  # the longer of two sides' legs (or arms) at most this much the longer

_PREFIX = re.compile(r"^(?:[\w-]*:|cc_base_|bip0?0?1[ _]?|def-|org-|mch-)", re.I)
_HELPER = re.compile(r"twist|share|roll|helper|adjust|nub$|_end$|end$|correct|bend|null|ik|pole|target", re.I)
_FINGER = re.compile(r"index|thumb|finger|pinky|little|ring|middle|mid\d|carpal|metacarpal|digit", re.I)
# what stays of a name without its prefix, side and digits -> bones it may be, best first
_WORDS: list[tuple[re.Pattern, tuple[str, ...]]] = [
    (re.compile(r"^(hips?|pelvis|becken)$"), ("hips",)),
    (re.compile(r"^(spine|lowerback|back|abdomen|abdomenlower|waist|torso|wirbels_?ule|wirbelsaule)$"), ("spine",)),
    (re.compile(r"^(chest|upperback|thorax|abdomenupper|chestlower)$"), ("chest",)),
    (re.compile(r"^(upperchest|chestupper)$"), ("upperChest",)),
    (re.compile(r"^(neck|lowerneck|upperneck|hals)$"), ("neck",)),
    (re.compile(r"^(head|kopf)$"), ("head",)),
    (re.compile(r"^(toes?|toebase|ball|zeh|zehen|toe0)$"), ("Toes",)),
    (re.compile(r"^(foot|ankle|fu_?|fuss|fuß)$"), ("Foot",)),
    (re.compile(r"^(leg|lowleg|lowerleg|shin|calf|knee|tibia|crus|unterschenkel)$"), ("LowerLeg",)),
    (re.compile(r"^(upleg|upperleg|thigh|femur|hip|oberschenkel)$"), ("UpperLeg",)),
    (re.compile(r"^(hand|wrist)$"), ("Hand",)),
    (re.compile(r"^(forearm|lowarm|lowerarm|elbow|radius|ulna|unterarm)$"), ("LowerArm",)),
    (re.compile(r"^(arm|uparm|upperarm|humerus|shldr|oberarm)$"), ("UpperArm",)),
    (re.compile(r"^(shoulder)$"), ("Shoulder", "UpperArm")),
    (re.compile(r"^(clavicle|collar|schl_?sselbein|schulter)$"), ("Shoulder",)),
]
_RIGIFY_SPINE = re.compile(r"^DEF-spine(?:\.00([0-6]))?$")
_RIGIFY_BONES = ("hips", "spine", "chest", "upperChest", "neck", "neck", "head")
_LIMB_WORDS = (
    "humerus|radius|wrist|hand|clavicle|collar|femur|tibia|foot|toes?|fingers|thumb|thigh|shin|shldr"
    "|forearm|buttock|hip|upleg|leg|arm|shoulder|knee|ankle|elbow|uparm"
)


class PartsError(ValueError):
    """The names and the structure of a rig do not decide its map: says which joints."""


@dataclass
class Parts:
    """bone (VRM name) -> joint index, and how each was found ('name', 'structure', 'map')."""

    skeleton: Skeleton
    joints: dict[str, int]
    how: dict[str, str] = field(default_factory=dict)

    def get(self, bone: str) -> int | None:
        return self.joints.get(bone)

    def name(self, bone: str) -> str | None:
        j = self.joints.get(bone)
        return None if j is None else self.skeleton.names[j]

    @property
    def bone_of(self) -> dict[int, str]:
        return {j: b for b, j in self.joints.items()}

    def table(self) -> list[tuple[str, str, str]]:
        """(bone, joint name, how) in BONES order, for `seam info --parts`."""
        return [(b, self.skeleton.names[self.joints[b]], self.how.get(b, "")) for b in BONES if b in self.joints]

    def leg_length(self, rest: np.ndarray | None = None) -> float:
        """Mean over the sides of thigh -> knee -> ankle at rest, in the rig's units."""
        p = fk.rest_positions(self.skeleton) if rest is None else rest
        out = []
        for s in SIDES:
            a, b, c = (self.joints[s + k] for k in ("UpperLeg", "LowerLeg", "Foot"))
            out.append(np.linalg.norm(p[b] - p[a]) + np.linalg.norm(p[c] - p[b]))
        return float(np.mean(out))


def split_name(name: str) -> tuple[str | None, str]:
    """(side 'left'/'right'/None, the rest lowercased without prefix, side, digits or
    separators): 'mixamorig:LeftUpLeg' -> ('left', 'upleg'), 'Bip01 L Fu_' -> ('left',
    'fu_'), 'thigh.L.001' -> ('left', 'thigh'), 'lhumerus' -> ('left', 'humerus')."""
    n = _PREFIX.sub("", name.strip())
    side = None
    for pat, s in (
        (r"(?i)left", "left"),
        (r"(?i)right", "right"),
        (r"(?:^|[ _.\-])([LlRr])(?=$|[ _.\-\d])", None),  # L_, _L, .L, -l, ' L '
        (r"^([LR])(?=[A-Z])", None),  # LHipJoint, RThumb
        (r"^([lr])(?=[A-Z])", None),  # lThigh, rCollar
        (rf"^([lr])(?=(?:{_LIMB_WORDS})\d*$)", None),  # lhumerus, rfoot (ASF)
    ):
        m = re.search(pat, n)
        if m:
            side = s or ("left" if m.group(m.lastindex or 0).lower() == "l" else "right")
            n = n[: m.start(m.lastindex or 0)] + n[m.end(m.lastindex or 0) :]
            break
    n = re.sub(r"\.\d+$", "", n)
    return side, re.sub(r"[\s.\-]|(?<!fu)_|\d+", "", n).lower().strip("_")


def _name_bones(name: str) -> tuple[str | None, tuple[str, ...]]:
    if _HELPER.search(name) or _FINGER.search(_PREFIX.sub("", name)):
        return None, ()
    m = _RIGIFY_SPINE.match(name)
    if m:  # Rigify's spine bones are numbered from the hips to the head
        return None, (_RIGIFY_BONES[int(m.group(1) or 0)],)
    side, word = split_name(name)
    for pat, bones in _WORDS:
        if pat.match(word) and bones[0][0].isupper() == (side is not None):
            return side, bones
    return side, ()


def load_map(path) -> dict[str, str]:
    """A user's map: {rig joint: bone} from a .json or .toml file (a [parts] table or the
    top level). Raises PartsError naming the file for anything else."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
        data = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise PartsError(f"{path}: cannot read the map: {e}") from None
    if isinstance(data, dict) and isinstance(data.get("parts"), dict):
        data = data["parts"]
    if not isinstance(data, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
        raise PartsError(f"{path}: a map is a table of rig joint = bone name (strings)")
    bad = sorted(v for v in data.values() if v not in BONES)
    if bad:
        raise PartsError(f"{path}: unknown bone {bad[0]!r}; the bones are {', '.join(BONES)}")
    return dict(data)


def of_clip(clip, override: dict[str, str] | None = None) -> Parts:
    """find() for a clip's skeleton, checked on the clip's most upright frame (the one
    whose joints span the most height): many rigs' rest poses are not standing (LAFAN1's
    lies along x), so 'the feet below the hips' is read from the motion."""
    pos = fk.positions(clip)
    f = int(np.argmax(np.ptp(pos[..., 1], axis=1))) if clip.n_frames else 0
    return find(clip.skeleton, override, pose=pos[f] if clip.n_frames else None)


def find(skeleton: Skeleton, override: dict[str, str] | None = None, pose: np.ndarray | None = None) -> Parts:
    """The rig's body-part map (see the module's note). `override`: {rig joint: bone},
    taken as given; the rest is found around it. `pose`: world positions (J, 3) of a
    standing frame for the checks (default: the rest pose)."""
    sk = skeleton
    names = sk.names
    rest = fk.rest_positions(sk) if pose is None else np.asarray(pose, float)
    fixed: dict[str, int] = {}
    for joint, bone in (override or {}).items():
        if joint not in names:
            raise PartsError(f"the map names joint {joint!r}, which the rig does not have")
        fixed[bone] = names.index(joint)
    ends = set(int(e) for e in sk.end_sites)
    cands: dict[str, list[int]] = {}
    for j, n in enumerate(names):
        if j in ends:
            continue
        side, bones = _name_bones(n)
        for k, b in enumerate(bones):
            key = (side or "") + b
            cands.setdefault(key, []).append(j)
            if k:
                cands.setdefault("~" + key, []).append(j)  # a second reading
    how: dict[str, str] = {b: "map" for b in fixed}
    depth = sk.depth

    def shallowest(key: str) -> int | None:
        c = cands.get(key, [])
        return min(c, key=lambda j: (depth[j], j)) if c else None

    ends_of: dict[str, int | None] = {}
    for key in ("head",) + tuple(s + e for s in SIDES for e in ("Foot", "Hand")):
        ends_of[key] = fixed.get(key, shallowest(key))
        if ends_of[key] is not None and key not in how:
            how[key] = "name"
    if any(v is None for v in ends_of.values()):
        _structural_ends(sk, rest, ends_of, how)
        # an end the rest pose gave whose name says it is another bone: the rig has none
        named_as = {k: b for b, ks in cands.items() if not b.startswith("~") for k in ks}
        for key, tip in ends_of.items():
            other = named_as.get(tip) if how.get(key) == "structure" and tip is not None else None
            if tip is not None and other is not None and other != key:
                raise PartsError(
                    f"no joint for {key}: the limb ends at {names[tip]}, which is named as the {other}; "
                    "give the map with --map"
                )
    head = ends_of["head"]
    assert head is not None
    up_to_head = set(sk.chain(head))
    joints: dict[str, int] = {k: v for k, v in ends_of.items() if v is not None}

    # the hips: a named hips over both legs and the head, else where the legs and the head part
    legs_top = [sk.chain(joints[s + "Foot"]) for s in SIDES]
    common = [j for j in legs_top[0] if j in legs_top[1] and j in up_to_head]
    if not common:
        feet = f"{names[joints['leftFoot']]}, {names[joints['rightFoot']]}"
        raise PartsError(f"the feet {feet} and the head {names[head]} share no ancestor")
    hips = fixed.get("hips")
    if hips is None:
        named = [j for j in cands.get("hips", []) if j in common]
        hips = max(named, key=lambda j: depth[j]) if named else common[-1]
        how["hips"] = "name" if named else "structure"
    joints["hips"] = hips

    # the spine chain and the neck, on the path from the hips to the head
    path = sk.chain(head, hips)[1:-1]
    arm_tops = [_below(sk.chain(joints[s + "Hand"]), up_to_head) for s in SIDES]
    junction = max((sk.chain(joints[s + "Hand"]).index(a[0]) - 1 for s, a in zip(SIDES, arm_tops) if a), default=-1)
    neck = fixed.get("neck")
    if neck is None and path:
        named = [j for j in path if j in cands.get("neck", [])]
        if named:
            neck, how["neck"] = named[0], "name"
        else:
            junction_joint = sk.chain(joints["leftHand"])[junction] if junction >= 0 else None
            after = path[path.index(junction_joint) + 1 :] if junction_joint in path else []
            if after:
                neck, how["neck"] = after[0], "structure"
    if neck is not None:
        joints["neck"] = neck
    spine = path[: path.index(neck)] if neck in path else [j for j in path if j != neck]
    for bone, at in (("spine", 0), ("chest", 1), ("upperChest", len(spine) - 1)):
        if bone in fixed:
            joints[bone] = fixed[bone]
        elif at < len(spine) and (bone != "upperChest" or len(spine) >= 3):
            joints[bone] = spine[at]
            how[bone] = "name" if spine[at] in cands.get(bone, []) else "structure"

    # the limbs: the bones in their order on the path to each foot and hand
    for s in SIDES:
        for end, chain_bones in (("Foot", LEG[:2]), ("Hand", ARM[:3])):
            q = _below(sk.chain(joints[s + end]), up_to_head)[:-1]
            q = [j for j in q if j != hips and depth[j] > depth[hips]]
            _assign(s, chain_bones, q, cands, fixed, joints, how, names)
        toe = fixed.get(s + "Toes")
        if toe is None:
            toe = _toe(sk, joints[s + "Foot"], cands.get(s + "Toes", []), ends)
            if toe is not None:
                how[s + "Toes"] = "name" if toe in cands.get(s + "Toes", []) else "structure"
        if toe is not None:
            joints[s + "Toes"] = toe
    for b, j in fixed.items():
        joints[b] = j
    found = [b for b in BONES if b in joints]
    parts = Parts(sk, {b: joints[b] for b in found}, {b: how.get(b, "structure") for b in found})
    _check(parts, rest)
    return parts


def _below(chain: list[int], spine_and_head: set[int]) -> list[int]:
    """The part of a root-to-limb chain that is not on the way to the head."""
    return [j for j in chain if j not in spine_and_head]


def _assign(side, bones, q, cands, fixed, joints, how, names) -> None:
    """Bones (in order, top first) onto the path q (top first, without the end joint):
    by name from the last bone up, each above the one below it; the rest by position,
    each the parent of the bone below it."""
    key = [side + b for b in bones]
    at = len(q)  # bones below must sit above this index
    picked: dict[str, int] = {}
    for k in reversed(key):
        if k in fixed and fixed[k] in q:
            at = q.index(fixed[k])
            picked[k] = fixed[k]
            continue
        pool = [i for i in range(at) if q[i] in cands.get(k, [])]
        second = [i for i in range(at) if q[i] in cands.get("~" + k, [])]
        # a first reading wins; a second one ('shoulder' as the upper arm) only when a
        # first reading of the bone above sits above it
        i = pool[-1] if pool else None
        # one bone in segments (Rigify's thigh.L, thigh.L.001) is taken at its top
        while i and i - 1 in pool and split_name(names[q[i - 1]]) == split_name(names[q[i]]):
            i -= 1
        if i is None and second:
            above = key[key.index(k) - 1] if key.index(k) > 0 else None
            if above and any(q[x] in cands.get(above, []) for x in range(second[-1])):
                i = second[-1]
        if i is None:
            if at == 0:
                continue
            i = at - 1
            how[k] = "structure"
        else:
            how[k] = "name"
        picked[k] = q[i]
        at = i
    joints.update(picked)


def _toe(sk: Skeleton, foot: int, named: list[int], ends: set[int]) -> int | None:
    below = [j for j in named if foot in sk.chain(j) and j != foot]
    if below:
        return min(below, key=lambda j: sk.depth[j])
    kids = [c for c in sk.children(foot) if c not in ends and not _HELPER.search(sk.names[c])]
    return kids[0] if len(kids) == 1 else None


def _structural_ends(sk: Skeleton, rest: np.ndarray, ends_of: dict, how: dict) -> None:
    """Head, feet and hands from the rest pose where names did not give them: the tips of
    the longest branches; the lowest two are the feet, the highest the head, the farthest
    sideways of the rest on either side the hands' fingertips (the hand is where the tips
    near it part). Left is +X for a rig facing +Z (the toes, when there are any, say where
    it faces)."""
    tips = [j for j in range(sk.n_joints) if not sk.children(j)]
    if len(tips) < 5:
        raise PartsError(
            "not a humanoid: fewer than five limb ends ("
            + ", ".join(sk.names[j] for j in tips)
            + "), and the names give no head, hands and feet"
        )
    # the joint a tip's limb ends at: its parent when the tip is an End Site
    end_sites = set(int(e) for e in sk.end_sites)
    limb = {t: (int(sk.parents[t]) if t in end_sites and sk.parents[t] >= 0 else t) for t in tips}
    centre = rest[sk.roots[0]]
    low = sorted(tips, key=lambda t: rest[t, 1])[:2]
    high = max(tips, key=lambda t: rest[t, 1])
    others = [t for t in tips if t not in low and t != high]
    # one tip each side: the two farthest overall may be two fingers of one hand
    side_x = [max(others, key=lambda t: rest[t, 0]), min(others, key=lambda t: rest[t, 0])] if others else []
    doubt = []
    for pair, end in ((low, "Foot"), (side_x, "Hand")):
        if len(pair) < 2 or np.sign(rest[pair[0], 0] - centre[0]) == np.sign(rest[pair[1], 0] - centre[0]):
            doubt += [sk.names[t] for t in pair]
            continue
        left, right = sorted(pair, key=lambda t: -(rest[t, 0] - centre[0]))
        for s, t in (("left", left), ("right", right)):
            key = s + end
            if ends_of.get(key) is None:
                ends_of[key] = (
                    _hand_of(sk, rest, t, tips, limb, centre) if end == "Hand" else _foot_of(rest, sk, limb[t])
                )
                how[key] = "structure"
    if ends_of.get("head") is None:
        ends_of["head"] = limb[high]
        how["head"] = "structure"
    if doubt or any(v is None for v in ends_of.values()):
        missing = [k for k, v in ends_of.items() if v is None]
        which = ", ".join(missing or ["the sides"])
        raise PartsError(
            f"the names and the rest pose do not decide {which}"
            + (f" (joints in doubt: {', '.join(doubt)})" if doubt else "")
        )


def _foot_of(rest: np.ndarray, sk: Skeleton, limb: int) -> int:
    """The joint a leg ends at is the foot, or its toe when the bone to it runs along the
    ground rather than down the leg: then the foot is the joint above it."""
    parent = int(sk.parents[limb])
    if parent < 0:
        return limb
    d = rest[limb] - rest[parent]
    return parent if abs(d[1]) < np.hypot(d[0], d[2]) else limb


def _hand_of(sk: Skeleton, rest: np.ndarray, tip: int, tips: list[int], limb: dict, centre: np.ndarray) -> int:
    """The hand of the fingertip `tip`: where the tips near it (within a quarter of its
    distance to the root: the other fingers, not a twist bone up the arm) part."""
    reach = 0.25 * float(np.linalg.norm(rest[tip] - centre))
    near = [sk.chain(t) for t in tips if np.linalg.norm(rest[t] - rest[tip]) <= reach]
    common = [j for j in near[0] if all(j in c for c in near[1:])]
    return limb.get(common[-1], common[-1])


def _check(parts: Parts, rest: np.ndarray) -> None:
    """The structure's word on what the names said."""
    sk, j = parts.skeleton, parts.joints
    names = sk.names
    missing = [b for b in REQUIRED if b not in j]
    if missing:
        raise PartsError("no joint for " + ", ".join(missing) + ": give them with --map")
    hips_y = rest[j["hips"], 1]
    for s in SIDES:
        if rest[j[s + "Foot"], 1] >= hips_y:
            foot, hips = names[j[s + "Foot"]], names[j["hips"]]
            raise PartsError(f"{foot} is not below the hips {hips}: in doubt as the {s} foot")
    for chain in (("UpperLeg", "LowerLeg", "Foot"), ("UpperArm", "LowerArm", "Hand")):
        lengths = []
        for s in SIDES:
            pts = rest[[j[s + c] for c in chain]]
            lengths.append(float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()))
        lo, hi = sorted(lengths)
        if hi > MIRROR_RATIO * lo + 1e-9 * max(hi, 1.0):
            raise PartsError(
                f"the two {'legs' if chain[0] == 'UpperLeg' else 'arms'} differ: "
                f"{names[j['left' + chain[0]]]}..{names[j['left' + chain[2]]]} {lengths[0]:.3g} against "
                f"{names[j['right' + chain[0]]]}..{names[j['right' + chain[2]]]} {lengths[1]:.3g} units"
            )
    lateral = rest[j["leftUpperLeg"]] - rest[j["rightUpperLeg"]]
    arms = rest[j["leftUpperArm"]] - rest[j["rightUpperArm"]]
    if np.dot(lateral[[0, 2]], arms[[0, 2]]) < 0:
        leg, arm = names[j["leftUpperLeg"]], names[j["leftUpperArm"]]
        raise PartsError(f"the left leg and the left arm lie on opposite sides: {leg}, {arm} in doubt")
    for s in SIDES:
        toe = j.get(s + "Toes")
        if toe is not None and j[s + "Foot"] not in sk.chain(toe):
            raise PartsError(f"{names[toe]} is not below the {s} foot {names[j[s + 'Foot']]}")


def forward(parts: Parts, rest: np.ndarray | None = None) -> np.ndarray:
    """The way the rig faces at rest (unit, horizontal): up x (left - right)."""
    p = fk.rest_positions(parts.skeleton) if rest is None else rest
    lat = p[parts.joints["leftUpperLeg"]] - p[parts.joints["rightUpperLeg"]]
    f = np.cross(lat, [0.0, 1.0, 0.0])
    f[1] = 0.0
    n = np.linalg.norm(f)
    return f / n if n > 0 else np.array([0.0, 0.0, 1.0])


_FAMILIES: list[tuple[str, re.Pattern]] = [
    ("Mixamo", re.compile(r"^mixamorig\d*:", re.I)),
    ("Reallusion CC", re.compile(r"^CC_Base_")),
    ("Bandai Namco", re.compile(r"^joint_Root$")),
    ("3ds Max Biped", re.compile(r"^Bip0?0?1( |$)")),
    ("Blender Rigify", re.compile(r"^DEF-")),
    ("Axis Neuron", re.compile(r"InHand")),
    ("CMU", re.compile(r"^LHipJoint$")),
    ("CMU (ASF names)", re.compile(r"^lhumerus$")),
    ("DAZ / Poser", re.compile(r"^[lr]Shldr$")),
    ("Rokoko", re.compile(r"^LeftShin$")),
]


def family(skeleton: Skeleton) -> str:
    """The rig family a skeleton's names say (for the bin), or 'humanoid' / 'other'."""
    names = skeleton.names
    for fam, pat in _FAMILIES:
        if any(pat.search(n) for n in names):
            return fam
    s = set(names)
    if {"LeftToe", "Spine2", "LeftUpLeg"} <= s and "LeftToeBase" not in s:
        return "LAFAN1"
    if {"LeftUpLeg", "LeftForeArm"} <= s:
        return "Mixamo names"
    try:
        find(skeleton)
    except PartsError:
        return "other"
    return "humanoid"
