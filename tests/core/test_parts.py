"""Body-part maps (core.parts): which joint of a rig is which VRM bone.

Two tiers: hand-written rigs of the families the corpus does not have (Mixamo with its
prefix, Rigify, Axis Neuron, Rokoko, English Biped, SMPL, Unreal, a rig of names that say
nothing) and the rigs that cannot be mapped run anywhere; the map of one file of every rig
family in the corpus runs where the corpus is."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from core import io, parts
from core.skeleton import Skeleton
from tests.conftest import data_file, fixture_file, seam
from tests.core import parts_fixtures as fx

# --- the families of the corpus ----------------------------------------------------------
# per file: its family, then hips, spine, neck, head; the legs (upper, lower, foot, toes) and
# the arms (shoulder = clavicle, upper, lower, hand) with {s} for the side; None: the rig has
# no such joint
CENTRE = ("hips", "spine", "neck", "head")
LIMBS = ("UpperLeg", "LowerLeg", "Foot", "Toes", "Shoulder", "UpperArm", "LowerArm", "Hand")
LEFT_RIGHT = ("Left", "Right")
CORPUS = {
    "lafan1/walk4_subject1.bvh": (
        "LAFAN1",
        ("Hips", "Spine", "Neck", "Head"),
        ("{s}UpLeg", "{s}Leg", "{s}Foot", "{s}Toe", "{s}Shoulder", "{s}Arm", "{s}ForeArm", "{s}Hand"),
        LEFT_RIGHT,
    ),
    "bandai/bandai1_dataset-1_walk_happy_001.bvh": (
        "Bandai Namco",
        ("Hips", "Spine", "Neck", "Head"),
        ("UpperLeg_{s}", "LowerLeg_{s}", "Foot_{s}", "Toes_{s}")
        + ("Shoulder_{s}", "UpperArm_{s}", "LowerArm_{s}", "Hand_{s}"),
        ("L", "R"),
    ),
    "bvh/fairmotion_01_01.bvh": (
        "CMU",
        ("Hips", "LowerBack", "Neck", "Head"),
        ("{s}UpLeg", "{s}Leg", "{s}Foot", "{s}ToeBase", "{s}Shoulder", "{s}Arm", "{s}ForeArm", "{s}Hand"),
        LEFT_RIGHT,
    ),
    # CMU as bvh11 writes it: the collar is the clavicle, so 'Shoulder' is the upper arm
    "bvh/bvh11_131_03.bvh": (
        "CMU",
        ("Hips", "lowerback", "lowerneck", "Head"),
        ("{s}Hip", "{s}Knee", "{s}Ankle", "{s}Toe", "{s}Collar", "{s}Shoulder", "{s}Elbow", "{s}Wrist"),
        LEFT_RIGHT,
    ),
    # the ASF's names: the wrist is the hand (lhand and lfingers are the fingers)
    "bvh/animtk_Style_137_02_EDIT_LOOP.bvh": (
        "CMU (ASF names)",
        ("root", "lowerback", "lowerneck", "head"),
        ("{s}femur", "{s}tibia", "{s}foot", "{s}toes", "{s}clavicle", "{s}humerus", "{s}radius", "{s}wrist"),
        ("l", "r"),
    ),
    "bvh/beemsoft_60_05_scaled.bvh": (
        "DAZ / Poser",
        ("hip", "abdomen", "neck", "head"),
        ("{s}Thigh", "{s}Shin", "{s}Foot", None, "{s}Collar", "{s}Shldr", "{s}ForeArm", "{s}Hand"),
        ("l", "r"),
    ),
    # Reallusion's neck bones are called NeckTwist01/02: the first is the neck; the limbs'
    # twist and share bones are not taken
    "bvh/iclonecmu_005_02.bvh": (
        "Reallusion CC",
        ("CC_Base_Hip", "CC_Base_Waist", "CC_Base_NeckTwist01", "CC_Base_Head"),
        ("CC_Base_{s}_Thigh", "CC_Base_{s}_Calf", "CC_Base_{s}_Foot", "CC_Base_{s}_ToeBase")
        + ("CC_Base_{s}_Clavicle", "CC_Base_{s}_Upperarm", "CC_Base_{s}_Forearm", "CC_Base_{s}_Hand"),
        ("L", "R"),
    ),
    "bvh/bvhio_example.bvh": (
        "humanoid",
        ("Hips", "Chest", "Neck", "Head"),
        ("{s}UpLeg", "{s}LowLeg", "{s}Foot", None, "{s}Collar", "{s}UpArm", "{s}LowArm", "{s}Hand"),
        LEFT_RIGHT,
    ),
    "bvh/animtk_120_Nikki_MedWalk_Trim.bvh": (
        "Mixamo names",
        ("Hips", "Spine", "Neck", "Head"),
        ("{s}UpLeg", "{s}Leg", "{s}Foot", "{s}ToeBase", "{s}Shoulder", "{s}Arm", "{s}ForeArm", "{s}Hand"),
        LEFT_RIGHT,
    ),
    "bvh/dme_xia_neutral_01_000.bvh": (
        "CMU",
        ("Hips", "LowerBack", "Neck", "Head"),
        ("{s}UpLeg", "{s}Leg", "{s}Foot", "{s}ToeBase", "{s}Shoulder", "{s}Arm", "{s}ForeArm", "{s}Hand"),
        LEFT_RIGHT,
    ),
    # 3ds Max Biped in German: Becken (pelvis), Wirbelsäule (spine), Hals, Kopf,
    # Oberschenkel, Unterschenkel, Fuß, Zeh, Schlüsselbein, Oberarm, Unterarm
    "ase/assimp_MotionCaptureROM.ase": (
        "3ds Max Biped",
        ("Bip01 Becken", "Bip01 Wirbels_ule", "Bip01 Hals", "Bip01 Kopf"),
        ("Bip01 {s} Oberschenkel", "Bip01 {s} Unterschenkel", "Bip01 {s} Fu_", "Bip01 {s} Zeh0")
        + ("Bip01 {s} Schl_sselbein", "Bip01 {s} Oberarm", "Bip01 {s} Unterarm", "Bip01 {s} Hand"),
        ("L", "R"),
    ),
}
TWIST = re.compile(r"twist|share|roll", re.I)


def _expected_of(centre, limbs, sides) -> dict[str, str | None]:
    out: dict[str, str | None] = dict(zip(CENTRE, centre))
    for bone_side, side in zip(parts.SIDES, sides):
        for bone, name in zip(LIMBS, limbs):
            out[bone_side + bone] = None if name is None else name.format(s=side)
    return out


@pytest.mark.parametrize("name", list(CORPUS), ids=[n.split("/")[-1] for n in CORPUS])
def test_the_map_of_every_rig_family_in_the_corpus(name):
    folder, _, file = name.partition("/")
    clip = io.load(data_file(folder, file))
    family, centre, limbs, sides = CORPUS[name]
    found = parts.of_clip(clip)
    assert parts.family(clip.skeleton) == family
    want = _expected_of(centre, limbs, sides)
    assert {b: found.name(b) for b in want} == want
    assert set(parts.REQUIRED) <= set(found.joints)
    limb_bones = [b for b in found.joints if b not in parts.CENTRE]
    assert not [found.name(b) for b in limb_bones if TWIST.search(found.name(b) or "")]
    # the structure agrees with the names: each side's leg and arm is one chain, top down
    sk = found.skeleton
    for s in parts.SIDES:
        for chain in (("UpperLeg", "LowerLeg", "Foot"), ("UpperArm", "LowerArm", "Hand")):
            joints = [found.joints[s + b] for b in chain]
            assert joints == [j for j in sk.chain(joints[-1]) if j in joints]


# --- hand-written rigs -------------------------------------------------------------------


def _nameless():
    """NAMELESS renamed joint0.. in file order, its left arm 4% longer than its right (so
    that the farthest two fingertips are both on the left), and the map it should get."""
    sk = fx.humanoid(fx.NAMELESS, fx.NAMELESS_SIDES, extra=())
    sk = fx.scaled(sk, ["L.hand"], 1.04)
    new = {n: f"joint{j}" for j, n in enumerate(sk.names)}
    want = {b: new[n] for b, n in fx.expected(fx.NAMELESS, fx.NAMELESS_SIDES).items()}
    return fx.renamed(sk, [new[n] for n in sk.names]), want


RIGS = {
    "mixamo": (fx.humanoid(fx.MIXAMO), fx.expected(fx.MIXAMO), "Mixamo"),
    "rigify": (
        fx.humanoid(fx.RIGIFY, fx.RIGIFY_SIDES, extra=fx.RIGIFY_EXTRA),
        fx.expected(fx.RIGIFY, fx.RIGIFY_SIDES),
        "Blender Rigify",
    ),
    "axis_neuron": (fx.humanoid(fx.NEURON), fx.expected(fx.NEURON), "Axis Neuron"),
    "rokoko": (fx.humanoid(fx.ROKOKO), fx.expected(fx.ROKOKO), "Rokoko"),
    "biped": (
        fx.humanoid(fx.BIPED, fx.BIPED_SIDES, legs_on="spine", arms_on="neck"),
        fx.expected(fx.BIPED, fx.BIPED_SIDES),
        "3ds Max Biped",
    ),
    "smpl": (fx.humanoid(fx.SMPL, fx.SMPL_SIDES), fx.expected(fx.SMPL, fx.SMPL_SIDES), "humanoid"),
    "unreal": (
        fx.humanoid(fx.UNREAL, fx.UNREAL_SIDES, extra=fx.UNREAL_EXTRA),
        fx.expected(fx.UNREAL, fx.UNREAL_SIDES),
        "humanoid",
    ),
    "asf": (fx.humanoid(fx.ASF, fx.ASF_SIDES), fx.expected(fx.ASF, fx.ASF_SIDES), "CMU (ASF names)"),
    "nameless": (*_nameless(), "humanoid"),
}


@pytest.mark.parametrize("rig", list(RIGS))
def test_the_map_of_a_hand_written_rig(rig):
    sk, want, family = RIGS[rig]
    found = parts.find(sk)
    assert {b: found.name(b) for b in found.joints} == want
    assert parts.family(sk) == family
    how = set(found.how.values())
    assert how == {"structure"} if rig == "nameless" else "name" in how and how <= {"name", "structure"}
    rows = found.table()
    assert [r[0] for r in rows] == [b for b in parts.BONES if b in want]
    assert all(r[1] == want[r[0]] and r[2] in ("name", "structure") for r in rows)


def test_the_sides_as_the_families_spell_them():
    spellings = {
        "mixamorig:LeftUpLeg": ("left", "upleg"),
        "RightInHandIndex": ("right", "inhandindex"),
        "L_Hip": ("left", "hip"),
        "thigh_l": ("left", "thigh"),
        "DEF-upper_arm.R.001": ("right", "upperarm"),
        "lhumerus": ("left", "humerus"),
        "rShldr": ("right", "shldr"),
        "Bip01 L Calf": ("left", "calf"),
        "CC_Base_R_Forearm": ("right", "forearm"),
        "Foot_L": ("left", "foot"),
        "Spine1": (None, "spine"),
    }
    assert {n: parts.split_name(n) for n in spellings} == spellings


def test_a_name_the_map_does_not_trust_is_left_to_the_structure():
    """Rigify's segments, Unreal's twist bones and SMPL's 'foot' (its toes) are not taken
    for the bones their words name."""
    sk, _, _ = RIGS["rigify"]
    found = parts.find(sk)
    assert found.name("leftUpperLeg") == "DEF-thigh.L" and found.name("leftLowerLeg") == "DEF-shin.L"
    assert found.name("rightUpperArm") == "DEF-upper_arm.R" and found.name("rightLowerArm") == "DEF-forearm.R"
    found = parts.find(RIGS["unreal"][0])
    assert not any("twist" in (found.name(b) or "") for b in found.joints)
    found = parts.find(RIGS["smpl"][0])
    assert (found.name("leftFoot"), found.name("leftToes"), found.how["leftToes"]) == ("L_Ankle", "L_Foot", "structure")
    assert found.name("rightHand") == "R_Wrist"


def test_a_nameless_rig_with_a_reference_above_the_hips_and_no_toes():
    """The foot is the joint the leg ends at when the bone to it runs down the leg,
    however many joints stand above the hips."""
    spec = {k: v for k, v in fx.NAMELESS.items() if k not in ("toes", "shoulder", "fingers")}
    sk = fx.humanoid({"root": "reference", **spec}, fx.NAMELESS_SIDES)
    new = {n: f"joint{j}" for j, n in enumerate(sk.names)}
    found = parts.find(fx.renamed(sk, [new[n] for n in sk.names]))
    want = {b: new[n] for b, n in fx.expected(spec, fx.NAMELESS_SIDES).items()}
    assert {b: found.name(b) for b in found.joints} == want


def test_a_clip_is_mapped_on_its_most_upright_frame():
    """LAFAN1's rest pose lies along x: of_clip reads the frame that stands. Here the
    nameless rig lies on its back in one frame and stands in the other, whichever comes
    first."""
    from core.clip import Clip

    sk, want, _ = RIGS["nameless"]
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (2, sk.n_joints, 1))
    rot[0, 0] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]  # 90 degrees about x
    clip = Clip(sk, rot, np.tile(sk.offsets, (2, 1, 1)), 1 / 30)
    for c in (clip, clip.with_motion(clip.rotations[::-1].copy(), clip.translations)):
        found = parts.of_clip(c)
        assert {b: found.name(b) for b in found.joints} == want


# --- what cannot be mapped ---------------------------------------------------------------


def test_a_chain_of_four_joints_is_not_a_humanoid():
    """fairmotion_sinusoidal's rig: base -> child1 -> child2 -> child3."""
    rot = fx.ROT
    sk = Skeleton(
        ["base", "child1", "child2", "child3"],
        [-1, 0, 1, 2],
        [[0, 0, 0], [0, 5, 0], [-5, 0, 0], [0, 3, 0]],
        [fx.POS + rot, rot, rot, rot],
    )
    with pytest.raises(parts.PartsError, match="not a humanoid") as e:
        parts.find(sk)
    assert "child3" in str(e.value)
    assert parts.family(sk) == "other"


