"""Motion from one rig onto another by body-part directions (`seam retarget`).

Each mapped bone of the target turns, in world space, as the source's bone of the same
body part turns from its reference pose: Qt(f) = Ds(f) C Qt_ref, with Ds(f) = Qs(f)
Qs_ref^-1 the source bone's world turn and C the rotation that takes the target's bone
onto the source's in the two reference poses, so the target bone points where the
source's points. The reference poses are the rigs' rest poses, compared, not assumed:
a T-pose arm against an A-pose one, a rig lying along x (LAFAN1's rest) against one
standing, all come out in C.

C is made from two directions per bone. For the hips, the spine, the neck and the head:
the bone (to the next mapped bone up; for the head, the neck's) and the body's width (the
thighs for the hips and the spine, the upper arms above them), so the body faces where
the source faces whatever the rest poses. For a limb bone: the bone alone (the shortest
turn): the next bone's direction is set by that bone, and a limb's twist carries no
mapped joint.

Unmapped joints of the target keep its rest pose, unless the source has a joint of the
same name under a parent of the same name (fingers of two CMU-named rigs, and every joint
of the same rig: retargeting onto the clip's own rig is the identity). The hips travel as
the source's, scaled once by the ratio of leg lengths (thigh to ankle); the joints above
them (a static reference joint) stay at rest. Then the feet are put on the floor (one
height offset, the median over the planted frames) and the source's planted contacts
are held (core.ik.lock on the source's contacts, each foot on the straight path between
where it lands and where it lifts).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import contact, fk, ik, quat
from .clip import Clip
from .footslide import foot_slide
from .parts import ARM, LEG, SIDES, Parts, of_clip
from .skeleton import Skeleton

_CENTRE_UP = ("spine", "chest", "upperChest", "neck", "head")
_BODY = ("hips", "spine", "chest", "upperChest", "neck", "head")


@dataclass
class Plan:
    """What retargeting from one rig to another needs, made once per pair of rigs."""

    source: Skeleton
    target: Skeleton
    sparts: Parts
    tparts: Parts
    scale: float  # target leg length / source leg length, both in cm
    bones: dict[int, tuple[int, np.ndarray]]  # target joint -> (source joint, C (4,))
    copied: dict[int, int]  # target joint -> same-named source joint (also in bones)
    s_ref: np.ndarray  # (Js, 4) source world rotations at its reference pose
    t_ref: np.ndarray  # (Jt, 4) target world rotations at its reference pose
    s_hips: int
    t_hips: int
    t_carrier: int  # the target joint whose translation carries the hips' travel
    cm_s: float
    cm_t: float
    same_rig: bool = False
    between: dict[int, tuple[int, int, float]] = field(default_factory=dict)
    _levels: list | None = field(default=None, repr=False)


@dataclass
class Report:
    """What `seam retarget --json` says."""

    parts: dict[str, tuple[str, str]]  # bone -> (source joint, target joint)
    scale: float
    floor_offset_cm: float
    source_slide_cm_s: float
    target_slide_cm_s: float  # after the lock, in the target's cm, divided by the scale
    contact_error_cm: float  # p95 distance of planted target feet from their held paths
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {
            "map": {b: {"source": s, "target": t} for b, (s, t) in self.parts.items()},
            "scale": self.scale,
            "floor_offset_cm": self.floor_offset_cm,
            "source_slide_cm_s": self.source_slide_cm_s,
            "target_slide_cm_s": self.target_slide_cm_s,
            "contact_error_cm": self.contact_error_cm,
            "notes": list(self.notes),
        }


def _same_rig(a: Skeleton, b: Skeleton) -> bool:
    return (
        a.names == b.names
        and np.array_equal(a.parents, b.parents)
        and np.allclose(a.offsets, b.offsets, rtol=0, atol=1e-9 * max(1.0, float(np.abs(a.offsets).max(initial=0))))
        and np.allclose(a.rest_rotations, b.rest_rotations)
    )


def _tips(bone: str) -> tuple[str, ...]:
    """The bones whose joints may end `bone`, nearest first."""
    if bone in _BODY:
        return _CENTRE_UP if bone == "hips" else _CENTRE_UP[_CENTRE_UP.index(bone) + 1 :]
    side = next(s for s in SIDES if bone.startswith(s))
    chain = LEG if bone[len(side) :] in LEG else ARM
    return tuple(side + b for b in chain[chain.index(bone[len(side) :]) + 1 :])


def _before(bone: str) -> tuple[str, ...]:
    """The bones above `bone` on its chain, nearest first (the head's: the neck, ...)."""
    if bone in _BODY:
        return _BODY[: _BODY.index(bone)][::-1]
    side = next(s for s in SIDES if bone.startswith(s))
    chain = LEG if bone[len(side) :] in LEG else ARM
    return tuple(side + b for b in chain[: chain.index(bone[len(side) :])][::-1]) + ("hips",)


def _own_tip(sk: Skeleton, j: int, pos: np.ndarray) -> np.ndarray | None:
    """A foot's own tip where neither rig maps its toes: its child farthest from it."""
    kids = sk.children(j)
    if not kids:
        return None
    d = max((pos[c] - pos[j] for c in kids), key=lambda v: float(np.linalg.norm(v)))
    return d if np.linalg.norm(d) > 0 else None


def _directions(sp: Parts, tp: Parts, bone: str, s_pos, t_pos) -> tuple[np.ndarray, np.ndarray] | None:
    """The bone's direction in each rig's pose: to the first bone up its chain that both
    rigs map at a distance (CMU's LowerBack sits on its Hips: the hips end at the next);
    a foot without mapped toes to its own tip; the head, a hand, the toes along the bone
    that comes into them."""
    js, jt = sp.joints[bone], tp.joints[bone]

    def both(b: str) -> tuple[np.ndarray, np.ndarray] | None:
        if b not in sp.joints or b not in tp.joints:
            return None
        ds, dt = s_pos[sp.joints[b]] - s_pos[js], t_pos[tp.joints[b]] - t_pos[jt]
        return (ds, dt) if np.linalg.norm(ds) > 0 and np.linalg.norm(dt) > 0 else None

    for b in _tips(bone):
        hit = both(b)
        if hit is not None:
            return hit
    if bone.endswith("Foot"):
        ds, dt = _own_tip(sp.skeleton, js, s_pos), _own_tip(tp.skeleton, jt, t_pos)
        if ds is not None and dt is not None:
            return ds, dt
    for b in _before(bone):
        hit = both(b)
        if hit is not None:
            return -hit[0], -hit[1]
    return None


def _width(parts: Parts, bone: str, pos: np.ndarray) -> np.ndarray:
    if bone in ("hips", "spine") or "leftUpperArm" not in parts.joints:
        a, b = parts.joints["leftUpperLeg"], parts.joints["rightUpperLeg"]
    else:
        a, b = parts.joints["leftUpperArm"], parts.joints["rightUpperArm"]
    return pos[a] - pos[b]


def _body_axes(parts: Parts, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The body's up (hips to the neck, or the head) and the way it faces (width x up) in a pose."""
    top = parts.joints.get("neck", parts.joints["head"])
    up = pos[top] - pos[parts.joints["hips"]]
    up = up / np.linalg.norm(up)
    width = _width(parts, "hips", pos)
    fwd = np.cross(width, up)
    return up, fwd / np.linalg.norm(fwd)


def _cos(a: np.ndarray, b: np.ndarray) -> float:
    """|cos| of the angle between two directions."""
    return float(abs(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))


def _frame(primary: np.ndarray, secondary: np.ndarray) -> np.ndarray:
    """An orthonormal frame (3, 3), columns: primary, secondary's part across it, their cross."""
    x = primary / np.linalg.norm(primary)
    y = secondary - np.dot(secondary, x) * x
    y = y / np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)], axis=1)


