"""The edit in the real editor, driven as a choreographer uses it: clips dragged from the
bin onto the track, a cut trimmed and a transition's length dragged (one undo step each),
undo and redo, save, reopen, export; a missing clip, an autosave after a crash, I and O
marks. On files the project makes itself (the demo phrases, the fixtures)."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import timeline
from core import project as proj
from core.io import load
from tests.app.conftest import read_png
from tests.app.drive import answer_path, run, settle
from tests.conftest import ROOT, fixture_file, seam
from tests.core.transition_fixtures import write_demo_folder


@pytest.fixture
def takes(tmp_path):
    a, b = write_demo_folder(tmp_path / "takes")
    c = tmp_path / "takes" / "dancer_m.bvh"
    c.write_bytes(fixture_file("bvh", "dancer_m.bvh").read_bytes())
    return tmp_path, [a, b, c]


def drag_handle(ctx, ed, name: str, dx: float, steps: int = 8) -> dict:
    """Drag a timeline handle by dx pixels as a hand does, a few pixels a frame; what the
    viewport's actor A showed while the button was still down."""
    ctx.set_ref("Timeline")
    rect = ctx.item_info(name).rect_full
    x, y = (rect.min.x + rect.max.x) / 2, (rect.min.y + rect.max.y) / 2
    ctx.mouse_move_to_pos(imgui.ImVec2(x, y))
    ctx.mouse_down(0)
    seen = {"frames": set(), "renders": 0}
    r0 = ed.state.edit.worker.renderer.blends_made

    def look():
        m = ed.state.actors["A"].motion
        if m is not None:
            seen["frames"].add(m.n_frames)
        r = ed.state.edit.result
        if r is not None and r.rendered is not None and r.sequence == ed.state.edit.sequence:
            seen.setdefault("drafts", set()).add(r.draft)

    for k in range(1, steps + 1):
        ctx.mouse_move_to_pos(imgui.ImVec2(x + dx * k / steps, y))
        for _ in range(4):
            ctx.yield_(1)
            look()
    for _ in range(200):  # the last length's re-blend, still holding the button
        ctx.yield_(1)
        look()
        if not ed.state.edit.worker.busy:
            break
    ctx.yield_(2)
    look()
    seen["frames"].add(ed.state.actors["A"].motion.n_frames)
    seen["renders"] = ed.state.edit.worker.renderer.blends_made - r0
    seen["dragging"] = ed.state.edit.dragging
    ctx.mouse_up(0)
    ctx.yield_(2)
    settle(ctx, ed)
    seen["final_draft"] = ed.state.edit.result.draft
    return seen