def test_legs_of_different_lengths_name_their_joints():
    sk = fx.scaled(fx.humanoid(fx.MIXAMO), ["mixamorig:LeftLeg", "mixamorig:LeftFoot"], 2.0)
    with pytest.raises(parts.PartsError, match="the two legs differ") as e:
        parts.find(sk)
    msg = str(e.value)
    assert "mixamorig:LeftUpLeg..mixamorig:LeftFoot" in msg and "mixamorig:RightUpLeg..mixamorig:RightFoot" in msg


def test_a_rig_without_thighs_and_shins_says_what_is_missing():
    spec = {k: v for k, v in fx.MIXAMO.items() if k not in ("upperLeg", "lowerLeg")}
    with pytest.raises(parts.PartsError, match="give them with --map") as e:
        parts.find(fx.humanoid(spec))
    assert str(e.value).startswith("no joint for leftUpperLeg, leftLowerLeg, rightUpperLeg, rightLowerLeg")


# --- a user's map ------------------------------------------------------------------------


def test_a_map_wins_over_the_names():
    sk = fx.humanoid(fx.MIXAMO)
    found = parts.find(sk, override={"mixamorig:Spine1": "spine", "mixamorig:LeftShoulder": "leftUpperArm"})
    assert found.name("spine") == "mixamorig:Spine1" and found.how["spine"] == "map"
    assert found.name("leftUpperArm") == "mixamorig:LeftShoulder" and found.how["leftUpperArm"] == "map"
    assert found.name("leftLowerArm") == "mixamorig:LeftForeArm"  # the rest as the names say
    assert found.name("rightUpperArm") == "mixamorig:RightArm"