_SPINE = ("spine", "chest", "upperChest")


def paired(sparts: Parts, tparts: Parts) -> Parts:
    """The source's map with its spine chain renamed onto the target's: the lowest joint to
    the lowest, the top (where the neck and the clavicles hang) to the top, so a rig of two
    spine joints meets one of three at both ends; a target's spine joint in between that
    the source lacks is turned part-way between its neighbours (see motion)."""
    s_sp = [b for b in _SPINE if b in sparts.joints]
    t_sp = [b for b in _SPINE if b in tparts.joints]
    if s_sp == t_sp or not s_sp or not t_sp:
        return sparts
    joints = {b: j for b, j in sparts.joints.items() if b not in _SPINE}
    how = {b: h for b, h in sparts.how.items() if b not in _SPINE}
    pairs = [(t_sp[-1], s_sp[-1])] if len(t_sp) == 1 or len(s_sp) == 1 else [(t_sp[0], s_sp[0]), (t_sp[-1], s_sp[-1])]
    for tb, sb in pairs:
        joints[tb] = sparts.joints[sb]
        how[tb] = sparts.how.get(sb, "")
    return Parts(sparts.skeleton, joints, how)


def _between(tparts: Parts, sparts: Parts, t_rest: np.ndarray) -> dict[int, tuple[int, int, float]]:
    """The target's joints on the way from the hips to the head that the source has no
    bone for (a spine joint it lacks, CMU's Neck1, Mixamo's Spine2 between the chest and
    the upper chest), between two it has: joint -> (the mapped joint below, the one above,
    how far up between them by rest length)."""
    sk = tparts.skeleton
    both = {tparts.joints[b] for b in _BODY if b in tparts.joints and b in sparts.joints}
    path = sk.chain(tparts.joints["head"], tparts.joints["hips"])
    along = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(t_rest[path], axis=0), axis=1))]
    out = {}
    for i, j in enumerate(path):
        if j in both or not sk.has_rotation(j):
            continue
        lo = next((k for k in range(i - 1, -1, -1) if path[k] in both), None)
        hi = next((k for k in range(i + 1, len(path)) if path[k] in both), None)
        if lo is None or hi is None:
            continue
        span = along[hi] - along[lo]
        out[j] = (path[lo], path[hi], float((along[i] - along[lo]) / span) if span > 0 else 0.5)
    return out