def test_build_tune_undo_save_reopen_export(shots, takes, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)  # no native dialogs: path boxes
    root, files = takes
    ed = Editor(demo_clips=False, ini_path=None, config_dir=str(root / "config"))
    st = ed.state
    saved, exported = root / "dance.seamproj", root / "dance.bvh"
    seen = {}

    def test(ctx):
        for f in files:
            answer_path(ctx, "File/Open...", "Open file", f)
            settle(ctx, ed)
        seen["bin"] = [i.name for i in st.bin]
        # three cuts, each dragged from the bin onto the track
        for k in range(3):
            track = ctx.item_info("//Timeline/track").rect_full
            end = imgui.ImVec2(track.max.x - 4, (track.min.y + track.max.y) / 2)  # after the last cut
            ctx.set_ref("Clip Bin")
            ctx.item_drag_to_pos(f"bin{k}/###sel", end)
            settle(ctx, ed)
        seen["cuts"] = [(c.clip, c.start, c.end) for c in st.edit.sequence.cuts]
        seen["undo_after_build"] = len(st.edit.undo_stack)
        testing.capture(ctx, str(shots / "20_sequence_timeline.png"))
        # trim cut 1's end: -60 px, then drag transition 1's length +50 px
        before = st.edit.sequence
        seen["trim"] = drag_handle(ctx, ed, "cut0_out", -60)
        settle(ctx, ed)
        seen["after_trim"] = st.edit.sequence
        seen["trim_steps"] = len(st.edit.undo_stack) - seen["undo_after_build"]
        t_before = st.edit.rendered.transitions[0].frames
        seen["drag"] = drag_handle(ctx, ed, "transition0_length", 50)
        settle(ctx, ed)
        seen["length"] = (t_before, st.edit.sequence.transitions[0].length, st.edit.rendered.transitions[0].frames)
        seen["drag_steps"] = len(st.edit.undo_stack) - seen["undo_after_build"] - seen["trim_steps"]
        tuned = st.edit.sequence
        # undo, undo, then redo twice: as it was, then back
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(2)
        seen["undo1"] = st.edit.sequence == seen["after_trim"]
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(2)
        seen["undo2"] = st.edit.sequence == before
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl | imgui.Key.mod_shift)
        ctx.yield_(2)
        ctx.key_press(imgui.Key.y | imgui.Key.mod_ctrl)
        ctx.yield_(2)
        seen["redo"] = st.edit.sequence == tuned
        settle(ctx, ed)
        # the transition inspector
        ctx.set_ref("Timeline")
        ctx.item_click("transition0")
        ctx.yield_(2)
        ctx.window_focus("//Sequence")
        ctx.yield_(3)
        testing.capture(ctx, str(shots / "21_transition_inspector.png"))
        seen["title_dirty"] = ed.window_title()
        # save, reopen, export
        answer_path(ctx, "File/Save project as...", "Save project as", saved)
        seen["title_saved"] = ed.window_title()
        seen["saved_sequence"] = st.edit.sequence
        ed.new_project()
        settle(ctx, ed)
        seen["emptied"] = len(st.edit.sequence.cuts)
        answer_path(ctx, "File/Open project...", "Open project", saved)
        settle(ctx, ed)
        seen["reopened"] = st.edit.sequence
        seen["reopened_bin"] = [i.name for i in st.bin]
        answer_path(ctx, "File/Export sequence (BVH)...", "Export sequence", exported)
        settle(ctx, ed)
        seen["rendered_frames"] = st.edit.rendered.n_frames
        seen["spans"] = [(c.cut, c.start, c.frames) for c in st.edit.rendered.cuts]
        testing.capture(ctx, str(shots / "22_reopened.png"))

    run(ed, test)
    assert seen["bin"] == ["demo_step_touch.bvh", "demo_box_turn.bvh", "dancer_m.bvh"]
    assert seen["cuts"] == [(0, 0, 539), (1, 0, 485), (2, 0, 59)]
    assert seen["undo_after_build"] == 3
    # the trim: frame-exact, one undo step, the viewport followed while the button was down
    c0 = seen["after_trim"].cuts[0]
    assert 400 < c0.end < 539 and c0.start == 0
    assert seen["trim_steps"] == 1 and seen["trim"]["dragging"]
    assert len(seen["trim"]["frames"]) >= 2  # A's rendered clip changed before the release
    t_before, t_len, t_rendered = seen["length"]
    assert t_len > t_before and t_rendered == t_len
    assert seen["drag_steps"] == 1 and seen["drag"]["renders"] >= 2 and len(seen["drag"]["frames"]) >= 2
    assert seen["undo1"] and seen["undo2"] and seen["redo"]
    assert seen["title_dirty"].endswith(" *") and seen["title_saved"] == "Seam - dance.seamproj"
    assert seen["emptied"] == 0
    assert seen["reopened"] == seen["saved_sequence"]
    assert seen["reopened_bin"] == seen["bin"]
    # the exported file is what `seam render-sequence` makes of the saved project, byte for byte
    r = seam("render-sequence", saved, "-o", root / "cli.bvh")
    assert r.returncode == 0, r.stderr
    assert exported.read_bytes() == (root / "cli.bvh").read_bytes()
    # and its cuts are the source frames (local rotations; B's root moved rigidly)
    out = load(exported)
    assert out.n_frames == seen["rendered_frames"]
    seq = seen["saved_sequence"]
    for cut_index, start, n in seen["spans"]:
        c = seq.cuts[cut_index]
        src = load(files[c.clip])
        if src.fps == out.fps and c.clip != 2:  # dancer_m is in metres: conformed, not copied
            got = out.rotations[start : start + n, 1:]
            want = src.rotations[c.start : c.end + 1, 1:]
            assert np.allclose(got, want, atol=1e-5) or np.allclose(got, -want, atol=1e-5)
    d = json.loads(saved.read_text())
    assert d["format"] == "seam-project" and [c["path"] for c in d["clips"]][0] == "takes/demo_step_touch.bvh"
    img = read_png(shots / "20_sequence_timeline.png")
    assert img.shape[0] > 100