def test_a_map_gives_what_the_names_cannot():
    """The nameless rig's hands and feet named by a map: no structure needed for them."""
    sk, want, _ = RIGS["nameless"]
    by_name = {v: k for k, v in want.items()}
    given = {j: by_name[j] for j in (want["leftHand"], want["rightHand"], want["leftFoot"], want["rightFoot"])}
    found = parts.find(sk, override=given)
    assert {b: found.name(b) for b in found.joints} == want
    assert {b for b, h in found.how.items() if h == "map"} == {"leftHand", "rightHand", "leftFoot", "rightFoot"}


def test_a_map_naming_a_joint_the_rig_lacks():
    with pytest.raises(parts.PartsError, match="joint 'Hips', which the rig does not have"):
        parts.find(fx.humanoid(fx.MIXAMO), override={"Hips": "hips"})


def test_load_map_json_and_toml(tmp_path):
    j = tmp_path / "rig.json"
    j.write_text(json.dumps({"joint3": "leftHand", "joint9": "rightHand"}))
    assert parts.load_map(j) == {"joint3": "leftHand", "joint9": "rightHand"}
    t = tmp_path / "rig.toml"
    t.write_text('title = "my rig"\n[parts]\n"Bip01 L Hand" = "leftHand"\n')
    assert parts.load_map(t) == {"Bip01 L Hand": "leftHand"}


