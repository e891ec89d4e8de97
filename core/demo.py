"""Demo clips made here: short procedural dance phrases on a standard 31-joint skeleton
(CMU joint names and layout, centimetres, Y up, facing +Z) with exactly known foot contacts.

Each foot is planted at given places for given frames, swings between plants on an arc,
and the legs reach the feet by analytic two-bone IK, so a planted foot does not move at
all: contacts are known frame for frame (for the editor's first run and for tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import quat
from .clip import Clip
from .skeleton import Skeleton

ROT = ("Zrotation", "Xrotation", "Yrotation")
ROOT = ("Xposition", "Yposition", "Zposition") + ROT

# name, parent, offset (cm); None channels = End Site
_JOINTS = [
    ("Hips", None, (0, 0, 0)),
    ("LHipJoint", "Hips", (0, 0, 0)),
    ("LeftUpLeg", "LHipJoint", (9.5, -7, 0)),
    ("LeftLeg", "LeftUpLeg", (0, -43, 0)),
    ("LeftFoot", "LeftLeg", (0, -42, 0)),
    ("LeftToeBase", "LeftFoot", (0, -6, 13)),
    ("LeftToeBase_End", "LeftToeBase", (0, 0, 5)),
    ("RHipJoint", "Hips", (0, 0, 0)),
    ("RightUpLeg", "RHipJoint", (-9.5, -7, 0)),
    ("RightLeg", "RightUpLeg", (0, -43, 0)),
    ("RightFoot", "RightLeg", (0, -42, 0)),
    ("RightToeBase", "RightFoot", (0, -6, 13)),
    ("RightToeBase_End", "RightToeBase", (0, 0, 5)),
    ("LowerBack", "Hips", (0, 2, 0)),
    ("Spine", "LowerBack", (0, 10, 0)),
    ("Spine1", "Spine", (0, 12, 0)),
    ("Neck", "Spine1", (0, 15, 0)),
    ("Neck1", "Neck", (0, 5, 0)),
    ("Head", "Neck1", (0, 6, 0)),
    ("Head_End", "Head", (0, 16, 0)),
    ("LeftShoulder", "Spine1", (3, 12, 0)),
    ("LeftArm", "LeftShoulder", (14, 0, 0)),
    ("LeftForeArm", "LeftArm", (28, 0, 0)),
    ("LeftHand", "LeftForeArm", (25, 0, 0)),
    ("LeftFingerBase", "LeftHand", (4, 0, 0)),
    ("LeftHandIndex1", "LeftFingerBase", (4, 0, 0)),
    ("LeftHandIndex1_End", "LeftHandIndex1", (3, 0, 0)),
    ("LThumb", "LeftHand", (2, 0, 3)),
    ("LThumb_End", "LThumb", (2, 0, 2)),
    ("RightShoulder", "Spine1", (-3, 12, 0)),
    ("RightArm", "RightShoulder", (-14, 0, 0)),
    ("RightForeArm", "RightArm", (-28, 0, 0)),
    ("RightHand", "RightForeArm", (-25, 0, 0)),
    ("RightFingerBase", "RightHand", (-4, 0, 0)),
    ("RightHandIndex1", "RightFingerBase", (-4, 0, 0)),
    ("RightHandIndex1_End", "RightHandIndex1", (-3, 0, 0)),
    ("RThumb", "RightHand", (-2, 0, 3)),
    ("RThumb_End", "RThumb", (-2, 0, 2)),
]
THIGH, SHIN = 43.0, 42.0
ANKLE_HEIGHT = 8.0  # LeftFoot above the floor when planted: the toe base is then at 2 cm
FOOT_JOINTS = {"L": ("LeftFoot", "LeftToeBase"), "R": ("RightFoot", "RightToeBase")}


def skeleton() -> Skeleton:
    names = [n for n, _, _ in _JOINTS]
    parents = [-1 if p is None else names.index(p) for _, p, _ in _JOINTS]
    has_child = {p for _, p, _ in _JOINTS if p}
    channels = [ROOT if p is None else (ROT if n in has_child else ()) for n, p, _ in _JOINTS]
    return Skeleton(names, np.asarray(parents), np.array([o for _, _, o in _JOINTS], float), channels)


@dataclass
class Step:
    """Foot `foot` ('L' or 'R') leaves its plant at frame `start` and is planted at
    (x, z) with heading `yaw` (degrees, 0 = facing +Z) from frame `end` on."""

    foot: str
    start: int
    end: int
    x: float
    z: float
    yaw: float = 0.0


@dataclass
class Demo:
    clip: Clip
    contacts: dict[str, np.ndarray]  # joint name -> (F,) bool, True while planted


def _yaw_q(deg):
    return quat.from_axis_angle(np.array([0.0, 1.0, 0.0]), np.radians(deg))


def _feet(steps, n_frames, start_l, start_r):
    """Per frame: ankle position (F, 3), heading (F,) and planted flag (F,) of each foot."""
    out = {}
    for foot, (x0, z0, yaw0) in (("L", start_l), ("R", start_r)):
        pos = np.empty((n_frames, 3))
        yaw = np.empty(n_frames)
        planted = np.ones(n_frames, bool)
        cur = np.array([x0, ANKLE_HEIGHT, z0])
        cur_yaw = yaw0
        t = 0
        for s in sorted((s for s in steps if s.foot == foot), key=lambda s: s.start):
            pos[t : s.start] = cur
            yaw[t : s.start] = cur_yaw
            nxt = np.array([s.x, ANKLE_HEIGHT, s.z])
            k = np.arange(s.start, s.end)
            u = (k - s.start + 1) / (s.end - s.start + 1)  # swing progress, never 0 or 1
            pos[k] = cur + (nxt - cur) * u[:, None]
            pos[k, 1] += 9.0 * np.sin(np.pi * u)  # lift
            yaw[k] = cur_yaw + (s.yaw - cur_yaw) * u
            planted[k] = False
            cur, cur_yaw, t = nxt, s.yaw, s.end
        pos[t:] = cur
        yaw[t:] = cur_yaw
        out[foot] = (pos, yaw, planted)
    return out


def _smooth(x, width):
    """Moving average with edge padding (keeps the pelvis path free of corners)."""
    if width < 2:
        return x
    k = np.ones(width) / width
    pad = width // 2
    xp = np.concatenate([np.repeat(x[:1], pad, 0), x, np.repeat(x[-1:], width - pad - 1, 0)], 0)
    return (
        np.stack([np.convolve(xp[:, i], k, mode="valid") for i in range(x.shape[1])], 1)
        if x.ndim == 2
        else np.convolve(xp, k, mode="valid")
    )


def _frame_from(y_axis, z_hint):
    """Rotation matrices (F, 3, 3) whose columns are x, y, z with y along `y_axis` and z
    as close to `z_hint` as orthogonality allows."""
    y = y_axis / np.linalg.norm(y_axis, axis=-1, keepdims=True)
    z = z_hint - np.sum(z_hint * y, -1, keepdims=True) * y
    z /= np.linalg.norm(z, axis=-1, keepdims=True)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=-1)


def make(
    name: str,
    steps: list[Step],
    n_frames: int,
    fps: float = 60.0,
    start_l=(10.0, 0.0, 0.0),
    start_r=(-10.0, 0.0, 0.0),
    arms: float = 1.0,
    phase: float = 0.0,
) -> Demo:
    sk = skeleton()
    idx = {n: i for i, n in enumerate(sk.names)}
    F = n_frames
    t = np.arange(F) / fps
    feet = _feet(steps, F, start_l, start_r)
    (pl, yl, kl), (pr, yr, kr) = feet["L"], feet["R"]

    # pelvis over the feet, weighted to the planted one, smoothed; bobbing with the steps
    wl = np.where(kl & ~kr, 0.7, np.where(kr & ~kl, 0.3, 0.5))
    mid = pl * wl[:, None] + pr * (1 - wl[:, None])
    hips = _smooth(mid, int(fps * 0.3))
    beat = 2 * np.pi * t * 1.0 + phase
    hips[:, 1] = 93.0 + 1.5 * np.cos(2 * beat)
    heading = _smooth((yl + yr) / 2, int(fps * 0.3))
    sway = 6.0 * np.sin(beat)

    rot = np.tile([1.0, 0.0, 0.0, 0.0], (F, sk.n_joints, 1))
    tr = np.tile(sk.offsets, (F, 1, 1))
    tr[:, idx["Hips"]] = hips
    hips_q = quat.mul(
        _yaw_q(heading), quat.from_euler(np.stack([np.radians(0.4 * sway), np.zeros(F), np.zeros(F)], -1), "ZXY")
    )
    rot[:, idx["Hips"]] = hips_q

    # legs: analytic two-bone IK to the ankle, knee towards the foot's heading
    for side, (ankle, yaw, _) in (("L", feet["L"]), ("R", feet["R"])):
        p = "Left" if side == "L" else "Right"
        hip_j = f"{side}HipJoint"
        hip = hips + quat.mul_vec(hips_q, sk.offsets[idx[f"{p}UpLeg"]])
        d = ankle - hip
        dist = np.linalg.norm(d, axis=-1)
        if np.any(dist >= THIGH + SHIN - 0.5) or np.any(dist <= abs(THIGH - SHIN) + 0.5):
            raise ValueError(f"demo {name}: the {p.lower()} foot is out of the leg's reach")
        fwd = quat.mul_vec(_yaw_q(yaw), np.array([0.0, 0.0, 1.0]))
        # knee: law of cosines in the plane of hip, ankle and the forward pole
        cos_a = (THIGH**2 + dist**2 - SHIN**2) / (2 * THIGH * dist)
        dn = d / dist[:, None]
        side_dir = np.cross(dn, fwd)
        pole = np.cross(side_dir, dn)
        pole /= np.linalg.norm(pole, axis=-1, keepdims=True)
        knee = hip + THIGH * (dn * cos_a[:, None] + pole * np.sqrt(1 - cos_a**2)[:, None])
        thigh_w = quat.from_matrix(_frame_from(hip - knee, fwd))
        shin_w = quat.from_matrix(_frame_from(knee - ankle, fwd))
        foot_w = _yaw_q(yaw)
        rot[:, idx[hip_j]] = (1.0, 0.0, 0.0, 0.0)
        rot[:, idx[f"{p}UpLeg"]] = quat.mul(quat.inv(hips_q), thigh_w)
        rot[:, idx[f"{p}Leg"]] = quat.mul(quat.inv(thigh_w), shin_w)
        rot[:, idx[f"{p}Foot"]] = quat.mul(quat.inv(shin_w), foot_w)

    # upper body: spine twist against the hips, arms swinging, a nod on the beat
    def e(z=0.0, x=0.0, y=0.0):
        return quat.from_euler(np.stack(np.broadcast_arrays(np.radians(z), np.radians(x), np.radians(y)), -1), "ZXY")

    twist = -8.0 * np.sin(beat)
    for j, share in (("LowerBack", 0.2), ("Spine", 0.3), ("Spine1", 0.5)):
        rot[:, idx[j]] = e(z=-0.4 * sway * share, x=3.0 * share, y=twist * share)
    rot[:, idx["Neck"]] = e(x=4.0 * np.sin(2 * beat))
    rot[:, idx["Head"]] = e(y=-0.5 * twist, x=3.0)
    for side, sgn, ph in (("Left", 1.0, 0.0), ("Right", -1.0, np.pi)):
        swing = np.sin(beat + ph)
        rot[:, idx[f"{side}Arm"]] = e(
            z=sgn * (-55.0 + 30.0 * arms * np.sin(beat * 0.5 + ph)), y=sgn * 25.0 * arms * swing
        )
        rot[:, idx[f"{side}ForeArm"]] = e(y=sgn * (35.0 + 25.0 * arms * (1 + swing)))
        rot[:, idx[f"{side}Hand"]] = e(z=sgn * 10.0 * swing)
    rot = quat.unroll(quat.normalize(rot), axis=0)
    clip = Clip(sk, rot, tr, 1.0 / fps, name=name, source=None, format="demo", unit="cm", meters_per_unit=0.01)
    contacts = {}
    for side, (_, _, planted) in feet.items():
        for j in FOOT_JOINTS[side]:
            contacts[j] = planted.copy()
    return Demo(clip, contacts)


def step_touch(fps: float = 60.0) -> Demo:
    """Side step-touch, four counts right and four left, arms swinging: 8 s."""
    steps, f = [], int(0.5 * fps)
    beat = int(fps * 0.5)
    swing = int(fps * 0.3)
    xl, xr = 10.0, -10.0
    for direction in [-1, -1, 1, 1, -1, -1, 1, 1]:
        lead = "R" if direction < 0 else "L"
        dx = 30.0 * direction
        if lead == "R":
            xr += dx
            steps.append(Step("R", f, f + swing, xr, 0.0))
            xl += dx
            steps.append(Step("L", f + beat, f + beat + swing, xl, 0.0))
        else:
            xl += dx
            steps.append(Step("L", f, f + swing, xl, 0.0))
            xr += dx
            steps.append(Step("R", f + beat, f + beat + swing, xr, 0.0))
        f += 2 * beat
    return make("demo_step_touch", steps, f + int(0.5 * fps), fps)


def box_turn(fps: float = 60.0) -> Demo:
    """A box step turning a quarter each box (forward, side, back, close), 4 boxes."""
    steps = []
    f = int(0.4 * fps)
    beat = int(fps * 0.45)
    swing = int(fps * 0.3)
    yaw = 0.0
    cx, cz = 0.0, 0.0
    for _box in range(4):
        fwd = np.array([np.sin(np.radians(yaw)), np.cos(np.radians(yaw))])
        left = np.array([fwd[1], -fwd[0]])
        nyaw = yaw + 90.0
        plants = [
            ("L", cx + 10 * left[0] + 30 * fwd[0], cz + 10 * left[1] + 30 * fwd[1], yaw),
            ("R", cx - 10 * left[0] + 30 * fwd[0], cz - 10 * left[1] + 30 * fwd[1], yaw + 45),
            ("L", cx + 10 * left[0], cz + 10 * left[1], nyaw),
            ("R", cx - 10 * left[0], cz - 10 * left[1], nyaw),
        ]
        for foot, x, z, y in plants:
            steps.append(Step(foot, f, f + swing, x, z, y))
            f += beat
        yaw = nyaw
        # re-centre the box on the rotated frame
        fwd = np.array([np.sin(np.radians(yaw)), np.cos(np.radians(yaw))])
        left = np.array([fwd[1], -fwd[0]])
        steps[-2].x, steps[-2].z = cx + 10 * left[0], cz + 10 * left[1]
        steps[-1].x, steps[-1].z = cx - 10 * left[0], cz - 10 * left[1]
    return make("demo_box_turn", steps, f + int(0.5 * fps), fps, arms=0.6, phase=1.0)


def walk(n_steps: int = 120, fps: float = 60.0, stride: float = 34.0, weave_deg: float = 35.0) -> Demo:
    """A long travelling take: `n_steps` walking steps of `stride` cm (each foot passes the
    other by that much), weaving left and right of a straight line by up to `weave_deg`
    degrees, one step every 0.45 s. 120 steps: 54 s, about 40 m."""
    beat, swing = int(fps * 0.45), int(fps * 0.3)
    f = int(0.4 * fps)
    steps, x, z = [], 0.0, 0.0
    for k in range(n_steps):
        yaw = weave_deg * np.sin(2 * np.pi * k / 40)
        fwd = np.array([np.sin(np.radians(yaw)), np.cos(np.radians(yaw))])
        left = np.array([fwd[1], -fwd[0]])
        x, z = x + stride * fwd[0], z + stride * fwd[1]
        side = 10.0 if k % 2 == 0 else -10.0
        steps.append(Step("L" if k % 2 == 0 else "R", f, f + swing, x + side * left[0], z + side * left[1], yaw))
        f += beat
    return make("demo_walk", steps, f + int(0.5 * fps), fps)


def demos(fps: float = 60.0) -> list[Demo]:
    return [step_touch(fps), box_turn(fps)]
