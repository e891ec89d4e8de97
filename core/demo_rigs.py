"""The demo phrases (core.demo) on the rigs that real captures come in, for the tests and
the bench of joins across rigs (issue 20): a static reference joint above the hips, other
frame rates, full hands with fast small finger motion, and a clip standing higher.

with_reference(clip)  the same world motion under a top joint: six channels at zero on
                      every frame (Bandai Namco's `joint_Root`), no channels and only an
                      offset (a MotionBuilder `Reference`), or one that carries the hips'
                      ground travel (Bandai's dash and run takes)
at_rates(phrase)      one phrase at 30, 60 and 120 fps, frame k / fps the same pose
with_hands(clip)      five fingers of three joints and an End Site per hand, curling in
                      waves of a few hertz, as captured fingers move
raised(clip, cm)      the motion standing `cm` higher (on a box)
write(clips, folder)  clips as BVH files named after them
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import quat
from .clip import Clip
from .demo import ROOT, ROT, Demo
from .io import bvh
from .motion_root import motion_root
from .skeleton import Skeleton

REFERENCE_KINDS = ("static", "offset", "moving")
RATES = (30.0, 60.0, 120.0)


# --- a joint above the hips --------------------------------------------------------------------


def with_reference(
    clip: Clip, name: str = "Reference", kind: str = "static", offset: Sequence[float] = (0.0, 0.0, 0.0)
) -> Clip:
    """The clip's motion under a new top joint `name`. `kind`: 'static' (six channels,
    zero on every frame: Bandai's joint_Root), 'offset' (no channels: it stands at `offset`,
    cm) or 'moving' (six channels carrying the old top joint's ground travel, x and z; that
    joint keeps its height and turns). The world pose of every old joint is unchanged."""
    if kind not in REFERENCE_KINDS:
        raise ValueError(f"a reference is one of {', '.join(REFERENCE_KINDS)}, not {kind!r}")
    sk = clip.skeleton
    if len(sk.roots) != 1 or sk.roots[0] != 0:
        raise ValueError("with_reference puts a joint above a skeleton of one root")
    top = sk.roots[0]
    off = np.asarray(offset, float) / clip.cm_per_unit
    skel = Skeleton(
        [name, *sk.names],
        np.r_[-1, np.where(sk.parents < 0, 0, sk.parents + 1)],
        np.vstack([off, sk.offsets]),
        [() if kind == "offset" else ROOT, *sk.channels],
        np.vstack([[1.0, 0.0, 0.0, 0.0], sk.rest_rotations]),
    )
    F = clip.n_frames
    rot = np.concatenate([np.tile([1.0, 0.0, 0.0, 0.0], (F, 1, 1)), clip.rotations], axis=1)
    tr = np.concatenate([np.zeros((F, 1, 3)), clip.translations], axis=1)
    if kind == "offset":  # a joint without channels stands at its offset; with them, at its values
        tr[:, 0] = off
        tr[:, 1 + top] -= off
    if kind == "moving":
        ground = tr[:, 1 + top].copy()
        ground[:, 1] = 0.0
        tr[:, 0] += ground
        tr[:, 1 + top] -= ground
    return clip.with_motion(rot, tr, skeleton=skel)


# --- frame rates -------------------------------------------------------------------------------


def at_rates(phrase: Callable[[float], Demo], rates: Iterable[float] = RATES) -> dict[float, Demo]:
    """The phrase at each rate (whole numbers of frames per second), made once at their
    least common multiple and kept every n-th frame there, so that frame k at rate r is the
    pose at time k / r exactly. (Made natively at each rate, a phrase's steps are rounded
    to whole frames: box_turn's 0.45 s beat is 13 frames at 30 fps, and its 30 and 60 fps
    takes drift apart by tens of centimetres.)"""
    rates = [float(r) for r in rates]
    if any(r != int(r) or r <= 0 for r in rates):
        raise ValueError(f"rates are whole frames per second, got {rates}")
    base = float(math.lcm(*(int(r) for r in rates)))
    full = phrase(base)
    out = {}
    for r in rates:
        n = int(base // r)
        c = full.clip
        clip = c.with_motion(c.rotations[::n].copy(), c.translations[::n].copy(), frame_time=1.0 / r)
        out[r] = Demo(clip, {j: m[::n].copy() for j, m in full.contacts.items()})
    return out


# --- hands -------------------------------------------------------------------------------------

FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")
# per finger: knuckle (cm from the wrist, the hand pointing +x), segment lengths, curl axis
_KNUCKLE = {
    "Thumb": (2.5, -1.0, 2.5),
    "Index": (8.5, 0.0, 2.4),
    "Middle": (8.8, 0.0, 0.7),
    "Ring": (8.4, 0.0, -1.0),
    "Pinky": (7.6, 0.0, -2.6),
}
_SEGMENTS = {
    "Thumb": (3.5, 3.0, 2.5, 2.0),
    "Index": (4.2, 2.5, 2.0, 1.8),
    "Middle": (4.6, 2.8, 2.1, 1.9),
    "Ring": (4.3, 2.6, 2.0, 1.8),
    "Pinky": (3.5, 2.1, 1.8, 1.6),
}
CURL_HZ = (3.1, 3.7, 4.3, 3.4, 2.8)  # per finger: captured fingers flutter at a few hertz
CURL_DEG = (12.0, 18.0, 20.0, 17.0, 14.0)  # amplitude of the curl wave at each finger joint
HAND_NAMES = {"Left": ("LeftHand", 1.0), "Right": ("RightHand", -1.0)}


def _hand_joints(side: str, sign: float):
    """(name, parent name, offset, channels) of one hand's fingers, parents first."""
    out: list[tuple[str, str, np.ndarray, tuple[str, ...]]] = []
    hand = HAND_NAMES[side][0]
    for f in FINGERS:
        k = np.array(_KNUCKLE[f])
        seg = _SEGMENTS[f]
        d = np.array([1.0, 0.0, 0.0]) if f != "Thumb" else np.array([0.6, -0.2, 0.77])
        d = d / np.linalg.norm(d)
        parent = hand
        for i in range(3):
            name = f"{hand}{f}{i + 1}"
            off = k if i == 0 else d * seg[i - 1]
            out.append((name, parent, off * [sign, 1.0, 1.0], ROT))
            parent = name
        out.append((f"{hand}{f}3_End", parent, d * seg[3] * [sign, 1.0, 1.0], ()))
    return out


