"""Hand-written humanoid rigs for the body-part map tests: the families of the wild, named
as their tools name them, standing in a T-pose (cm, Y up, facing +Z, left = +X).

A rig is written as roles -> joint names ('{s}' where the side goes); `humanoid()` places
every role where a body has it and returns the Skeleton, `expected()` the VRM map it
should get. The map's oracle is the role a joint was written for, not core.parts."""

from __future__ import annotations

import numpy as np

from core.skeleton import Skeleton

POS = ("Xposition", "Yposition", "Zposition")
ROT = ("Zrotation", "Xrotation", "Yrotation")

# where each role stands, left side (the right one mirrored in x), cm
PLACE = {
    "root": (0.0, 95.0, 0.0),
    "hips": (0.0, 95.0, 0.0),
    "neck": (0.0, 150.0, 0.0),
    "head": (0.0, 160.0, 0.0),
    "head_end": (0.0, 178.0, 0.0),
    "shoulder": (4.0, 145.0, 0.0),
    "upperArm": (17.0, 145.0, 0.0),
    "lowerArm": (45.0, 145.0, 0.0),
    "hand": (71.0, 145.0, 0.0),
    "hand_end": (81.0, 145.0, 0.0),
    "upperLeg": (9.0, 90.0, 0.0),
    "lowerLeg": (9.0, 48.0, 1.0),
    "foot": (9.0, 8.0, -2.0),
    "toes": (9.0, 1.0, 12.0),
    "toes_end": (9.0, 1.0, 18.0),
}
ARM = ("shoulder", "upperArm", "lowerArm", "hand", "hand_end")
LEG = ("upperLeg", "lowerLeg", "foot", "toes", "toes_end")
VRM = {
    "shoulder": "Shoulder",
    "upperArm": "UpperArm",
    "lowerArm": "LowerArm",
    "hand": "Hand",
    "upperLeg": "UpperLeg",
    "lowerLeg": "LowerLeg",
    "foot": "Foot",
    "toes": "Toes",
}


def rig(rows) -> Skeleton:
    """A Skeleton from (name, parent name or None, world position) rows in any order; a
    joint named *_End without children is an End Site."""
    order: list = []
    placed: set[str] = set()
    while len(order) < len(rows):
        for r in rows:
            if r[0] not in placed and (r[1] is None or r[1] in placed):
                order.append(r)
                placed.add(r[0])
    names = [r[0] for r in order]
    parents = [names.index(r[1]) if r[1] else -1 for r in order]
    world = np.array([r[2] for r in order], float)
    offsets = np.array([world[j] - (world[p] if p >= 0 else 0.0) for j, p in enumerate(parents)])
    has_child = set(parents)
    channels = [
        () if n.endswith("_End") and j not in has_child else (POS + ROT if p < 0 else ROT)
        for j, (n, p) in enumerate(zip(names, parents))
    ]
    return Skeleton(names, np.asarray(parents), offsets, channels)


