"""The viewport's camera as an animator uses it: it follows a dancer who travels, orbits and
pans with the mouse at a usable speed, has front/side/top views and a floor toggle, and
points at an actor that is out of view."""

from __future__ import annotations

import math

import numpy as np
from imgui_bundle import imgui

from app.main import Editor
from app.render.camera import TOP_PITCH
from app.state import ACTOR_COLORS
from core import demo
from core.io import bvh
from tests.app.conftest import color_pixels
from tests.app.drive import capture_window, drag, hold, hover_viewport, projected_box, run, settle, viewport_pixels
from tests.conftest import demo_file

BACKGROUND = np.array([0.115, 0.125, 0.145]) * 255


def walk_file(tmp_path):
    """A long travelling take made here: about 40 m of walking, weaving, in 3294 frames."""
    path = tmp_path / "demo_walk.bvh"
    bvh.write(demo.walk().clip, path)
    return path


def floor_share(img: np.ndarray) -> float:
    """Share of the pixels of the lowest fifth of a view that are not background (the grid)."""
    low = img[int(img.shape[0] * 0.8) :, :, :3].astype(float)
    return float((np.abs(low - BACKGROUND).max(axis=-1) > 12).mean())


def test_follow_camera_keeps_a_travelling_take_framed(shots, tmp_path):
    ed = Editor([walk_file(tmp_path)], ini_path=None)  # 1280x720, the default
    st = ed.state
    seen = {"low": 1.0, "outside": 0.0, "frames": 0}

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        a = st.actors["A"]
        st.playback.speed = 4.0
        start = a.world_positions(0, 1.0)[0].copy()
        hover_viewport(ctx)
        ctx.set_ref("Timeline")  # the transport keys work wherever the focus is
        ctx.window_focus("")
        ctx.key_press(imgui.Key.space)
        while a.frame_at(st.playback.time) < 2000 and st.playback.playing:
            ctx.yield_()
            lo, hi = projected_box(ed, a)
            w, h = ed.renderer.size
            seen["outside"] = max(seen["outside"], -lo.min(), hi[0] - w, hi[1] - h)
            seen["low"] = min(seen["low"], (hi[1] - lo[1]) / h)
            seen["frames"] += 1
            if seen["frames"] == 60:
                capture_window(ctx, shots / "20_follow_walk_early.png")
        ctx.key_press(imgui.Key.space)
        ctx.yield_(2)
        seen["frame"] = a.frame_at(st.playback.time)
        seen["travel"] = float(np.linalg.norm((a.world_positions(seen["frame"], 1.0)[0] - start)[[0, 2]]))
        view = capture_window(ctx, shots / "21_follow_walk_frame2000.png")
        seen["floor_there"] = floor_share(view)
        seen["dancer_px"] = color_pixels(view, ACTOR_COLORS["A"])

        # follow off (C): the dancer walks out of the shot, and an arrow at the edge points to him
        hover_viewport(ctx)
        ctx.key_press(imgui.Key.c)
        seen["follow_off"] = not st.view.follow.on
        ctx.key_press(imgui.Key.space)
        for _ in range(2000):
            lo, hi = projected_box(ed, a)
            w, h = ed.renderer.size
            if hi[0] < 0 or lo[0] > w or hi[1] < 0 or lo[1] > h:
                break
            ctx.yield_()
        ctx.key_press(imgui.Key.space)
        ctx.yield_(3)
        lo, hi = projected_box(ed, a)
        w, h = ed.renderer.size
        seen["gone"] = bool(hi[0] < 0 or lo[0] > w or hi[1] < 0 or lo[1] > h)
        view = capture_window(ctx, shots / "22_out_of_view_arrow.png")
        seen["arrow_px"] = color_pixels(view, ACTOR_COLORS["A"])

    run(ed, test)
    assert seen["frame"] >= 2000 and seen["travel"] > 20.0, seen  # it is a travelling take
    assert seen["outside"] <= 0.0, seen  # every frame: the whole pose in the view ...
    assert seen["low"] >= 0.25, seen  # ... at a quarter of its height or more
    assert seen["floor_there"] > 0.01, seen  # the floor is under him 25 m from the start
    assert seen["dancer_px"] > 2000, seen
    assert seen["follow_off"] and seen["gone"], seen
    assert 30 < seen["arrow_px"] < 1500, seen  # the arrow and its label, not the dancer


