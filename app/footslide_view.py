"""Foot-slide inspection: contacts and slide of what each actor shows, measured on the
original's contacts (core.contact, core.footslide), and the IK-corrected decoded clip.
Plain state and a worker thread; no GL, no imgui."""

from __future__ import annotations

import threading
import weakref

import numpy as np

from core import contact, fk, ik
from core.clip import Clip
from core.footslide import SlideReport, foot_slide


class Analysis:
    def __init__(self, clip: Clip, contacts: contact.Contacts):
        # (not the clip itself: the cache keys analyses weakly by their clip)
        self.contacts = contacts
        self.positions = fk.positions(clip)
        self.report: SlideReport = foot_slide(clip, contacts, self.positions)
        # per foot contact joint: cumulative slide (cm) along time, for the trails' colours
        self.cumulative = {}
        for k in contacts.of_parts(("foot", "toe")):
            j = int(contacts.joints[k])
            xz = self.positions[:, j][:, [0, 2]]
            step = np.r_[0.0, np.linalg.norm(np.diff(xz, axis=0), axis=1)] * clip.cm_per_unit
            m = contacts.mask[:, k]
            self.cumulative[k] = np.cumsum(np.where(m & np.r_[False, m[:-1]], step, 0.0))
        # per foot contact joint: the first frame of the contact each frame is in (the trail's start)
        self.run_start = {}
        for k in contacts.of_parts(("foot", "toe")):
            m = contacts.mask[:, k]
            begins = m & ~np.r_[False, m[:-1]]
            self.run_start[k] = np.maximum.accumulate(np.where(begins, np.arange(len(m)), 0))


class FootSlideView:
    def __init__(self):
        self.ik_on_b = False
        self.show_overlay = True
        self.trail_scale_cm = 2.0  # a trail is red at this much slide within its contact
        # keyed by the clips themselves, weakly: a clip gone from the bin and the actors
        # takes its analysis and its repaired copy with it
        self._cache: weakref.WeakKeyDictionary[Clip, Analysis] = weakref.WeakKeyDictionary()
        self._repaired: weakref.WeakKeyDictionary[Clip, Clip] = weakref.WeakKeyDictionary()
        self.busy = False
        self.message = ""

    def analysis(self, clip: Clip, reference: Clip | None = None) -> Analysis:
        """Contacts of `reference` (the original; default the clip itself) and the slide of `clip`."""
        a = self._cache.get(clip)
        if a is None:
            ref = reference if reference is not None else clip
            c = contact.detect(ref)
            a = Analysis(clip, c)
            self._cache[clip] = a
        return a

    def cached(self, clip: Clip) -> Analysis | None:
        """The analysis of `clip` if it was made already (else None: nothing is computed)."""
        return self._cache.get(clip)

    def repaired(self, decoded: Clip) -> Clip | None:
        return self._repaired.get(decoded)

    def start_repair(self, decoded: Clip, plants) -> bool:
        """Foot-lock `decoded` in a worker thread (the editor keeps drawing)."""
        if self.busy or decoded in self._repaired:
            return False
        self.busy, self.message = True, "IK..."

        def work():
            try:
                fixed, reached = ik.repair(decoded, plants)
                fixed.name = decoded.name + " + IK"
                self._repaired[decoded] = fixed
                share = np.mean(list(reached.values())) if reached else 1.0
                self.message = f"IK: {100 * share:.1f}% of contact frames within 0.1 mm"
            except Exception as e:  # shown in the panel, never raised into the frame loop
                self.message = f"IK failed: {type(e).__name__}: {e}"
            finally:
                self.busy = False

        threading.Thread(target=work, name="seam-ik", daemon=True).start()
        return True


def slide_colors(cm: np.ndarray, scale: float) -> np.ndarray:
    """Colours (n, 4) of slide values (cm): green when still, red at `scale` and beyond."""
    t = np.clip(np.asarray(cm, float) / max(scale, 1e-9), 0.0, 1.0)
    return np.stack(
        [np.minimum(1.0, 0.2 + 1.6 * t), np.minimum(1.0, 0.95 - 0.75 * t), np.full_like(t, 0.2), np.ones_like(t)], -1
    )