def humanoid(spec: dict, sides=("Left", "Right"), legs_on="hips", arms_on="chest", extra=()) -> Skeleton:
    """The rig of `spec`: 'root' (optional, above the hips), 'hips', 'spine' and 'neck'
    (lists, hips to head), 'head'; per side (a name or a list: one bone in segments) the
    ARM and LEG roles, 'fingers' (chains from the hand). `legs_on`: 'hips' or 'spine' (a
    3ds Max Biped's thighs hang from its first spine bone); `arms_on`: 'chest' (the last
    spine bone) or 'neck' (Biped's clavicles). `extra`: more (name, parent, position) rows."""
    rows: list = []
    if "root" in spec:
        rows.append((spec["root"], None, PLACE["root"]))
    rows.append((spec["hips"], spec.get("root"), PLACE["hips"]))
    parent = spec["hips"]
    n = len(spec["spine"])
    for i, name in enumerate(spec["spine"]):
        rows.append((name, parent, (0.0, 105.0 + (35.0 * i / (n - 1) if n > 1 else 0.0), 0.0)))
        parent = name
    chest = parent
    for i, name in enumerate(spec.get("neck", [])):
        rows.append((name, parent, (0.0, 150.0 + 4.0 * i, 0.0)))
        parent = name
    rows.append((spec["head"], parent, PLACE["head"]))
    rows.append((spec["head"] + "_End", spec["head"], PLACE["head_end"]))
    on = {"hips": spec["hips"], "spine": spec["spine"][0], "chest": chest, "neck": (spec.get("neck") or [chest])[-1]}
    for k, side in enumerate(sides):
        mirror = np.array([1.0 if k == 0 else -1.0, 1.0, 1.0])
        hand = _limb(rows, spec, side, mirror, on[arms_on], ARM)
        for c, chain in enumerate(spec.get("fingers", [])):
            parent = hand
            for i, name in enumerate(chain):
                rows.append((name.format(s=side), parent, tuple(mirror * (74.0 + 3.0 * i, 145.0, 3.0 - 1.5 * c))))
                parent = name.format(s=side)
            rows.append((parent + "_End", parent, tuple(mirror * (74.0 + 3.0 * len(chain), 145.0, 3.0 - 1.5 * c))))
        if not spec.get("fingers"):
            rows.append((hand + "_End", hand, tuple(mirror * PLACE["hand_end"])))
        foot = _limb(rows, spec, side, mirror, on[legs_on], LEG)
        rows.append((foot + "_End", foot, tuple(mirror * PLACE["toes_end" if "toes" in spec else "toes"])))
    rows += list(extra)
    return rig(rows)


def _limb(rows: list, spec: dict, side: str, mirror: np.ndarray, parent: str, roles: tuple[str, ...]) -> str:
    """The rows of one side's arm or leg from `parent` down; the joint it ends at."""
    for role, after in zip(roles, roles[1:]):
        if role not in spec:
            continue
        names = [spec[role]] if isinstance(spec[role], str) else spec[role]
        a, b = np.array(PLACE[role]), np.array(PLACE[after])
        for i, name in enumerate(names):
            rows.append((name.format(s=side), parent, tuple(mirror * (a + (b - a) * i / len(names)))))
            parent = name.format(s=side)
    return parent


def expected(spec: dict, sides=("Left", "Right")) -> dict[str, str]:
    """The VRM map of the rig of `spec`: bone -> joint name. The spine, chest and upper
    chest are the spine bones in their order (the upper chest the last of three or more),
    the neck the first neck bone, a bone in segments its first segment."""
    spine = spec["spine"]
    out = {"hips": spec["hips"], "spine": spine[0], "head": spec["head"]}
    if len(spine) >= 2:
        out["chest"] = spine[1]
    if len(spine) >= 3:
        out["upperChest"] = spine[-1]
    if spec.get("neck"):
        out["neck"] = spec["neck"][0]
    for bone_side, side in zip(("left", "right"), sides):
        for role, bone in VRM.items():
            if role in spec:
                first = spec[role] if isinstance(spec[role], str) else spec[role][0]
                out[bone_side + bone] = first.format(s=side)
    return out


def renamed(sk: Skeleton, names: list[str]) -> Skeleton:
    return Skeleton(names, sk.parents, sk.offsets, sk.channels)


def scaled(sk: Skeleton, joints: list[str], factor: float) -> Skeleton:
    """The rig with the bones to `joints` `factor` times as long."""
    offsets = sk.offsets.copy()
    for name in joints:
        offsets[sk.names.index(name)] *= factor
    return Skeleton(list(sk.names), sk.parents, offsets, sk.channels)


# --- the families ------------------------------------------------------------------------

