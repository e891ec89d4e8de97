"""The one definition of codec error and size, used by the codecs, the tests, bench/ and
the editor (ACL's metric, measured the same way as ../shared/docs/ACL_BASELINE.md).

Error: for every joint (End Sites included) and every original frame, three virtual
vertices at the shell distance d along the joint's object-space (world) axes; the error of
a joint at a frame is the largest distance between an original and a decoded vertex, in
real centimetres (the clip's unit scale).

Size: raw = the animated tracks as float32, 4 floats per frame for each rotated joint and
3 for each translated joint (what the file holds); bits per joint-sample = compressed bits
/ (frames x joints with channels); the ACL-equivalent ratio counts 10 float32 per
joint-sample, as ACL does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import fk, quat
from ..clip import Clip

DEFAULT_SHELL_CM = 3.0
_AXES = np.eye(3)


def shell_distances(clip: Clip, shell_cm: float = DEFAULT_SHELL_CM, root_shell_cm: float | None = None) -> np.ndarray:
    """Shell distance of every joint in file units (the roots may have a larger one)."""
    d = np.full(clip.n_joints, shell_cm / clip.cm_per_unit)
    if root_shell_cm is not None:
        d[clip.skeleton.parents < 0] = root_shell_cm / clip.cm_per_unit
    return d


def world_vertices(wrot: np.ndarray, wpos: np.ndarray, shell: np.ndarray) -> np.ndarray:
    """Virtual vertices (..., J, 3 vertices, 3) of world rotations and positions (..., J, .)
    at the joints' shell distances (J,)."""
    axes = quat.mul_vec(wrot[..., None, :], _AXES * shell[:, None, None])  # (..., J, 3, 3)
    return wpos[..., None, :] + axes


def vertices(skeleton, rotations, translations, shell: np.ndarray) -> np.ndarray:
    """Virtual vertices (F, J, 3 vertices, 3) in file units for local motion."""
    wrot, wpos = fk.forward(skeleton, rotations, translations)
    return world_vertices(wrot, wpos, shell)


@dataclass
class Error:
    """Errors of a decoded clip against its original, centimetres and degrees."""

    per_joint_frame: np.ndarray  # (F, J) cm: the largest vertex error of each joint at each frame
    rotation_deg: np.ndarray  # (F, J) angle between original and decoded local rotations
    root_position_cm: np.ndarray  # (F,) distance between original and decoded root positions

    @property
    def max(self) -> float:
        return float(self.per_joint_frame.max()) if self.per_joint_frame.size else 0.0

    @property
    def p99(self) -> float:
        return float(np.percentile(self.per_joint_frame, 99)) if self.per_joint_frame.size else 0.0

    @property
    def mean(self) -> float:
        return float(self.per_joint_frame.mean()) if self.per_joint_frame.size else 0.0

    @property
    def per_frame(self) -> np.ndarray:
        return self.per_joint_frame.max(axis=1)

    def summary(self) -> dict:
        return {
            "max_cm": self.max,
            "p99_cm": self.p99,
            "mean_cm": self.mean,
            "max_rotation_deg": float(self.rotation_deg.max()) if self.rotation_deg.size else 0.0,
            "max_root_cm": float(self.root_position_cm.max()) if self.root_position_cm.size else 0.0,
        }


class Reference:
    """An original clip's vertices, computed once, to measure many decodings against."""

    def __init__(self, clip: Clip, shell_cm: float = DEFAULT_SHELL_CM, root_shell_cm: float | None = None):
        self.clip = clip
        self.shell = shell_distances(clip, shell_cm, root_shell_cm)
        self.vertices = vertices(clip.skeleton, clip.rotations, clip.translations, self.shell)

    def errors_of_world(self, joints, wrot: np.ndarray, wpos: np.ndarray) -> np.ndarray:
        """(F, len(joints)) cm for decoded world rotations and positions of `joints` (F,
        len(joints), .): the same error on part of the skeleton (the encoder's search
        measures the joints below one track so)."""
        v = world_vertices(wrot, wpos, self.shell[joints])
        return np.linalg.norm(v - self.vertices[:, joints], axis=-1).max(axis=-1) * self.clip.cm_per_unit

    def joint_errors(self, rotations, translations) -> np.ndarray:
        """(F, J) cm for decoded local motion of the same skeleton."""
        wrot, wpos = fk.forward(self.clip.skeleton, rotations, translations)
        return self.errors_of_world(np.arange(self.clip.n_joints), wrot, wpos)

    def error(self, decoded: Clip) -> Error:
        c = self.clip
        # the same skeleton by structure (a BVH round trip renames End Sites)
        if decoded.n_frames != c.n_frames or list(decoded.skeleton.parents) != list(c.skeleton.parents):
            raise ValueError(
                f"decoded clip has {decoded.n_frames} frames of {decoded.n_joints} joints; "
                f"the original {c.n_frames} of {c.n_joints}"
            )
        per = self.joint_errors(decoded.rotations, decoded.translations)
        rot = np.degrees(quat.angle_between(c.rotations, decoded.rotations))
        roots = c.skeleton.parents < 0
        root = (
            np.linalg.norm(c.translations[:, roots] - decoded.translations[:, roots], axis=-1).max(axis=-1)
            * c.cm_per_unit
        )
        return Error(per, rot, root)


def error(
    original: Clip, decoded: Clip, shell_cm: float = DEFAULT_SHELL_CM, root_shell_cm: float | None = None
) -> Error:
    return Reference(original, shell_cm, root_shell_cm).error(decoded)


# --- sizes ----------------------------------------------------------------------------------


def joints_with_channels(clip: Clip) -> int:
    return sum(1 for c in clip.skeleton.channels if c)


def raw_bytes(clip: Clip) -> int:
    """The animated tracks as float32: 4 per rotated joint, 3 per translated joint, per frame."""
    sk = clip.skeleton
    floats = 4 * len(sk.rotated_joints) + 3 * len(sk.translated_joints)
    return 4 * floats * clip.n_frames


@dataclass
class Size:
    compressed_bytes: int
    raw_bytes: int
    joint_samples: int

    @property
    def ratio(self) -> float:
        return self.raw_bytes / self.compressed_bytes

    @property
    def bits_per_joint_sample(self) -> float:
        return 8.0 * self.compressed_bytes / max(self.joint_samples, 1)

    @property
    def acl_equivalent_ratio(self) -> float:
        return 10 * 32 * self.joint_samples / (8.0 * self.compressed_bytes)

    def summary(self) -> dict:
        return {
            "bytes": self.compressed_bytes,
            "raw_bytes": self.raw_bytes,
            "ratio": self.ratio,
            "bits_per_joint_sample": self.bits_per_joint_sample,
            "acl_equivalent_ratio": self.acl_equivalent_ratio,
        }


def size(clip: Clip, compressed_bytes: int) -> Size:
    return Size(int(compressed_bytes), raw_bytes(clip), clip.n_frames * joints_with_channels(clip))
