"""Foot slide: the one definition, used by the benchmark, the tests and the editor.

Per contact: the horizontal path length (cm) a joint travels while it is in contact. Per
clip: the total over every contact divided by the contact-frames (cm per contact-frame).
Skating, as the motion-synthesis literature measures it: horizontal foot speed weighted by
clamp(2 - 2^(h / 2.5 cm), 0, 1), h the foot's height above its ground level, averaged over
feet and frames (cm/s). Contacts come from core.contact, usually those of the original clip,
so that a clip and its decoded or corrected versions are measured on the same contacts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import fk
from .clip import Clip
from .contact import Contacts

SKATE_HEIGHT_CM = 2.5


@dataclass
class ContactSlide:
    joint: int
    name: str
    start: int
    stop: int
    travel_cm: float


@dataclass
class SlideReport:
    contacts: list[ContactSlide]
    per_frame_cm: np.ndarray  # (F,) horizontal travel of the contacting feet at each frame
    contact_frames: int
    skating_cm_s: float

    @property
    def total_cm(self) -> float:
        return float(sum(c.travel_cm for c in self.contacts))

    @property
    def cm_per_contact_frame(self) -> float:
        return self.total_cm / self.contact_frames if self.contact_frames else 0.0

    def worst(self, n: int = 10) -> list[ContactSlide]:
        return sorted(self.contacts, key=lambda c: -c.travel_cm)[:n]

    def summary(self) -> dict:
        w = self.worst(1)
        return {
            "contacts": len(self.contacts),
            "contact_frames": self.contact_frames,
            "total_cm": self.total_cm,
            "cm_per_contact_frame": self.cm_per_contact_frame,
            "skating_cm_s": self.skating_cm_s,
            "worst": (f"{w[0].name} frames {w[0].start}-{w[0].stop - 1}: {w[0].travel_cm:.2f} cm" if w else "-"),
        }


def foot_slide(clip: Clip, contacts: Contacts, positions: np.ndarray | None = None) -> SlideReport:
    """Slide of `clip`'s feet on `contacts` (same skeleton and frame count)."""
    pos = fk.positions(clip) if positions is None else positions
    cm = clip.cm_per_unit
    feet = contacts.of_parts(("foot", "toe"))
    F = clip.n_frames
    per_frame = np.zeros(F)
    out = []
    frames = 0
    for k in feet:
        j = int(contacts.joints[k])
        xz = pos[:, j][:, [0, 2]]
        step = np.r_[0.0, np.linalg.norm(np.diff(xz, axis=0), axis=1)] * cm  # step into frame t
        m = contacts.mask[:, k]
        inside = m & np.r_[False, m[:-1]]  # a step counts when both its frames are in contact
        per_frame += np.where(inside, step, 0.0)
        csum = np.cumsum(np.where(inside, step, 0.0))
        for s, e in contacts.intervals(k):
            travel = float(csum[e - 1] - csum[s])
            out.append(ContactSlide(j, clip.skeleton.names[j], s, e, travel))
            frames += e - s
    skating = 0.0
    if len(feet) and F > 1:
        j = contacts.joints[feet]
        v = np.linalg.norm(np.diff(pos[:, j][:, :, [0, 2]], axis=0), axis=-1) * cm * clip.fps
        h = (pos[1:, j, 1] - contacts.ground[feet]) * cm
        weight = np.clip(2.0 - 2.0 ** (h / SKATE_HEIGHT_CM), 0.0, 1.0)
        skating = float((v * weight).mean())
    return SlideReport(out, per_frame, frames, skating)