MIXAMO = {
    "hips": "mixamorig:Hips",
    "spine": ["mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Spine2"],
    "neck": ["mixamorig:Neck"],
    "head": "mixamorig:Head",
    "shoulder": "mixamorig:{s}Shoulder",
    "upperArm": "mixamorig:{s}Arm",
    "lowerArm": "mixamorig:{s}ForeArm",
    "hand": "mixamorig:{s}Hand",
    "fingers": [[f"mixamorig:{{s}}Hand{f}{i}" for i in range(1, 4)] for f in ("Thumb", "Index", "Middle")],
    "upperLeg": "mixamorig:{s}UpLeg",
    "lowerLeg": "mixamorig:{s}Leg",
    "foot": "mixamorig:{s}Foot",
    "toes": "mixamorig:{s}ToeBase",
}

# Blender Rigify's deform bones: the spine numbered hips to head, limbs in two segments
RIGIFY = {
    "hips": "DEF-spine",
    "spine": ["DEF-spine.001", "DEF-spine.002", "DEF-spine.003"],
    "neck": ["DEF-spine.004", "DEF-spine.005"],
    "head": "DEF-spine.006",
    "shoulder": "DEF-shoulder{s}",
    "upperArm": ["DEF-upper_arm{s}", "DEF-upper_arm{s}.001"],
    "lowerArm": ["DEF-forearm{s}", "DEF-forearm{s}.001"],
    "hand": "DEF-hand{s}",
    "fingers": [["DEF-thumb.01{s}", "DEF-thumb.02{s}"], ["DEF-f_index.01{s}", "DEF-f_index.02{s}"]],
    "upperLeg": ["DEF-thigh{s}", "DEF-thigh{s}.001"],
    "lowerLeg": ["DEF-shin{s}", "DEF-shin{s}.001"],
    "foot": "DEF-foot{s}",
    "toes": "DEF-toe{s}",
}
RIGIFY_SIDES = (".L", ".R")
RIGIFY_EXTRA = [
    ("DEF-pelvis.L", "DEF-spine", (8.0, 100.0, 3.0)),
    ("DEF-pelvis.R", "DEF-spine", (-8.0, 100.0, 3.0)),
    ("DEF-breast.L", "DEF-spine.003", (10.0, 135.0, 8.0)),
    ("DEF-breast.R", "DEF-spine.003", (-10.0, 135.0, 8.0)),
]

# Axis Neuron: no toes, the fingers' metacarpals named InHand
NEURON = {
    "hips": "Hips",
    "spine": ["Spine", "Spine1", "Spine2", "Spine3"],
    "neck": ["Neck", "Neck1"],
    "head": "Head",
    "shoulder": "{s}Shoulder",
    "upperArm": "{s}Arm",
    "lowerArm": "{s}ForeArm",
    "hand": "{s}Hand",
    "fingers": [["{s}HandThumb1", "{s}HandThumb2", "{s}HandThumb3"]]
    + [[f"{{s}}InHand{f}"] + [f"{{s}}Hand{f}{i}" for i in range(1, 4)] for f in ("Index", "Middle", "Ring", "Pinky")],
    "upperLeg": "{s}UpLeg",
    "lowerLeg": "{s}Leg",
    "foot": "{s}Foot",
}

ROKOKO = {
    "hips": "Hips",
    "spine": ["Spine1", "Spine2", "Spine3", "Spine4"],
    "neck": ["Neck"],
    "head": "Head",
    "shoulder": "{s}Shoulder",
    "upperArm": "{s}Arm",
    "lowerArm": "{s}ForeArm",
    "hand": "{s}Hand",
    "fingers": [["{s}FingerThumb1", "{s}FingerThumb2"], ["{s}Finger1Metacarpal", "{s}Finger1Proximal"]],
    "upperLeg": "{s}Thigh",
    "lowerLeg": "{s}Shin",
    "foot": "{s}Foot",
    "toes": "{s}Toe",
}