def plan(source: Skeleton, target: Skeleton, sparts: Parts, tparts: Parts, cm_s: float, cm_t: float) -> Plan:
    """The retarget from `source` to `target` given both maps and their cm per unit."""
    same = _same_rig(source, target) and cm_s == cm_t
    sparts = paired(sparts, tparts)
    s_rest = fk.rest_positions(source)
    t_rest = fk.rest_positions(target)
    s_ref = fk.forward(source, source.rest_rotations, source.offsets)[0]
    t_ref = fk.forward(target, target.rest_rotations, target.offsets)[0]
    bones: dict[int, tuple[int, np.ndarray]] = {}
    body_s, body_t = _body_axes(sparts, s_rest), _body_axes(tparts, t_rest)
    for bone, tj in tparts.joints.items():
        sj = sparts.joints.get(bone)
        if sj is None:
            continue
        if same:
            bones[tj] = (sj, quat.identity())
            continue
        dirs = _directions(sparts, tparts, bone, s_rest, t_rest)
        if dirs is None:
            bones[tj] = (sj, quat.identity())
            continue
        ds, dt = dirs
        if bone in _BODY:
            fs, ft = _frame(ds, _width(sparts, bone, s_rest)), _frame(dt, _width(tparts, bone, t_rest))
        else:  # a limb's twist: against the way the body faces, else its up, else its width
            ws_, wt_ = _width(sparts, "hips", s_rest), _width(tparts, "hips", t_rest)
            axes = ((body_s[1], body_t[1]), (body_s[0], body_t[0]), (ws_, wt_))
            a_s, a_t = next(
                ((x, y) for x, y in axes if max(_cos(ds, x), _cos(dt, y)) < 0.8),
                min(axes, key=lambda xy: max(_cos(ds, xy[0]), _cos(dt, xy[1]))),
            )
            fs, ft = _frame(ds, a_s), _frame(dt, a_t)
        c = quat.from_matrix(fs @ ft.T)
        bones[tj] = (sj, quat.normalize(c))
    # a joint both rigs have by name under a parent of the same name (fingers of two
    # CMU-named rigs) turns as the source's, through the rest difference of the nearest
    # mapped bone above it; the other joints between the hips and the head that the source
    # has no bone for turn part-way between their mapped neighbours
    s_index = {n: i for i, n in enumerate(source.names)}
    copied = {}
    for tj, name in enumerate(target.names):
        if tj in bones or not target.has_rotation(tj):
            continue
        sj = s_index.get(name)
        if sj is None or not source.has_rotation(sj):
            continue
        tp, sp_ = int(target.parents[tj]), int(source.parents[sj])
        if (tp < 0) != (sp_ < 0) or (tp >= 0 and target.names[tp] != source.names[sp_]):
            continue
        above = next((a for a in target.chain(tj)[::-1][1:] if a in bones), None)
        bones[tj] = (sj, bones[above][1] if above is not None else quat.identity())
        copied[tj] = sj
    between = {} if same else {j: v for j, v in _between(tparts, sparts, t_rest).items() if j not in copied}
    t_hips = tparts.joints["hips"]
    carrier = next((j for j in target.chain(t_hips)[::-1] if target.has_translation(j)), target.chain(t_hips)[0])
    scale = 1.0 if same else (tparts.leg_length(t_rest) * cm_t) / (sparts.leg_length(s_rest) * cm_s)
    return Plan(
        source, target, sparts, tparts, scale, bones, copied, s_ref, t_ref,
        sparts.joints["hips"], t_hips, int(carrier), cm_s, cm_t, same, between,
    )  # fmt: skip