@pytest.mark.parametrize(
    "name, text, says",
    [
        ("broken.json", "{ joint3: ", "cannot read the map"),
        ("broken.toml", "joint3 = ", "cannot read the map"),
        ("list.json", '["joint3", "leftHand"]', "a map is a table"),
        ("numbers.json", '{"joint3": 4}', "a map is a table"),
        ("bone.json", '{"joint3": "leftPaw"}', "unknown bone 'leftPaw'"),
        ("latin1.json", None, "cannot read the map"),
        ("missing.json", "", "cannot read the map"),
    ],
)
def test_load_map_names_the_file_it_cannot_use(tmp_path, name, text, says):
    p = tmp_path / name
    if text is None:
        p.write_bytes('{"Bip01 L Fuß": "leftFoot"}'.encode("latin-1"))
    elif name != "missing.json":
        p.write_text(text)
    with pytest.raises(parts.PartsError) as e:
        parts.load_map(p)
    assert str(e.value).startswith(f"{p}: ") and says in str(e.value)


# --- seam info --parts --------------------------------------------------------------------


def _bvh_of(sk: Skeleton, path):
    """A one-frame BVH of the rig at rest."""
    from core.clip import Clip
    from core.io import bvh

    rot = np.tile([1.0, 0.0, 0.0, 0.0], (1, sk.n_joints, 1))
    clip = Clip(sk, rot, sk.offsets[None].copy(), 1 / 30, name=path.stem)
    bvh.write(clip, path)
    return path