# 3ds Max Biped in English: the thighs hang from the first spine bone, the clavicles from the neck
BIPED = {
    "root": "Bip01",
    "hips": "Bip01 Pelvis",
    "spine": ["Bip01 Spine", "Bip01 Spine1", "Bip01 Spine2"],
    "neck": ["Bip01 Neck"],
    "head": "Bip01 Head",
    "shoulder": "Bip01 {s} Clavicle",
    "upperArm": "Bip01 {s} UpperArm",
    "lowerArm": "Bip01 {s} Forearm",
    "hand": "Bip01 {s} Hand",
    "fingers": [["Bip01 {s} Finger0", "Bip01 {s} Finger01"], ["Bip01 {s} Finger1", "Bip01 {s} Finger11"]],
    "upperLeg": "Bip01 {s} Thigh",
    "lowerLeg": "Bip01 {s} Calf",
    "foot": "Bip01 {s} Foot",
    "toes": "Bip01 {s} Toe0",
}
BIPED_SIDES = ("L", "R")

# SMPL's joints: the collar is the clavicle, the shoulder the upper arm, the ankle the foot,
# the 'foot' the toes and the 'hand' the fingers
SMPL = {
    "hips": "Pelvis",
    "spine": ["Spine1", "Spine2", "Spine3"],
    "neck": ["Neck"],
    "head": "Head",
    "shoulder": "{s}Collar",
    "upperArm": "{s}Shoulder",
    "lowerArm": "{s}Elbow",
    "hand": "{s}Wrist",
    "fingers": [["{s}Hand"]],
    "upperLeg": "{s}Hip",
    "lowerLeg": "{s}Knee",
    "foot": "{s}Ankle",
    "toes": "{s}Foot",
}
SMPL_SIDES = ("L_", "R_")

# Unreal's mannequin: a root on the floor, twist bones beside the arm and thigh
UNREAL = {
    "root": "root",
    "hips": "pelvis",
    "spine": ["spine_01", "spine_02", "spine_03"],
    "neck": ["neck_01"],
    "head": "head",
    "shoulder": "clavicle{s}",
    "upperArm": "upperarm{s}",
    "lowerArm": "lowerarm{s}",
    "hand": "hand{s}",
    "fingers": [["thumb_01{s}", "thumb_02{s}"], ["index_01{s}", "index_02{s}"]],
    "upperLeg": "thigh{s}",
    "lowerLeg": "calf{s}",
    "foot": "foot{s}",
    "toes": "ball{s}",
}
UNREAL_SIDES = ("_l", "_r")
UNREAL_EXTRA = [
    (f"{bone}_twist_01{s}", f"{bone}{s}", (x * m, y, 0.0))
    for s, m in (("_l", 1.0), ("_r", -1.0))
    for bone, x, y in (("upperarm", 30.0, 145.0), ("lowerarm", 60.0, 145.0), ("thigh", 9.0, 70.0))
]

# the CMU ASF's names: the wrist is the hand, 'hand' and 'fingers' the fingers
ASF = {
    "hips": "root",
    "spine": ["lowerback", "upperback", "thorax"],
    "neck": ["lowerneck", "upperneck"],
    "head": "head",
    "shoulder": "{s}clavicle",
    "upperArm": "{s}humerus",
    "lowerArm": "{s}radius",
    "hand": "{s}wrist",
    "fingers": [["{s}hand", "{s}fingers"], ["{s}thumb"]],
    "upperLeg": "{s}femur",
    "lowerLeg": "{s}tibia",
    "foot": "{s}foot",
    "toes": "{s}toes",
}
ASF_SIDES = ("l", "r")

# the same body with names that say nothing: written with role names, then renamed joint0..
NAMELESS = {
    "hips": "hips",
    "spine": ["spine0", "spine1", "spine2"],
    "neck": ["neck"],
    "head": "head",
    "shoulder": "{s}shoulder",
    "upperArm": "{s}upperArm",
    "lowerArm": "{s}lowerArm",
    "hand": "{s}hand",
    "fingers": [["{s}thumb1", "{s}thumb2"], ["{s}index1", "{s}index2"], ["{s}middle1"]],
    "upperLeg": "{s}upperLeg",
    "lowerLeg": "{s}lowerLeg",
    "foot": "{s}foot",
    "toes": "{s}toes",
}
NAMELESS_SIDES = ("L.", "R.")