def _levels(p: Plan) -> list[tuple]:
    """Per depth level of the target: (mapped joints, their parents, their source joints,
    their constants K = s_ref^-1 C t_ref (k, 4, 1)), (resting joints, their parents, rest
    rotations (k, 4, 1)), the joints turned part-way. A parent is -1 at a root."""
    if p._levels is not None:
        return p._levels
    tsk = p.target
    out = []
    for level in tsk.levels:
        m = [int(j) for j in level if int(j) in p.bones]
        r = [int(j) for j in level if int(j) not in p.bones and int(j) not in p.between]
        b = [int(j) for j in level if int(j) in p.between]
        k = np.array([quat.mul(quat.inv_mul(p.s_ref[p.bones[j][0]], p.bones[j][1]), p.t_ref[j]) for j in m]).reshape(
            -1, 4, 1
        )
        out.append(
            (
                (np.array(m, int), tsk.parents[m], np.array([p.bones[j][0] for j in m], int), k),
                (np.array(r, int), tsk.parents[r], tsk.rest_rotations[r].reshape(-1, 4, 1)),
                b,
            )
        )
    p._levels = out
    return out


_CONJ = np.array([1.0, -1.0, -1.0, -1.0])[None, :, None]


def _under(wr: np.ndarray, parents: np.ndarray, q: np.ndarray) -> np.ndarray:
    """World rotations of joints turned `q` (k, 4, n or 1) under their parents' (-1: roots)."""
    q = np.broadcast_to(q, (len(parents), 4, wr.shape[-1]))
    out = np.array(q)
    has = parents >= 0
    if has.any():
        out[has] = fk._mul_cm(wr[parents[has]], q[has])
    return out


