"""How good generated frames are, as the in-betweening benchmark measures them (Harvey et
al. 2020, "Robust motion in-betweening", the LAFAN1 protocol), and the foot skate of the
motion-synthesis literature. One definition of each, used by bench/transition.py and the
tests.

All take batches: windows (B, T, J, .) of the generated frames only.
  L2Q   mean over windows and frames of the L2 norm of global-quaternion differences (all
        joints and components at once); quaternions sign-continuous along time.
  L2P   the same on global positions divided by a per-coordinate standard deviation; a
        coordinate that never moves in the data (std 0: a static reference joint above
        the hips) has no spread to measure an error in, and is left out.
  NPSS  normalised power spectrum similarity (Gopalakrishnan et al. 2019): per channel of
        the global quaternions, the power spectrum over time (of the real part of the
        Fourier transform, as the benchmark's code has it), normalised to sum 1; the earth
        mover's distance between the cumulative spectra of prediction and ground truth,
        averaged over channels weighted by the ground truth's power.
  skate mean over the feet and frames of the horizontal step (cm/frame) times
        clamp(2 - 2^(h / 2.5 cm), 0, 1), h the joint's height above its ground level;
        skate_per_frame the same, frame by frame (the editor's curve).
  jump  a frame's largest joint acceleration, |p[t+1] - 2 p[t] + p[t-1]| (cm/frame^2):
        how much a joint's velocity jumps there (a pop).
"""

from __future__ import annotations

import numpy as np

from ..footslide import SKATE_HEIGHT_CM


def l2q(pred: np.ndarray, gt: np.ndarray) -> float:
    return float(np.mean(np.sqrt(np.sum((pred - gt) ** 2, axis=(-2, -1)))))


def l2p(pred: np.ndarray, gt: np.ndarray, std: np.ndarray) -> float:
    """pred, gt (B, T, J, 3); std (J, 3)."""
    std = np.asarray(std, float)
    moves = std > 1e-9
    scaled = np.where(moves, (pred - gt) / np.where(moves, std, 1.0), 0.0)
    return float(np.mean(np.sqrt(np.sum(scaled**2, axis=(-2, -1)))))


def npss(pred: np.ndarray, gt: np.ndarray) -> float:
    """pred, gt (B, T, J, 4) global quaternions (any trailing channel shape)."""
    B, T = gt.shape[:2]
    p = pred.reshape(B, T, -1)
    g = gt.reshape(B, T, -1)
    gp = np.real(np.fft.fft(g, axis=1)) ** 2
    pp = np.real(np.fft.fft(p, axis=1)) ** 2
    g_total = gp.sum(axis=1)
    p_total = pp.sum(axis=1)
    gcdf = np.cumsum(gp / np.maximum(g_total[:, None], 1e-300), axis=1)
    pcdf = np.cumsum(pp / np.maximum(p_total[:, None], 1e-300), axis=1)
    emd = np.abs(pcdf - gcdf).sum(axis=1)
    if not g_total.sum() > 0:
        return 0.0
    return float(np.average(emd, weights=g_total))


def skate_weight(height_cm: np.ndarray) -> np.ndarray:
    return np.clip(2.0 - 2.0 ** (height_cm / SKATE_HEIGHT_CM), 0.0, 1.0)


def skate(
    positions_cm: np.ndarray, feet: list[int], ground_cm: np.ndarray, previous_cm: np.ndarray | None = None
) -> float:
    """Foot skate (cm/frame) of frames (B, T, J, 3): each frame's horizontal step from the
    frame before (from `previous_cm` (B, J, 3) for the first), weighted by its height."""
    p = positions_cm[..., feet, :]
    if previous_cm is not None:
        prev = np.concatenate([previous_cm[:, None][..., feet, :], p[:, :-1]], axis=1)
    else:
        prev, p = p[:, :-1], p[:, 1:]
    step = np.hypot(p[..., 0] - prev[..., 0], p[..., 2] - prev[..., 2])
    h = p[..., 1] - np.asarray(ground_cm)
    return float(np.mean(step * skate_weight(h)))


def skate_per_frame(positions_cm: np.ndarray, feet: list[int], ground_cm: np.ndarray) -> np.ndarray:
    """Foot skate (F,) of one clip's frames (F, J, 3): frame t's mean over the feet of its
    height-weighted horizontal step from frame t - 1 (0 at the first frame)."""
    p = positions_cm[:, feet]
    step = np.hypot(*(p[1:] - p[:-1])[..., [0, 2]].transpose(2, 0, 1))
    h = p[1:, :, 1] - np.asarray(ground_cm)
    return np.r_[0.0, np.mean(step * skate_weight(h), axis=1)]


def acceleration(positions_cm: np.ndarray) -> np.ndarray:
    """The largest joint acceleration (F,) at each frame of (F, J, 3), cm/frame^2 (0 at
    the first and last frames)."""
    out = np.zeros(len(positions_cm))
    if len(positions_cm) >= 3:
        p = positions_cm
        out[1:-1] = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max(axis=1)
    return out


def peak_acceleration(positions_cm: np.ndarray) -> np.ndarray:
    """Each joint's largest acceleration (J,) over frames (F, J, 3), cm/frame^2 (0 for fewer
    than 3 frames)."""
    if len(positions_cm) < 3:
        return np.zeros(positions_cm.shape[1])
    p = positions_cm
    return np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max(axis=0)


def pop_ratios(
    joined_cm: np.ndarray, first: int, length: int, a_cm: np.ndarray, b_cm: np.ndarray, body=None, peaks=None
) -> np.ndarray:
    """How much each joint pops (J,) in a join: its largest acceleration over the transition
    (frames first..first + length - 1 of `joined_cm`, (F, J, 3) in cm) and one frame either
    side, divided by the larger of its peaks in A's and B's frames (`a_cm`, `b_cm`); a
    joint's peak is taken as at least half the median joint's, so that a joint that barely
    moves is held to the body's scale. Joints not in `body` (the reference chain above the
    body: core.motion_root) are 0. A ratio above POP is a pop. `peaks`: A's and B's
    peak_acceleration, where already known."""
    J = joined_cm.shape[1]
    lo, hi = max(first - 1, 1), min(first + length, len(joined_cm) - 2)
    out = np.zeros(J)
    if hi < lo:
        return out
    p = joined_cm[lo - 1 : hi + 2]
    trans = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1).max(axis=0)
    pa, pb = peaks if peaks is not None else (peak_acceleration(a_cm), peak_acceleration(b_cm))
    src = np.maximum(pa, pb)
    keep = np.ones(J, bool) if body is None else np.isin(np.arange(J), body)
    floor = 0.5 * float(np.median(src[keep])) if keep.any() else 0.0
    out[keep] = trans[keep] / np.maximum(np.maximum(src[keep], floor), 1e-9)
    return out


POP = 1.5  # a joint whose pop_ratios is above this pops
SOURCE_S = 10.0  # a join is held to at most this long of A before its out-point and of B after its in-point


def sources(n_a: int, a_out: int, fps_a: float, n_b: int, b_in: int, fps_b: float) -> tuple[slice, slice]:
    """The frames of A and of B a join is held to (SOURCE_S either side of the cut): a
    phrase of each, not a whole take whose far end says nothing of the cut."""
    ka, kb = max(3, int(round(SOURCE_S * fps_a))), max(3, int(round(SOURCE_S * fps_b)))
    return slice(max(0, a_out - ka + 1), a_out + 1), slice(b_in, min(n_b, b_in + kb))