def test_search_transition_tuned_without_searching_again(shots, takes, monkeypatch, tmp_path):
    monkeypatch.setattr("shutil.which", lambda name: None)
    root, files = takes
    ed = Editor(files[:2], demo_clips=False, ini_path=None, config_dir=str(root / "config"))
    st = ed.state
    seen = {}

    def test(ctx):
        settle(ctx, ed)
        answer_path(ctx, "File/Motion database...", "Motion database", root / "takes")
        settle(ctx, ed)
        seen["db"] = st.edit.database is not None
        st.add_cut(st.bin[0])
        st.add_cut(st.bin[1])
        settle(ctx, ed)
        w = st.edit.worker.renderer
        seen["mode"] = st.edit.rendered.transitions[0].mode
        seen["searches"] = w.searches_made
        ctx.set_ref("Timeline")
        ctx.item_click("transition0")
        ctx.yield_(2)
        seen["drag"] = drag_handle(ctx, ed, "transition0_length", 40)
        settle(ctx, ed)
        seen["searches_after"] = w.searches_made
        t = st.edit.sequence.transitions[0]
        seen["t"] = (t.length, t.searched)
        ctx.window_focus("//Sequence")
        ctx.yield_(3)
        ctx.set_ref("//Sequence")
        ctx.item_click("**/2##piece1")  # switch to the second piece found
        settle(ctx, ed)
        seen["pick"] = st.edit.sequence.transitions[0].pick
        seen["chosen"] = st.edit.rendered.transitions[0].chosen.start
        seen["second"] = st.edit.rendered.transitions[0].pieces[0].start
        testing.capture(ctx, str(shots / "24_search_pieces.png"))
        ed.save_project_to(str(root / "search.seamproj"))
        ed.export_sequence(str(root / "search.bvh"))
        settle(ctx, ed)

    run(ed, test)
    assert seen["db"] and seen["mode"] == "search"
    assert seen["searches_after"] == seen["searches"]  # the length tuned, the pieces kept
    assert seen["drag"]["drafts"] == {True} and seen["drag"]["final_draft"] is False  # all pieces on release
    assert seen["t"][0] is not None and seen["t"][1] is None  # searched for auto, tuned since
    assert seen["pick"] == 1 and seen["chosen"] == seen["second"]
    r = seam("render-sequence", root / "search.seamproj", "-o", root / "cli.bvh", cache=tmp_path / "cache")
    assert r.returncode == 0, r.stderr
    assert (root / "search.bvh").read_bytes() == (root / "cli.bvh").read_bytes()


def test_a_project_with_a_missing_clip_opens_with_that_cut_marked(shots, takes):
    root, files = takes
    p = proj.Project(
        [str(files[0]), str(root / "gone.bvh")],
        proj.Sequence((proj.Cut(0, 0, 200), proj.Cut(1, 0, 2)), (proj.Transition("direct", 10),)),
    )
    path = root / "missing.seamproj"
    proj.save(p, path)
    ed = Editor(project=str(path), ini_path=None, config_dir=None)
    st = ed.state
    seen = {}

    def test(ctx):
        settle(ctx, ed)
        seen["bin"] = [(i.name, i.ok) for i in st.bin]
        seen["missing"] = st.edit.rendered.missing
        seen["blocks"] = [(b.kind, b.index, b.missing) for b in timeline.blocks(st)]
        seen["a"] = st.actors["A"].motion.n_frames
        testing.capture(ctx, str(shots / "23_missing_clip.png"))
        # the red block: there to see, and a click asks where the clip is now
        r = ctx.item_info("**/cut1").rect_full
        seen["red_block"] = read_png(shots / "23_missing_clip.png")[int(r.min.y) + 8, int(r.min.x) + 5]
        ctx.mouse_move_to_pos(imgui.ImVec2(r.min.x + 5, (r.min.y + r.max.y) / 2))
        ctx.mouse_click(0)
        ctx.yield_(3)
        seen["asked"] = ed.prompt is not None and ed.prompt[0] == "Locate gone.bvh"
        ed.prompt = None
        # Locate... in the bin asks the same; the answer brings the cut back
        ctx.set_ref("Clip Bin")
        ctx.item_click("**/Locate...##bin1")
        ctx.yield_(3)
        answer_path(ctx, None, "Locate gone.bvh", files[1])
        settle(ctx, ed)
        seen["located"] = ([(i.name, i.ok) for i in st.bin], st.edit.rendered.missing, st.bin[1].path)
        seen["dirty"] = ed.unsaved()
        ed.save_project_to(str(path))
        seen["saved_clips"] = proj.load(path).clips

    run(ed, test)
    assert seen["bin"] == [("demo_step_touch.bvh", True), ("gone.bvh", False)]
    assert seen["missing"] == [1]
    assert ("cut", 1, True) in seen["blocks"] and ("cut", 0, False) in seen["blocks"]
    assert seen["a"] == 201  # the cut that is there plays
    red = seen["red_block"][:3].astype(int)
    assert red[0] > 150 and red[1] < 80 and red[2] < 80, red  # the missing clip's block is red
    assert seen["asked"]
    bin_after, missing_after, new_path = seen["located"]
    assert bin_after == [("demo_step_touch.bvh", True), ("gone.bvh", True)] and missing_after == []
    assert new_path == str(files[1]) and seen["dirty"]
    assert [os.path.abspath(c) for c in seen["saved_clips"]] == [os.path.abspath(files[0]), os.path.abspath(files[1])]


