"""A model on the in-betweening protocol's windows (core.transition.protocol): the gap of
each window filled, and its L2P (core.transition.metrics), for the training's learning
curve and the bench."""

from __future__ import annotations

import numpy as np

from ..transition import metrics, protocol
from .infill import fill
from .model import Model

CHUNK = 256  # windows filled at once


def windows(clips, fps: float, context: int) -> protocol.Windows:
    """The protocol's windows of clips (65 frames every 40 at 30 fps, in seconds at other
    rates) with `context` context frames."""
    k = fps / 30.0
    window, offset = max(context + 3, int(round(protocol.WINDOW * k))), max(1, int(round(protocol.OFFSET * k)))
    return protocol.join([protocol.windows(c, window, offset, context) for c in clips])


def body_joints(skeleton) -> list[int]:
    """The joints the protocol measures: all but the End Sites."""
    ends = set(int(e) for e in skeleton.end_sites)
    return [j for j in range(skeleton.n_joints) if j not in ends]


def position_std(group, context: int) -> np.ndarray:
    """Per-coordinate spread (J', 3) of global positions over the protocol's windows of a
    group's own clips (not their mirrors): what L2P divides by."""
    sk = group.skeleton
    clips = [group.clip(i) for i, e in enumerate(group.entries) if not e.mirrored]
    ws = windows(clips, group.fps, context)
    _, p = protocol.global_motion(sk, ws.rotations, ws.translations, body_joints(sk))
    return p.reshape(-1, p.shape[-2], 3).std(axis=0)


def filled(
    model: Model, ws: protocol.Windows, n: int, baseline: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The windows with frames C .. C + n - 1 filled by the model (C: its context), from
    the interpolation or from `baseline`'s frames (B, n, J, 4), (B, n, J, 3)."""
    C = model.sizes.context
    rot, tr = ws.rotations.copy(), ws.translations.copy()
    for a in range(0, len(ws), CHUNK):
        b = min(len(ws), a + CHUNK)
        base = None if baseline is None else (baseline[0][a:b], baseline[1][a:b])
        r, t = fill(model, rot[a:b, :C], tr[a:b, :C], rot[a:b, C + n], tr[a:b, C + n], n, baseline=base)
        rot[a:b, C : C + n], tr[a:b, C : C + n] = r, t
    return rot, tr


def l2p(model: Model, ws: protocol.Windows, n: int, std: np.ndarray, interpolation: bool = False) -> float:
    """L2P of the model's frames over the windows' gaps of n frames (or interpolation's)."""
    sk = model.rig.skeleton
    C = model.sizes.context
    joints = body_joints(sk)
    if interpolation:
        rot, tr = ws.rotations.copy(), ws.translations.copy()
        rot[:, C : C + n], tr[:, C : C + n] = protocol.interpolation(ws.rotations, ws.translations, n, C)
    else:
        rot, tr = filled(model, ws, n)
    sl = slice(C, C + n)
    _, gp = protocol.global_motion(sk, ws.rotations[:, : C + n + 1], ws.translations[:, : C + n + 1], joints)
    _, pp = protocol.global_motion(sk, rot[:, : C + n + 1], tr[:, : C + n + 1], joints)
    return metrics.l2p(pp[:, sl], gp[:, sl], std)
