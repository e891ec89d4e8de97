"""Rigs in the editor (issue 24): the Clip Bin shows each clip's rig family, with the
body-part map in its tooltip, and the Sequence panel how many frames of each rig family
the motion database holds; each found once (when the clip or the database arrives), not
every frame. On clips the project makes itself: the demo phrases on three rigs and a
hand-written Rigify rig."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

import app.state as state_module
from app import match_view
from app.main import Editor
from app.panels import match as match_panel
from app.panels import tips
from core import demo, demo_rigs
from core.clip import Clip
from core.io import bvh
from core.skeleton import Skeleton
from tests.app.drive import answer_path, run, settle
from tests.conftest import fixture_file
from tests.core import parts_fixtures as fx


def _prefixed(clip: Clip, prefix: str) -> Clip:
    sk = clip.skeleton
    names = [prefix + n for n in sk.names]
    return dataclasses.replace(clip, skeleton=Skeleton(names, sk.parents, sk.offsets, sk.channels))


@pytest.fixture
def rigs(tmp_path):
    """A database folder of the demo phrases on three rigs (CMU's names; a Bandai Namco
    joint_Root above the hips; Mixamo's prefix, with hands), and the files the bin opens:
    those, a one-frame Rigify rig, a rig that is not a humanoid, and markers."""
    step, box = (d.clip for d in demo.demos())
    db = tmp_path / "takes"
    db.mkdir()
    files = []
    for clip, name in (
        (step, "step_touch"),
        (demo_rigs.with_reference(box, name="joint_Root"), "box_turn_bandai"),
        (_prefixed(demo_rigs.with_hands(step), "mixamorig:"), "step_touch_mixamo"),
    ):
        bvh.write(clip, db / f"{name}.bvh")
        files.append(db / f"{name}.bvh")
    sk = fx.humanoid(fx.RIGIFY, fx.RIGIFY_SIDES, extra=fx.RIGIFY_EXTRA)
    rest = Clip(sk, np.tile([1.0, 0.0, 0.0, 0.0], (1, sk.n_joints, 1)), sk.offsets[None].copy(), 1 / 30)
    bvh.write(rest, tmp_path / "rigify.bvh")
    files += [tmp_path / "rigify.bvh", fixture_file("bvh", "orders.bvh"), fixture_file("trc", "walk_mm.trc")]
    return db, files


def test_the_bin_and_the_database_show_rig_families(shots, rigs, monkeypatch, tmp_path):
    monkeypatch.setattr("shutil.which", lambda name: None)  # no native file dialog
    found_for: list[int] = []  # id() of each motion a rig was found for
    asked: list[int] = []  # the database each time its families were counted
    rig_of, families = state_module.rig_of, state_module.database_families

    def counted_rig_of(motion):
        found_for.append(id(motion))
        return rig_of(motion)

    def counted_families(db):
        asked.append(id(db))
        return families(db)

    monkeypatch.setattr(state_module, "rig_of", counted_rig_of)
    monkeypatch.setattr(state_module, "database_families", counted_families)
    db, files = rigs
    ed = Editor(files, demo_clips=False, ini_path=None, config_dir=str(tmp_path / "config"), size=(1600, 960))
    st = ed.state
    seen: dict = {}

    def test(ctx):
        settle(ctx, ed)
        answer_path(ctx, "File/Motion database...", "Motion database", db)
        settle(ctx, ed)
        ctx.window_focus("//Sequence")
        ctx.yield_(30)  # 30 frames of the bin and the Sequence panel drawn
        seen["rigs"] = {i.name: i.rig for i in st.bin}
        seen["held"] = st.database_families()
        seen["found"], seen["asked"] = list(found_for), list(asked)
        # hover the Rigify clip's rig line (just above its A button): its map in the tooltip
        k = [i.name for i in st.bin].index("rigify.bvh")
        ctx.set_ref("//Clip Bin")
        a = ctx.item_info(f"**/A##bin{k}").rect_full
        line = imgui.get_text_line_height()
        gap = imgui.get_style().item_spacing.y
        ctx.mouse_move_to_pos(imgui.ImVec2(a.min.x + 30, a.min.y - gap - line / 2))
        ctx.yield_(40)  # the tooltip's delay
        seen["tooltip"] = tips.last_shown[0]
        testing.capture(ctx, str(shots / "30_rig_families.png"))

    run(ed, test)
    rigs_seen = seen["rigs"]
    assert {n: (r.family if r else None) for n, r in rigs_seen.items()} == {
        "step_touch.bvh": "CMU",
        "box_turn_bandai.bvh": "Bandai Namco",
        "step_touch_mixamo.bvh": "Mixamo",
        "rigify.bvh": "Blender Rigify",
        "orders.bvh": "other",
        "walk_mm.trc": None,
    }
    assert [r.label for r in rigs_seen.values() if r] == [
        "CMU (22 bones)",
        "Bandai Namco (22 bones)",
        "Mixamo (22 bones)",
        "Blender Rigify (22 bones)",
        "other, no map",
    ]
    assert "not a humanoid" in (rigs_seen["orders.bvh"].problem or "")
    rigify = dict((b, j) for b, j, _ in rigs_seen["rigify.bvh"].table)
    assert rigify == fx.expected(fx.RIGIFY, fx.RIGIFY_SIDES)
    assert "leftUpperLeg: DEF-thigh.L (name)" in seen["tooltip"] and "Blender Rigify" in seen["tooltip"]
    # found once per clip (by the job that read the files) and once for the database, in
    # all the frames drawn
    assert len(seen["found"]) == len(set(seen["found"])) == len(files)
    assert len(seen["asked"]) == 1
    # the demo phrases are 540 and 486 frames; the database holds the mirror of each clip
    # whose rig pairs left and right by name (not the Mixamo-prefixed CMU names' LHipJoint)
    assert [tuple(h) for h in seen["held"]] == [
        ("CMU", 1080, 1, 540),
        ("Bandai Namco", 972, 1, 486),
        ("Mixamo", 540, 1, 0),
    ]


def test_a_clip_of_another_rig_cut_into_a_sequence_is_retargeted(shots, tmp_path):
    """A Bandai-like clip (other names, no hip joints or fingers, an A-pose, 1.1 times the
    size) cut after a CMU-named one: the sequence plays it on the first cut's rig, the
    status and the render's notes say so, and Ctrl+Z takes the cut out again."""
    from tests.core.test_rigs_database import _bandai_like

    step, box = (d.clip for d in demo.demos())
    bvh.write(step, tmp_path / "step_touch.bvh")
    bvh.write(_bandai_like(box), tmp_path / "box_turn_bandai.bvh")
    files = [tmp_path / "step_touch.bvh", tmp_path / "box_turn_bandai.bvh"]
    ed = Editor(files, demo_clips=False, ini_path=None, config_dir=str(tmp_path / "config"), size=(1600, 960))
    st = ed.state
    seen: dict = {}

    def test(ctx):
        settle(ctx, ed)
        st.add_cut(st.bin[0])
        settle(ctx, ed)
        st.add_cut(st.bin[1])
        seen["status"] = st.status
        settle(ctx, ed)
        r = st.edit.result
        seen["names"] = r.rendered.clip.skeleton.names if r and r.rendered and r.rendered.clip else None
        seen["notes"] = list(r.rendered.notes) if r and r.rendered else []
        seen["error"] = r.error if r else None
        seen["cuts"] = len(st.edit.sequence.cuts)
        # the Match view compares the two cuts as the sequence plays them: B on A's rig
        ctx.window_focus("//Match")
        st.edit.selection = ("transition", 0)
        for _ in range(600):
            ctx.yield_(1)
            p = match_panel.selected(st)
            mv = st.match
            if isinstance(p, match_view.CutPoints) and mv.shown is not None and not mv.busy:
                if mv.shown.is_for(p.a, p.b, mv.ranges(p)):
                    break
        p = match_panel.selected(st)
        seen["match_b"] = p.b.skeleton.names if isinstance(p, match_view.CutPoints) else p
        seen["match_error"] = st.match.shown.error if st.match.shown else "no grid"
        ctx.yield_(10)
        testing.capture(ctx, str(shots / "31_retargeted_cut.png"))
        ctx.window_focus("//Viewport")
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        settle(ctx, ed)
        seen["after_undo"] = len(st.edit.sequence.cuts)

    run(ed, test)
    assert "retargeted from its rig" in seen["status"] and "Ctrl+Z undoes" in seen["status"]
    assert seen["error"] is None
    assert seen["names"] == step.skeleton.names
    assert any("cut 2:" in n and "retargeted onto cut 1's" in n for n in seen["notes"])
    assert seen["cuts"] == 2 and seen["after_undo"] == 1
    assert seen["match_b"] == step.skeleton.names and seen["match_error"] is None