def _local(wr: np.ndarray, parents: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Local rotations of joints of world rotation w under their parents' (-1: roots)."""
    out = w.copy()
    has = parents >= 0
    if has.any():
        out[has] = fk._mul_cm(wr[parents[has]] * _CONJ, w[has])
    return out


def motion(p: Plan, rotations: np.ndarray, translations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The target's local motion (F, Jt, 4), (F, Jt, 3) for the source's (F, Js, 4/3):
    vectorised over frames, in blocks of frames laid out component-major (as fk.forward),
    one step per depth level of each rig; only the source's world rotations are made."""
    tsk = p.target
    F = rotations.shape[0]
    Jt = tsk.n_joints
    if p.same_rig:
        return rotations.copy(), translations.copy()
    splan = fk._plan_for(p.source, tuple(sorted({sj for sj, _ in p.bones.values()})))
    levels = _levels(p)
    lrot = np.empty((F, Jt, 4))
    t_chain = tsk.chain(p.t_hips)
    kp = int(tsk.parents[p.t_carrier])
    carrier_parent = np.empty((F, 4)) if kp >= 0 else None
    above = np.empty((F, len(t_chain) - 1, 4))  # world rotations of the joints above the hips
    for f0 in range(0, F, 1024):
        f1 = min(F, f0 + 1024)
        R = rotations[f0:f1].transpose(1, 2, 0).copy()
        S = np.empty_like(R)
        for level, par in splan:
            S[level] = R[level] if par is None else fk._mul_cm(S[par], R[level])
        n = f1 - f0
        WR = np.empty((Jt, 4, n))
        LR = np.empty((Jt, 4, n))
        for (mj, _mp, ms, mk), _, _ in levels:  # a mapped joint's world turn needs no parent
            if len(mj):
                WR[mj] = fk._mul_cm(S[ms], mk)
        for (mj, mp, _ms, _mk), (rj, rp, rq), bj in levels:
            for j in bj:  # part-way between the mapped joints below and above it
                lo, hi, t = p.between[j]
                WR[j] = quat.slerp(WR[lo].T, WR[hi].T, t).T
                LR[j] = _local(WR, tsk.parents[[j]], WR[[j]])[0]
            if len(mj):
                LR[mj] = _local(WR, mp, WR[mj])
            if len(rj):
                LR[rj] = rq
                WR[rj] = _under(WR, rp, rq)
        lrot[f0:f1] = LR.transpose(2, 0, 1)
        above[f0:f1] = WR[t_chain[:-1]].transpose(2, 0, 1)
        if carrier_parent is not None:
            carrier_parent[f0:f1] = WR[kp].T
    ltr = np.empty((F, Jt, 3))
    ltr[:] = tsk.offsets
    for tj, sj in p.copied.items():  # same-named joints keep their own translation channels
        if tsk.has_translation(tj) and p.source.has_translation(sj) and tj != p.t_carrier:
            ltr[:, tj] = translations[:, sj] * (p.cm_s / p.cm_t) * p.scale
    # the hips travel as the source's, scaled once; the carrier's translation puts them there
    want = fk.joint_path_of(p.source, rotations, translations, p.s_hips) * (p.cm_s * p.scale / p.cm_t)
    have = ltr[:, t_chain[0]].copy()
    for i, j in enumerate(t_chain[1:]):
        have += quat.mul_vec(above[:, i], ltr[:, j])
    delta = want - have
    if carrier_parent is not None:
        delta = quat.mul_vec(quat.inv(carrier_parent), delta)
    ltr[:, p.t_carrier] += delta
    return lrot, ltr


def _contacts_of(clip: Clip, parts: Parts, pos: np.ndarray) -> contact.Contacts:
    limbs = contact.Limbs()
    for s, key in (("L", "left"), ("R", "right")):
        limbs.foot[s] = parts.joints[key + "Foot"]
        toe = parts.joints.get(key + "Toes")
        if toe is not None:
            limbs.toe[s] = toe
    return contact.detect(clip, ("foot", "toe"), positions=pos, limbs=limbs)


def _on_target(c: contact.Contacts, tparts: Parts, ratio: float) -> contact.Contacts:
    """The source's contacts as contacts of the target's joints (the parts both have),
    their ground levels scaled by `ratio` (source units -> target units)."""
    keep, joints = [], []
    for k in range(len(c.joints)):
        key = _bone_of_contact(c, k)
        if key in tparts.joints:
            keep.append(k)
            joints.append(tparts.joints[key])
    keep_a = np.array(keep, int)
    return contact.Contacts(
        np.array(joints, int), [c.parts[k] for k in keep], [c.sides[k] for k in keep],
        c.mask[:, keep_a], c.ground[keep_a] * ratio, c.floor * ratio,
    )  # fmt: skip


def _subtree(sk: Skeleton, j: int) -> list[int]:
    return [k for k in range(j, sk.n_joints) if j in sk.chain(k)]


def _bone_of_contact(c: contact.Contacts, k: int) -> str:
    return ("left" if c.sides[k] == "L" else "right") + ("Foot" if c.parts[k] == "foot" else "Toes")


def retarget(
    source: Clip,
    target_rig: Clip,
    sparts: Parts | None = None,
    tparts: Parts | None = None,
    hold_feet: bool = True,
) -> tuple[Clip, Report]:
    """`source`'s motion on `target_rig`'s skeleton (its frames are not used, only its
    skeleton, units and, for the checks of its map, its most upright frame)."""
    sparts = sparts or of_clip(source)
    tparts = tparts or of_clip(target_rig)
    p = plan(source.skeleton, target_rig.skeleton, sparts, tparts, source.cm_per_unit, target_rig.cm_per_unit)
    rot, tr = motion(p, source.rotations, source.translations)
    out = Clip(
        target_rig.skeleton, rot, tr, source.frame_time,
        name=source.name, source=None, format="bvh", unit=target_rig.unit,
        meters_per_unit=target_rig.meters_per_unit,
        notes=[f"retargeted from {source.name or 'a clip'} ({len(p.bones)} bones mapped, scale {p.scale:.3f})"],
    )  # fmt: skip
    parts_table = {
        b: (source.skeleton.names[sparts.joints[b]], target_rig.skeleton.names[j])
        for b, j in tparts.joints.items()
        if b in sparts.joints
    }
    spos = fk.positions(source)
    scontacts = _contacts_of(source, sparts, spos)
    s_slide = foot_slide(source, scontacts, spos).skating_cm_s
    if p.same_rig or not hold_feet or not len(scontacts.joints):
        return out, Report(parts_table, p.scale, 0.0, s_slide, s_slide, 0.0)
    ratio = p.cm_s * p.scale / p.cm_t
    tcontacts = _on_target(scontacts, tparts, ratio)
    tpos = fk.positions(out)
    # feet on the floor: one height offset, so that while a foot is planted its lowest point
    # (a sole's End Site, the toes) stands as high above the floor as the source's does
    diffs = []
    for side, key in (("L", "left"), ("R", "right")):
        down = np.zeros(out.n_frames, bool)
        for k in range(len(scontacts.joints)):
            if scontacts.sides[k] == side:
                down |= scontacts.mask[:, k]
        if not down.any():
            continue
        s_low = spos[down][:, _subtree(source.skeleton, sparts.joints[key + "Foot"]), 1].min(axis=1)
        t_low = tpos[down][:, _subtree(out.skeleton, tparts.joints[key + "Foot"]), 1].min(axis=1)
        diffs.append((s_low - scontacts.floor) * (p.cm_s / p.cm_t) - (t_low - scontacts.floor * ratio))
    offset = float(np.median(np.concatenate(diffs))) if diffs else 0.0
    if offset:
        tr = out.translations.copy()
        up = np.array([0.0, offset, 0.0])
        k = p.t_carrier
        kp = int(out.skeleton.parents[k])
        if kp >= 0:
            wr = fk.forward(out.skeleton, out.rotations, out.translations, [kp])[0][:, kp]
            tr[:, k] += quat.mul_vec(quat.inv(wr), np.broadcast_to(up, (out.n_frames, 3)))
        else:
            tr[:, k] += up
        out = out.with_motion(out.rotations, tr)
        tpos = fk.positions(out)
    for k, j in enumerate(tcontacts.joints):  # each held joint's height when down, measured
        if tcontacts.mask[:, k].any():
            tcontacts.ground[k] = np.percentile(tpos[tcontacts.mask[:, k], j, 1], 5)
    # each planted foot moves as the source's does over the contact (scaled), from where
    # the target's is at the contact's middle frame: no more slide than the source's own
    # and at the height the source's is above its floor (not scaled: feet do not grow with
    # legs), plus how much higher the target's joint stands above its own sole than the
    # source's does (the median over the contact joint's planted frames)
    k_of = {int(j): k for k, j in enumerate(scontacts.joints)}
    held: dict[int, tuple[list[np.ndarray], list[np.ndarray]]] = {}
    u = p.cm_s / p.cm_t
    lows = {}
    for key in SIDES:
        lows[key[0].upper()] = (
            spos[:, _subtree(source.skeleton, sparts.joints[key + "Foot"]), 1].min(axis=1),
            tpos[:, _subtree(out.skeleton, tparts.joints[key + "Foot"]), 1].min(axis=1),
        )
    floor_t = scontacts.floor * ratio
    for kt, tj in enumerate(tcontacts.joints):
        sj = sparts.joints[_bone_of_contact(tcontacts, kt)]
        ks = k_of[int(sj)]
        s_low, t_low = lows[tcontacts.sides[kt]]
        down = scontacts.mask[:, ks]
        if not down.any():
            continue
        c = float(np.median((tpos[down, tj, 1] - t_low[down]) - (spos[down, sj, 1] - s_low[down]) * u))
        for a, b in scontacts.intervals(ks):
            m = (a + b - 1) // 2
            path = tpos[m, tj] + ratio * (spos[a:b, sj] - spos[m, sj])
            path[:, 1] = floor_t + (spos[a:b, sj, 1] - scontacts.floor) * u + c
            f, t = held.setdefault(int(tj), ([], []))
            f.append(np.arange(a, b))
            t.append(path)
    targets = {j: (np.concatenate(f), np.concatenate(t)) for j, (f, t) in held.items()}
    # the ankles by the legs; each foot then turns back to the world rotation the
    # retarget gave it, so the toes roll as the source's do (a toe held on its own path
    # would fight the ankle wherever the two rigs' feet differ in length)
    toes = {tparts.joints[s + "Toes"] for s in SIDES if s + "Toes" in tparts.joints}
    feet_t = {j: v for j, v in targets.items() if j not in toes}
    if feet_t:
        feet = [tparts.joints[s + "Foot"] for s in SIDES]
        before = fk.forward(out.skeleton, out.rotations, out.translations, feet)[0]
        out, _ = ik.lock(out, feet_t)
        after = fk.forward(out.skeleton, out.rotations, out.translations, feet)[0]
        rot = out.rotations.copy()
        for j in feet:
            pj = int(out.skeleton.parents[j])
            rot[:, j] = (
                quat.inv_mul(quat.mul_inv(after[:, j], out.rotations[:, j]), before[:, j]) if pj >= 0 else before[:, j]
            )
        out = out.with_motion(rot, out.translations)
    # then the toes, by turning the feet alone: the ankles stay where they were held
    toes_t = {j: v for j, v in targets.items() if j in toes}
    if toes_t:
        out, _ = ik.lock(out, toes_t, chain_length=2)
    if targets:
        tpos = fk.positions(out)
    err = [np.linalg.norm(tpos[f, j] - t, axis=1) for j, (f, t) in targets.items()]
    cerr = float(np.percentile(np.concatenate(err), 95)) * p.cm_t if err else 0.0
    t_slide = foot_slide(out, tcontacts, tpos).skating_cm_s / p.scale
    return out, Report(parts_table, p.scale, offset * p.cm_t, s_slide, t_slide, cerr)
