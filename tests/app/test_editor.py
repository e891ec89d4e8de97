"""The real editor, driven through the ImGui Test Engine as a person would use it, on files
the project makes itself (the demo phrases as BVH, the fixtures)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import viewport
from app.state import ACTOR_COLORS
from core import fk
from tests.app.conftest import color_pixels, read_png
from tests.app.drive import run, settle
from tests.conftest import ROOT, demo_file, fixture_file

FILE_A = demo_file("demo_step_touch")
FILE_B = demo_file("demo_box_turn")
BVH_A, BVH_B = FILE_A.name, FILE_B.name


def open_through_menu(ctx, path, ed=None) -> None:
    """File > Open...; with no native dialog here, the editor asks for a path."""
    ctx.set_ref("##MainMenuBar")
    ctx.menu_click("File/Open...")
    ctx.yield_(2)
    ctx.set_ref("Open file")
    ctx.item_input_value("Path", str(path))  # typed, then Enter: the editor opens it
    ctx.yield_(3)
    if ed is not None:
        wait_for_jobs(ctx, ed)


def wait_for_jobs(ctx, ed, frames: int = 600) -> None:
    """Files are read off the UI thread: yield until every job has been handed back."""
    for _ in range(frames):
        if not ed.state.jobs.running:
            break
        ctx.yield_(1)
    ctx.yield_(2)


def hover_viewport(ctx) -> None:
    ctx.set_ref("Viewport")
    ctx.window_focus("")
    info = ctx.window_info("")
    w = info.window
    ctx.mouse_move_to_pos(imgui.ImVec2(w.pos.x + w.size.x * 0.5, w.pos.y + w.size.y * 0.6))
    ctx.yield_(2)


def viewport_pixels(ctx, ed) -> np.ndarray:
    ed.request_pixels()
    ctx.yield_(2)
    return ed.pixels


def hold(ctx, key, frames=20) -> None:
    ctx.key_down(key)
    ctx.yield_(frames)
    ctx.key_up(key)
    ctx.yield_(1)


def click_timeline(ctx, fraction: float):
    """Click the timeline's scrub bar at `fraction` of its width, as a person scrubs; its
    rectangle."""
    ctx.set_ref("Timeline")
    bar = ctx.item_info("scrub").rect_full
    ctx.mouse_move_to_pos(imgui.ImVec2(bar.min.x + (bar.max.x - bar.min.x) * fraction, (bar.min.y + bar.max.y) / 2))
    ctx.mouse_click(0)
    ctx.yield_(3)
    return bar


def test_open_assign_and_move(shots, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)  # no native dialog: the path popup
    ed = Editor(demo_clips=False, ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        open_through_menu(ctx, FILE_A, ed)
        open_through_menu(ctx, FILE_B, ed)
        seen["bin"] = [i.name for i in st.bin]
        # give them to A and B by hand, the other way round from the automatic placement
        ctx.set_ref("Clip Bin")
        ctx.item_click("**/B##bin0")
        ctx.item_click("**/A##bin1")
        ctx.yield_(3)
        seen["A"], seen["B"] = st.actors["A"].item.name, st.actors["B"].item.name
        testing.capture(ctx, str(shots / "01_two_clips.png"))
        img = read_png(shots / "01_two_clips.png")
        vp = ctx.window_info("//Viewport").window
        y0, x0 = int(vp.pos.y), int(vp.pos.x)
        crop = img[y0 : y0 + int(vp.size.y), x0 : x0 + int(vp.size.x)]
        seen["pixels"] = {k: color_pixels(crop, c) for k, c in ACTOR_COLORS.items()}

        # N toggles the display mode and changes the viewport's pixels
        hover_viewport(ctx)
        before = viewport_pixels(ctx, ed)
        mode0 = st.view.mode
        ctx.key_press(imgui.Key.n)
        ctx.yield_(3)
        seen["mode"] = (mode0, st.view.mode)
        seen["mode_pixels_changed"] = float(np.abs(viewport_pixels(ctx, ed).astype(int) - before).mean())
        testing.capture(ctx, str(shots / "02_numbered_points.png"))
        ctx.key_press(imgui.Key.n)
        ctx.yield_(2)

        # select A only, I J K L move A and not B
        ctx.set_ref("Viewport")
        ctx.item_check("Actor A")
        ctx.item_uncheck("Actor B")
        hover_viewport(ctx)
        a0, b0 = st.actors["A"].offset.copy(), st.actors["B"].offset.copy()
        moves = {}
        for key in (imgui.Key.i, imgui.Key.j, imgui.Key.k, imgui.Key.l):
            p = st.actors["A"].offset.copy()
            hold(ctx, key)
            moves[key] = st.actors["A"].offset - p
        seen["a_moved"] = np.linalg.norm(st.actors["A"].offset - a0) + sum(np.linalg.norm(m) for m in moves.values())
        seen["b_moved"] = float(np.linalg.norm(st.actors["B"].offset - b0))
        seen["moves"] = moves
        seen["cam_fwd"] = st.view.camera.forward_ground()[[0, 2]]

        # W A S D move the camera's target, Up/Down its distance
        cam = st.view.camera
        for name in "wsad":
            t = cam.target.copy()
            hold(ctx, getattr(imgui.Key, name), 10)
            seen[f"cam_{name}"] = (cam.target - t)[[0, 2]]
        d = cam.distance
        hold(ctx, imgui.Key.up_arrow, 10)
        seen["dolly_in"] = cam.distance - d
        d = cam.distance
        hold(ctx, imgui.Key.down_arrow, 10)
        seen["dolly_out"] = cam.distance - d
        testing.capture(ctx, str(shots / "03_moved.png"))

    run(ed, test)
    assert seen["bin"] == [BVH_A, BVH_B]
    assert (seen["A"], seen["B"]) == (BVH_B, BVH_A)
    assert seen["pixels"]["A"] > 200 and seen["pixels"]["B"] > 200, seen["pixels"]
    assert seen["mode"] == ("stick", "points")
    assert seen["mode_pixels_changed"] > 0.05
    assert seen["a_moved"] > 0.2 and seen["b_moved"] == 0.0
    fwd = seen["cam_fwd"]
    i, k = seen["moves"][imgui.Key.i], seen["moves"][imgui.Key.k]
    assert np.dot(i, fwd) > 0.1 and np.dot(k, fwd) < -0.1  # I away from the camera, K towards
    assert np.dot(seen["cam_w"], fwd) > 0 and np.dot(seen["cam_s"], fwd) < 0
    right = np.array([-fwd[1], fwd[0]])
    assert np.dot(seen["cam_a"], right) < 0 < np.dot(seen["cam_d"], right)
    assert seen["dolly_in"] < 0 < seen["dolly_out"]


def test_scrub_shows_fk_of_that_frame_and_play_advances(shots):
    ed = Editor([FILE_A, FILE_B], ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        wait_for_jobs(ctx, ed)
        bar = click_timeline(ctx, 0.37)
        a = st.actors["A"]
        f = a.frame_at(st.playback.time)
        seen["frame"] = f
        mx = imgui.get_io().mouse_pos.x  # where the mouse really is (whole pixels)
        seen["expected_frame"] = int(round((mx - bar.min.x) / (bar.max.x - bar.min.x) * (a.motion.n_frames - 1)))
        shown = {act.label: pos for act, pos, _ in viewport.figures(st)}
        expect = (fk.frame(a.motion, f) - a.origin) * a.motion.meters_per_unit * st.view.actor_size
        expect[:, [0, 2]] += a.offset
        seen["pose_err"] = float(np.abs(shown["A"] - expect).max())
        # an independent check of the FK itself: the world positions of all frames, row f
        seen["fk_err"] = float(np.abs(fk.positions(a.motion)[f] - fk.frame(a.motion, f)).max())
        b = st.actors["B"]
        seen["b_frame"] = (b.frame_at(st.playback.time), int(np.floor(st.playback.time * b.motion.fps + 1e-6)))
        testing.capture(ctx, str(shots / "04_scrubbed.png"))

        ctx.item_input_value("Speed", 2.0)
        t0 = st.playback.time
        elapsed = [0.0]
        ed.on_frame = lambda e: elapsed.__setitem__(
            0, elapsed[0] + (imgui.get_io().delta_time if e.state.playback.playing else 0)
        )
        ctx.item_click("###play")
        ctx.yield_(40)
        ctx.item_click("###play")
        ed.on_frame = None
        seen["advanced"] = st.playback.time - t0
        seen["elapsed"] = elapsed[0]
        seen["speed"] = st.playback.speed
        ctx.key_press(imgui.Key.space)
        ctx.yield_(2)
        seen["space_plays"] = st.playback.playing
        ctx.key_press(imgui.Key.space)
        ctx.yield_(2)
        f0 = a.frame_at(st.playback.time)
        ctx.item_click("+1")
        seen["step"] = a.frame_at(st.playback.time) - f0

    run(ed, test)
    assert abs(seen["frame"] - seen["expected_frame"]) <= 1
    assert seen["pose_err"] < 1e-9 and seen["fk_err"] < 1e-9
    assert seen["b_frame"][0] == seen["b_frame"][1]
    assert seen["speed"] == pytest.approx(2.0)
    assert seen["elapsed"] > 0.1
    assert seen["advanced"] == pytest.approx(2.0 * seen["elapsed"], rel=0.15, abs=0.05)
    assert seen["space_plays"] is True
    assert seen["step"] == 1


def test_dropped_broken_file_is_reported_and_editor_keeps_running(shots, tmp_path):
    broken = tmp_path / "broken_take.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n")
    ed = Editor(ini_path=None)  # demo clips
    st = ed.state
    seen = {}

    def test(ctx):
        wait_for_jobs(ctx, ed)
        ed.on_drop([str(broken).encode()])  # what the window's drop callback calls
        settle(ctx, ed)  # the files open in the background
        wait_for_jobs(ctx, ed)
        seen["last"] = st.bin[-1]
        seen["status"] = st.status
        testing.capture(ctx, str(shots / "05_broken_dropped.png"))
        ctx.set_ref("Timeline")
        ctx.item_click("###play")
        ctx.yield_(10)
        seen["playing"] = st.playback.playing and st.playback.time > 0
        ed.on_drop([str(fixture_file("trc", "walk_mm.trc")).encode()])
        ctx.yield_(3)
        wait_for_jobs(ctx, ed)
        ctx.set_ref("Clip Bin")
        ctx.item_click(f"**/A##bin{len(st.bin) - 1}")
        ctx.yield_(3)
        figs = viewport.figures(st)
        seen["trc_bones"] = [len(f.bones) for a, _, f in figs if a.label == "A"][0]
        testing.capture(ctx, str(shots / "06_trc_points.png"))

    run(ed, test)
    item = seen["last"]
    assert not item.ok and item.name == "broken_take.bvh"
    assert f"{broken}:4:" in item.error and "OFFSET" in item.error
    assert "broken_take.bvh" in seen["status"]
    assert seen["playing"]
    assert seen["trc_bones"] == 0


def test_layout_is_remembered(tmp_path):
    ini = tmp_path / "seam.ini"
    ed = Editor(ini_path=str(ini))

    def test(ctx):
        settle(ctx, ed)  # the files open in the background

    run(ed, test)
    text = ini.read_text()
    assert "[Window][Viewport]" in text and "[Window][Compression]" in text and "DockId" in text


def test_screenshot_command(tmp_path):
    out = tmp_path / "shot.png"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "app.cli",
            "--screenshot",
            str(out),
            "--frame",
            "300",
            "--size",
            "960x540",
            str(FILE_A),
            str(FILE_B),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    img = read_png(out)
    assert img.shape[:2] == (540, 960)
    assert color_pixels(img, ACTOR_COLORS["A"]) > 100 and color_pixels(img, ACTOR_COLORS["B"]) > 100


def test_compression_preview(shots):
    ed = Editor([demo_file("demo_box_turn")], size=(1600, 960), ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        wait_for_jobs(ctx, ed)
        ctx.set_ref("Compression")
        ctx.item_input_value("**/cm##bound", 0.05)
        f0 = ed.frames
        ctx.item_click("**/Compress")
        ctx.yield_(2)
        seen["started"] = st.compression.running or st.compression.result is not None
        for _ in range(2000):  # the editor keeps drawing while the worker encodes
            if not st.compression.running and st.compression.result is not None:
                break
            ctx.yield_()
        seen["frames_while_encoding"] = ed.frames - f0
        ctx.yield_(3)
        r = st.compression.result
        seen["result"] = r
        seen["b_is_decoded"] = st.actors["B"].motion is (r.decoded if r else None)
        seen["a_is_source"] = st.actors["A"].motion is (r.source if r else None)
        seen["overlaid"] = np.allclose(st.actors["A"].offset, st.actors["B"].offset)
        click_timeline(ctx, 0.6)
        b = st.actors["B"]
        seen["errors_now"] = st.preview_errors(b)
        seen["frame"] = b.frame_at(st.playback.time)
        figs = {a.label: f for a, _, f in viewport.figures(st)}
        seen["colored"] = figs["B"].joint_colors is not None and figs["A"].joint_colors is None
        testing.capture(ctx, str(shots / "07_compression_preview.png"))
        img = read_png(shots / "07_compression_preview.png")
        vp = ctx.window_info("//Viewport").window
        y0, x0 = int(vp.pos.y), int(vp.pos.x)
        crop = img[y0 : y0 + int(vp.size.y), x0 : x0 + int(vp.size.x)]
        seen["pixels"] = {k: color_pixels(crop, c) for k, c in ACTOR_COLORS.items()}

    run(ed, test)
    r = seen["result"]
    assert seen["started"] and r is not None
    assert seen["frames_while_encoding"] > 5
    assert seen["b_is_decoded"] and seen["a_is_source"] and seen["overlaid"]
    assert r.bound_cm == pytest.approx(0.05) and r.error.max <= 0.05
    assert r.size.ratio > 1
    np.testing.assert_allclose(seen["errors_now"], r.error.per_joint_frame[seen["frame"]])
    assert seen["colored"]
    # overlaid within 0.05 cm, the decoded B covers the original A (its bones are drawn a
    # little thicker): A's colour shows only at the edges, never in patches along the bones
    px = seen["pixels"]
    assert px["B"] > 1000 and px["B"] > 2 * px["A"], px


def test_foot_slide_inspection_and_ik_toggle(shots):
    ed = Editor([demo_file("demo_box_turn")], size=(1600, 960), ini_path=None)
    st = ed.state
    seen = {}

    def wait(ctx, done, frames=3000):
        for _ in range(frames):
            if done():
                return True
            ctx.yield_()
        return False

    def test(ctx):
        wait_for_jobs(ctx, ed)
        ctx.set_ref("Compression")
        ctx.item_input_value("**/cm##bound", 1.0)
        ctx.item_click("**/Compress")
        seen["compressed"] = wait(ctx, lambda: st.compression.result is not None and not st.compression.running)
        ctx.yield_(3)
        b = st.actors["B"]
        seen["slide_decoded"] = st.slide_analysis(b).report.cm_per_contact_frame
        seen["slide_original"] = st.slide_analysis(st.actors["A"]).report.cm_per_contact_frame
        ctx.set_ref("Foot slide")
        ctx.window_focus("")
        ctx.item_check("**/IK correction on B")
        seen["repaired"] = wait(ctx, lambda: st.footslide.repaired(st.compression.result.decoded) is not None)
        ctx.yield_(3)
        seen["b_repaired"] = b.motion is st.footslide.repaired(st.compression.result.decoded)
        seen["slide_ik"] = st.slide_analysis(b).report.cm_per_contact_frame
        worst = st.slide_analysis(st.actors["A"]).report.worst(1)[0]
        ctx.item_click("**/A##worstA0")
        ctx.yield_(2)
        seen["jumped"] = (st.actors["A"].frame_at(st.playback.time), worst.start)
        ctx.set_ref("Viewport")
        seen["overlay"] = len(viewport.slide_overlay(st))
        testing.capture(ctx, str(shots / "08_foot_slide.png"))
        ctx.set_ref("Foot slide")
        ctx.item_uncheck("**/IK correction on B")
        ctx.yield_(3)
        seen["b_back"] = b.motion is st.compression.result.decoded

    run(ed, test)
    assert seen["compressed"] and seen["repaired"] and seen["b_repaired"] and seen["b_back"]
    assert seen["slide_ik"] < seen["slide_decoded"]
    assert seen["slide_ik"] <= seen["slide_original"] + 0.05
    assert seen["jumped"][0] == seen["jumped"][1]
    assert seen["overlay"] > 0


def test_foot_slide_caches_let_go_of_clips():
    import gc

    from app.footslide_view import FootSlideView
    from core import demo

    view = FootSlideView()
    clip = demo.step_touch().clip.slice(0, 120)
    a = view.analysis(clip)
    assert view.analysis(clip) is a and len(view._cache) == 1
    view._repaired[clip] = clip.slice(0, 10)
    del clip, a
    gc.collect()
    assert len(view._cache) == 0 and len(view._repaired) == 0


def test_b_shows_over_a_where_they_coincide(shots):
    """The same clip on A and B, one on the other (what an overlay is): B is drawn over A
    along every bone, not in patches where depth fights (which one wins a tie is otherwise
    the rasteriser's whim)."""
    ed = Editor([FILE_A], size=(1280, 800), ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        wait_for_jobs(ctx, ed)
        st.assign(st.bin[0], "A")
        st.assign(st.bin[0], "B")
        a, b = st.actors["A"], st.actors["B"]
        b.origin, b.offset = a.origin.copy(), a.offset.copy()
        st.frame_camera()
        ctx.yield_(3)
        img = viewport_pixels(ctx, ed)
        testing.capture(ctx, str(shots / "13_b_over_a.png"))
        seen["pixels"] = {k: color_pixels(img, c) for k, c in ACTOR_COLORS.items()}

    run(ed, test)
    px = seen["pixels"]
    assert px["B"] > 2000 and px["A"] < 0.1 * px["B"], px
