"""Both actors in view while comparing (issue 22, item 4): B, the sequence joined directly,
is put where A is at the first frame of every cut (eased across its transitions), so the
two dancers start each cut side by side instead of drifting apart."""

from __future__ import annotations

import numpy as np

from app.main import Editor
from core import fk
from core.motion_root import body_joints
from tests.core.transition_fixtures import write_demo_folder


def rendered(ed: Editor):
    st = ed.state
    for _ in range(600):
        st.edit.worker.wait(1.0)
        st.poll_jobs()
        r = st.edit.result
        if r is not None and r.complete and r.direct is not None and not st.edit.worker.busy:
            return r
    raise AssertionError("no render")


def test_b_starts_every_cut_where_a_does(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    write_demo_folder(tmp_path / "db")
    ed = Editor(ini_path=None, config_dir=None)
    st = ed.state
    ed.set_database(str(tmp_path / "db"))  # A's transitions searched, B's direct: they land apart
    st.jobs.wait_all(300)
    st.add_cut(st.bin[0])
    st.add_cut(st.bin[1])
    st.add_cut(st.bin[0])
    seq = st.edit.sequence
    st.edit_sequence(seq.with_cut(0, end=300).with_cut(1, start=60, end=400).with_cut(2, start=100), "cuts")
    r = rendered(ed)
    a, b = st.actors["A"], st.actors["B"]
    assert b.item is st.direct_item and b.anchor is not None
    size = st.view.actor_size
    body = body_joints(a.motion.skeleton)[0]
    gap = b.offset - a.offset  # where the two stand apart, side by side (metres)
    drift_before, drift_now = [], []
    for ca, cb in zip(r.rendered.cuts, r.direct.cuts):
        pa = a.world_positions(ca.start, size)[body][[0, 2]]
        pb = b.world_positions(cb.start, size)[body][[0, 2]]
        drift_now.append(np.linalg.norm(pb - pa - gap))
        raw = (fk.frame(b.motion, cb.start)[body] - b.origin) * b.motion.meters_per_unit * size
        drift_before.append(np.linalg.norm(raw[[0, 2]] + b.offset - pa - gap))
    assert max(drift_now) < 1e-6, drift_now
    assert max(drift_before) > 0.05, drift_before  # the searched joins did put B elsewhere
    # the anchors are smooth: no frame moves B further than its own motion plus the ease
    steps = np.linalg.norm(np.diff(b.anchor, axis=0), axis=-1) * b.motion.meters_per_unit
    assert steps.max() < 0.05, steps.max()  # under 5 cm a frame
    print(f"B's drift from A at the cuts: {np.round(drift_before, 3)} m without anchors, 0 with")