def test_seam_info_parts(tmp_path):
    rig = _bvh_of(RIGS["rigify"][0], tmp_path / "rigify.bvh")
    r = seam("info", "--parts", rig)
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "  family     Blender Rigify" in out
    assert re.search(r"^    bone +joint +how$", out, re.M)
    assert re.search(r"^    leftUpperLeg +DEF-thigh\.L +name$", out, re.M)
    assert re.search(r"^    hips +DEF-spine +name$", out, re.M)
    assert out.index("  rotations") < out.index("  family")  # after the usual info

    r = seam("info", "--parts", "--json", rig, fixture_file("bvh", "orders.bvh"))
    assert r.returncode == 1
    a, b = json.loads(r.stdout)
    assert a["family"] == "Blender Rigify"
    assert a["parts"] == fx.expected(fx.RIGIFY, fx.RIGIFY_SIDES)
    assert a["parts_how"]["leftUpperLeg"] == "name"
    assert (b["family"], b["parts"]) == ("other", None)
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"seam: {fixture_file('bvh', 'orders.bvh')}: not a humanoid")
    assert "Traceback" not in r.stderr


def test_seam_info_map(tmp_path):
    sk, want, _ = RIGS["nameless"]
    rig = _bvh_of(sk, tmp_path / "nameless.bvh")
    m = tmp_path / "nameless.toml"
    m.write_text(f'{want["spine"]} = "chest"\n{want["hips"]} = "hips"\n')
    r = seam("info", "--map", m, "--json", rig)
    assert r.returncode == 0, r.stderr
    (d,) = json.loads(r.stdout)
    assert d["parts"]["chest"] == want["spine"] and d["parts_how"]["chest"] == "map"
    assert d["parts_how"]["hips"] == "map"

    bad = tmp_path / "bad.json"
    bad.write_text('{"joint1": "tail"}')
    r = seam("info", "--map", bad, rig)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(err) == 1 and err[0].startswith(f"seam: {bad}: unknown bone 'tail'")
    assert "Traceback" not in r.stderr


def test_seam_info_parts_of_markers_and_of_a_rig_it_cannot_map():
    trc = fixture_file("trc", "walk_mm.trc")
    r = seam("info", "--parts", trc)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 1 and len(err) == 1
    assert err[0] == f"seam: {trc}: a TRC file has markers, not a skeleton: no body-part map"
    assert "  format     trc" in r.stdout  # the usual info still
    assert "Traceback" not in r.stderr


def test_a_rig_without_hands_is_refused_not_shifted_by_a_bone():
    """Rokoko's names without hand joints: the arm ends at the forearm, which is not taken
    for the hand (everything above it would shift one bone up): one error naming it."""
    spec = {k: v for k, v in fx.ROKOKO.items() if k not in ("hand", "fingers")}
    with pytest.raises(parts.PartsError, match=r"no joint for (left|right)Hand: the limb ends at (Left|Right)ForeArm"):
        parts.find(fx.humanoid(spec))
