"""Filling a gap with a model: from a clip's own context frames and target frame to the
missing frames of its own joints, the model's canonical frame made and undone here."""

from __future__ import annotations

import numpy as np

from .. import motion_root, quat
from ..transition import mirror
from .model import Model, tokens
from .windows import canonical_frame, from_canonical, to_canonical


def fill(
    model: Model,
    context_rot: np.ndarray,
    context_tr: np.ndarray,
    target_rot: np.ndarray,
    target_tr: np.ndarray,
    n: int,
    baseline: tuple[np.ndarray, np.ndarray] | None = None,
    mirrored: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """The n frames between a context and a target, on the clip's skeleton (the model's):
    context local rotations (C', J, 4) and translations (C', J, 3), target (J, 4), (J, 3),
    or a batch of windows with a leading axis B. Returns (n, J, 4), (n, J, 3) (or with B).

    The model reads its last `sizes.context` context frames (fewer: the first is held
    before them). Joints it does not move keep what they have: End Sites their rest
    rotations, a reference chain above the hips and other joints' translations those of
    the last context frame, lerped to the target's.

    `baseline`: the gap's frames to start from instead of the interpolation, local
    rotations (n, J, 4) and translations (n, J, 3) (or with B), e.g. a searched piece
    placed between the two; the model moves them as it moves the interpolation.

    `mirrored` (on a left/right symmetric skeleton): the mean of the model's frames for
    the gap and, mirrored back, for its mirror image. The network is not symmetric (it
    trained on both), so its two guesses err differently: bench/learned.py, LAFAN1
    subject 4, L2P of the model alone 1.156 -> 1.126 at n = 30 and 1.658 -> 1.617 at 45."""
    sym = model.symmetry if mirrored else None
    if sym is None:
        return _fill(model, context_rot, context_tr, target_rot, target_tr, n, baseline)
    single = np.ndim(target_rot) == 2

    def with_mirror(a, flip):  # the windows, then their mirror images
        a = np.asarray(a, float)
        a = a[None] if single else a
        return np.concatenate([a, flip(a, sym)])

    R, V = mirror.rotations, mirror.vectors
    base = None if baseline is None else (with_mirror(baseline[0], R), with_mirror(baseline[1], V))
    cr, ct = with_mirror(context_rot, R), with_mirror(context_tr, V)
    r, t = _fill(model, cr, ct, with_mirror(target_rot, R), with_mirror(target_tr, V), n, base)
    B = len(cr) // 2
    r1, t1 = r[:B], t[:B]
    r2, t2 = mirror.rotations(r[B:], sym), mirror.vectors(t[B:], sym)
    r2 = np.where(np.sum(r1 * r2, axis=-1, keepdims=True) < 0, -r2, r2)
    r, t = quat.normalize(r1 + r2), 0.5 * (t1 + t2)
    return (r[0], t[0]) if single else (r, t)


def _fill(model: Model, context_rot, context_tr, target_rot, target_tr, n: int, baseline=None):
    """fill() of the window as it is (not mirrored)."""
    sizes = model.sizes
    if not 1 <= n <= sizes.max_missing:
        raise ValueError(
            f"{n} missing frames: the model fills 1 to {sizes.max_missing} ({sizes.max_missing / sizes.fps:g} s)"
        )
    single = np.ndim(target_rot) == 2
    cr, ct = np.asarray(context_rot, float), np.asarray(context_tr, float)
    tr_, tt = np.asarray(target_rot, float), np.asarray(target_tr, float)
    br: np.ndarray | None = None
    bt: np.ndarray | None = None
    if baseline is not None:
        br, bt = np.asarray(baseline[0], float), np.asarray(baseline[1], float)
        if br.shape[-3] != n:
            raise ValueError(f"a baseline of {br.shape[-3]} frames for a gap of {n}")
    if single:
        cr, ct, tr_, tt = cr[None], ct[None], tr_[None], tt[None]
        if br is not None and bt is not None:
            br, bt = br[None], bt[None]
    C = sizes.context
    if cr.shape[1] >= C:
        cr, ct = cr[:, -C:], ct[:, -C:]
    else:
        k = C - cr.shape[1]
        cr = np.concatenate([np.repeat(cr[:, :1], k, axis=1), cr], axis=1)
        ct = np.concatenate([np.repeat(ct[:, :1], k, axis=1), ct], axis=1)
    rig = model.rig
    sk = rig.skeleton
    mid_r = [] if br is None else [br]
    mid_t = [] if bt is None else [bt]
    rot = np.concatenate([cr, *mid_r, tr_[:, None]], axis=1)  # (B, C [+ n] + 1, J, 4)
    trn = np.concatenate([ct, *mid_t, tt[:, None]], axis=1)
    lr, lt = motion_root.lift_motion(sk, rot, trn)
    T = C + (n if br is not None else 0)  # the target's frame
    joints = rig.joints
    m = int(joints[0])
    r = quat.unroll(lr[:, :, joints], axis=1)
    p = lt[:, :, m]
    B = r.shape[0]
    yaw, origin = canonical_frame(rig, r[:, C - 1, 0], p[:, C - 1])
    r[:, :, 0], p = to_canonical(yaw, origin, r[:, :, 0], p)
    if br is None:  # the window with placeholders where the missing frames go
        wr = np.concatenate([r[:, :C], np.repeat(r[:, C - 1 : C], n, axis=1), r[:, C:]], axis=1)
        wp = np.concatenate([p[:, :C], np.repeat(p[:, C - 1 : C], n, axis=1), p[:, C:]], axis=1)
    else:
        wr, wp = r, p
    tok = tokens(wr, wp, n, sizes, model.pos_scale, baseline_given=br is not None)
    gap = slice(C, C + n)
    out = model.forward(tok.x, rows=gap)
    q, root = model.apply(out, tok.rot[:, gap], tok.root[:, gap])
    q[:, :, 0], root = from_canonical(yaw, origin, q[:, :, 0], root)
    # the lifted motion of every joint: the model's, the rest the baseline's (or the last
    # context frame's rotations and the translations lerped to the target's)
    if br is not None:
        out_r, out_t = lr[:, C:T].copy(), lt[:, C:T].copy()
    else:
        u = (np.arange(1, n + 1) / (n + 1))[None, :, None, None]
        out_r = np.repeat(lr[:, C - 1 : C], n, axis=1)
        out_t = lt[:, C - 1 : C] + (lt[:, T : T + 1] - lt[:, C - 1 : C]) * u
    ends = sk.end_sites
    out_r[:, :, ends] = sk.rest_rotations[ends]
    out_r[:, :, joints] = q
    out_t[:, :, m] = root
    ref = motion_root.reference_chain(sk)
    if ref:
        out_r, out_t = motion_root.lower_motion(
            sk, out_r.reshape(B * n, -1, 4), out_t.reshape(B * n, -1, 3), *_reference(rot, trn, ref, C, n)
        )
        out_r, out_t = out_r.reshape(B, n, -1, 4), out_t.reshape(B, n, -1, 3)
    if single:
        return out_r[0], out_t[0]
    return out_r, out_t


def _reference(rot, trn, ref, C, n):
    """The reference chain's local motion over the gap (B * n, R, .): the last context
    frame's, held."""
    B = rot.shape[0]
    rr = np.repeat(rot[:, C - 1 : C, ref], n, axis=1).reshape(B * n, len(ref), 4)
    rt = np.repeat(trn[:, C - 1 : C, ref], n, axis=1).reshape(B * n, len(ref), 3)
    return rr, rt
