"""The foot-slide view's per-frame lookups, against the plain walk they replace."""

from __future__ import annotations

import numpy as np

from app.footslide_view import FootSlideView, slide_colors
from core import demo


def test_each_frame_knows_where_its_contact_began():
    clip = demo.demos()[1].clip
    an = FootSlideView().analysis(clip)
    c = an.contacts
    for k in c.of_parts(("foot", "toe")):
        for f in np.flatnonzero(c.mask[:, k]):
            s = f
            while s > 0 and c.mask[s - 1, k]:
                s -= 1
            assert an.run_start[k][f] == s


def test_slide_colours_run_from_green_to_red():
    col = slide_colors(np.array([0.0, 1.0, 2.0, 5.0]), 2.0)
    assert col.shape == (4, 4)
    assert col[0, 1] > col[0, 0] and col[2, 0] > col[2, 1]  # green first, red at the scale
    assert np.array_equal(col[2], col[3])  # beyond the scale: as red