def with_hands(clip: Clip, hz: Sequence[float] = CURL_HZ, deg: Sequence[float] = CURL_DEG) -> Clip:
    """The clip on a rig whose hands have five fingers of three joints each and an End Site
    (the hands' old children are replaced); the fingers curl in waves of `hz` per finger,
    `deg` degrees at each joint, the three joints of a finger a little out of phase. The
    body's joints keep their motion."""
    sk = clip.skeleton
    hands = {sk.index(h): (side, sign) for side, (h, sign) in HAND_NAMES.items()}
    drop: set[int] = set()
    for h in hands:
        for j in range(sk.n_joints):
            p = int(sk.parents[j])
            if p == h or p in drop:
                drop.add(j)
    keep = [j for j in range(sk.n_joints) if j not in drop]
    rows: list[tuple] = []  # name, parent name, offset, channels, old index (None: a finger)
    for j in keep:
        p = int(sk.parents[j])
        rows.append((sk.names[j], sk.names[p] if p >= 0 else None, sk.offsets[j], sk.channels[j], j))
        if j in hands:
            rows += [(*r, None) for r in _hand_joints(*hands[j])]
    names = [r[0] for r in rows]
    skel = Skeleton(
        names,
        np.array([-1 if r[1] is None else names.index(r[1]) for r in rows]),
        np.array([r[2] for r in rows], float) / clip.cm_per_unit,
        [r[3] for r in rows],
    )
    F = clip.n_frames
    t = np.arange(F) / clip.fps
    rot = np.tile([1.0, 0.0, 0.0, 0.0], (F, len(rows), 1))
    tr = np.tile(skel.offsets, (F, 1, 1))
    old = [r[4] for r in rows]
    for i, j in enumerate(old):
        if j is not None:
            rot[:, i] = clip.rotations[:, j]
            tr[:, i] = clip.translations[:, j]
    for i, name in enumerate(names):
        if old[i] is not None or name.endswith("_End"):
            continue
        side = "Left" if name.startswith("Left") else "Right"
        sign = HAND_NAMES[side][1]
        f = next(k for k, fn in enumerate(FINGERS) if fn in name)
        seg = int(name[-1]) - 1
        curl = np.radians(deg[f] * (1.0 + np.sin(2 * np.pi * hz[f] * t - 0.6 * seg + 1.3 * f)))
        axis = np.array([0.0, 0.0, -sign]) if f else np.array([0.0, -sign, 0.0])  # towards the palm
        rot[:, i] = quat.from_axis_angle(axis, curl)
    rot = quat.unroll(quat.normalize(rot), axis=0)
    return clip.with_motion(rot, tr, skeleton=skel)


# --- standing higher ---------------------------------------------------------------------------


def raised(clip: Clip, cm: float) -> Clip:
    """The clip standing `cm` higher: its motion root (core.motion_root) lifted, so that a
    static reference above it stays where it is."""
    j = motion_root(clip).joint
    if not clip.skeleton.has_translation(j):
        raise ValueError(f"{clip.skeleton.names[j]} has no position channels to raise")
    tr = clip.translations.copy()
    tr[:, j, 1] += cm / clip.cm_per_unit
    return clip.with_motion(clip.rotations, tr)


# --- files -------------------------------------------------------------------------------------


def named(clip: Clip, name: str) -> Clip:
    return replace(clip, name=name, notes=list(clip.notes))


def write(clips: Iterable[Clip], folder: Path) -> list[Path]:
    """Each clip as `folder/<clip name>.bvh`; the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for c in clips:
        p = folder / f"{c.name}.bvh"
        bvh.write(c, p)
        out.append(p)
    return out