def test_orbit_pan_views_and_floor(shots):
    ed = Editor([demo_file("demo_step_touch")], ini_path=None)
    st = ed.state
    cam = st.view.camera
    seen = {}

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        c = hover_viewport(ctx)
        yaw, pitch = cam.yaw, cam.pitch
        drag(ctx, c, 200, 0, button=1)  # right-drag
        seen["orbit_yaw"] = math.remainder(cam.yaw - yaw, 2 * math.pi)
        yaw = cam.yaw
        drag(ctx, c, 0, 100, button=2)  # middle-drag, as in Blender
        seen["orbit_mid"] = (math.remainder(cam.yaw - yaw, 2 * math.pi), cam.pitch - pitch)
        seen["follow_kept"] = st.view.follow.active
        t = cam.target.copy()
        drag(ctx, c, -150, 0, button=1, shift=True)  # Shift+drag pans
        seen["pan"] = float(np.linalg.norm(cam.target - t))
        seen["paused"] = st.view.follow.paused
        ctx.key_press(imgui.Key.f)
        ctx.yield_(2)
        seen["resumed"] = st.view.follow.active
        lo, hi = projected_box(ed, st.actors["A"])
        w, h = ed.renderer.size
        seen["framed"] = ((lo + hi) / 2 - (w / 2, h / 2), (hi[1] - lo[1]) / h)

        views = {}
        K = imgui.Key
        for key, ctrl in ((K._1, False), (K.keypad3, False), (K._7, False), (K._1, True)):
            if ctrl:
                ctx.key_down(imgui.Key.mod_ctrl)
            ctx.key_press(key)
            if ctrl:
                ctx.key_up(imgui.Key.mod_ctrl)
            ctx.yield_(2)
            views[(int(key), ctrl)] = (cam.yaw, cam.pitch)
            if key == imgui.Key._7:
                capture_window(ctx, shots / "23_top_view.png")
                lo, hi = projected_box(ed, st.actors["A"])
                seen["top_in_view"] = bool(lo.min() >= 0 and hi[0] <= w and hi[1] <= h)
        seen["views"] = views
        ctx.key_press(imgui.Key._1)
        ctx.yield_(30)  # the follow camera settles
        cam.pitch = 0.3  # a little above, to see the floor
        ctx.yield_(30)
        seen["floor_on"] = floor_share(viewport_pixels(ctx, ed))
        ctx.key_press(imgui.Key.g)
        ctx.yield_(2)
        seen["floor_off"] = floor_share(viewport_pixels(ctx, ed))
        seen["floor_flag"] = st.view.show_floor
        capture_window(ctx, shots / "24_no_floor.png")
        ctx.key_press(imgui.Key.g)
        hold(ctx, imgui.Key.w, 10)  # W A S D pan over the ground: following waits
        seen["w_paused"] = st.view.follow.paused

    run(ed, test)
    assert abs(abs(seen["orbit_yaw"]) - math.radians(45)) < math.radians(4), seen  # 200 px ~ 45 degrees
    assert seen["orbit_yaw"] < 0  # dragging right turns the view to the right
    assert abs(seen["orbit_mid"][1] - 100 * 0.0039) < 0.03 and abs(seen["orbit_mid"][0]) < 1e-9, seen
    assert seen["follow_kept"]  # orbiting keeps following
    assert seen["pan"] > 0.3 and seen["paused"] and seen["resumed"], seen
    offset, height = seen["framed"]
    assert np.abs(offset).max() < 60 and 0.3 < height < 0.6, seen
    v = seen["views"]
    assert v[(int(imgui.Key._1), False)] == (0.0, 0.0)
    assert v[(int(imgui.Key.keypad3), False)] == (math.pi / 2, 0.0)
    assert v[(int(imgui.Key._7), False)][1] == TOP_PITCH and seen["top_in_view"]
    assert v[(int(imgui.Key._1), True)] == (math.pi, 0.0)
    assert seen["floor_on"] > 0.01 and seen["floor_off"] < 0.001 and seen["floor_flag"] is False, seen
    assert seen["w_paused"]