def test_autosave_is_offered_back_after_a_crash(shots, takes):
    root, files = takes
    path = root / "crash.seamproj"
    proj.save(proj.Project([str(f) for f in files[:2]], proj.Sequence()), path)
    os.utime(path, (1_000_000_000, 1_000_000_000))  # the project is older than any autosave
    first = Editor(project=str(path), ini_path=None, config_dir=None)
    st = first.state
    st.add_cut(st.bin[0])
    st.add_cut(st.bin[1])
    st.edit_sequence(st.edit.sequence.with_cut(0, end=300), "cut out")
    edited = st.edit.sequence
    first.autosave_tick(force=True)  # what the minute's timer does; then the process dies
    sidecar = proj.autosave_path(path)
    assert os.path.exists(sidecar) and proj.load(path).sequence.cuts == ()  # the project itself untouched
    ed = Editor(project=str(path), ini_path=None, config_dir=None)
    seen = {}

    def test(ctx):
        settle(ctx, ed)
        seen["offer"] = ed.state.edit.offer
        testing.capture(ctx, str(shots / "26_autosave_offer.png"))
        ctx.set_ref("Restore unsaved work?")
        ctx.item_click("Restore")
        settle(ctx, ed)
        seen["restored"] = ed.state.edit.sequence
        seen["title"] = ed.window_title()

    run(ed, test)
    assert seen["offer"] == sidecar
    assert seen["restored"] == edited
    assert seen["title"].endswith(" *")  # restored work is not saved until saved


def test_in_and_out_marks_make_the_cut(shots, takes):
    root, files = takes
    ed = Editor(files[:1], demo_clips=False, ini_path=None, config_dir=None)
    st = ed.state
    seen = {}

    def test(ctx):
        settle(ctx, ed)
        ctx.set_ref("Clip Bin")
        ctx.item_click("bin0/###sel")
        ctx.window_focus("//Timeline")  # I and O are the NLE keys away from the viewport
        st.set_frame(120, st.actors["A"])
        ctx.yield_(2)
        ctx.key_press(imgui.Key.i)
        st.set_frame(300, st.actors["A"])
        ctx.yield_(2)
        ctx.key_press(imgui.Key.o)
        ctx.yield_(2)
        seen["marks"] = st.edit.marks.get(id(st.bin[0]))
        testing.capture(ctx, str(shots / "27_marks.png"))
        ctx.set_ref("Clip Bin")
        ctx.item_click("**/Append##bin0")
        settle(ctx, ed)
        seen["cut"] = st.edit.sequence.cuts[0]

    run(ed, test)
    assert seen["marks"] == [120, 300]
    assert (seen["cut"].start, seen["cut"].end) == (120, 300)


def test_screenshot_of_a_project(takes, tmp_path):
    root, files = takes
    path = root / "shot.seamproj"
    proj.save(
        proj.Project(
            [str(f) for f in files[:2]],
            proj.Sequence((proj.Cut(0, 0, 200), proj.Cut(1, 50, 300)), (proj.Transition("direct", 30),)),
        ),
        path,
    )
    out = tmp_path / "p.png"
    r = seam("--screenshot", out, "--project", path, "--frame", 215, "--size", "1280x720")
    assert r.returncode == 0, r.stderr
    img = read_png(out)
    assert img.shape[:2] == (720, 1280)
    (ROOT / "test-output" / "app").mkdir(parents=True, exist_ok=True)
    (ROOT / "test-output" / "app" / "25_project_screenshot.png").write_bytes(out.read_bytes())
    bad = root / "bad.seamproj"
    bad.write_text("{")
    r = seam("--screenshot", out, "--project", bad)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "not valid JSON" in r.stderr
