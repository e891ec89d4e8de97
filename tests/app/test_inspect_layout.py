"""Joint inspection in the viewport and the Inspector; every panel in its busiest state at
1280x720: nothing cut off, and a tooltip on every control."""

from __future__ import annotations

import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing
from scipy.spatial.transform import Rotation

from app.main import Editor
from app.panels import tips, viewport
from app.panels import viewport_marks as marks
from core import fk
from tests.app.drive import hover_viewport, run, settle
from tests.app.test_previews import compress, wait
from tests.conftest import demo_file, fixture_file

PANELS = ("Clip Bin", "Viewport", "Inspector", "Compression", "Foot slide")


def joint_on_screen(ctx, ed, label: str, joint: int) -> imgui.ImVec2:
    """Where the viewport draws `joint` of actor `label`, in screen pixels."""
    st = ed.state
    a = st.actors[label]
    pos = a.world_positions(a.frame_at(st.playback.time), st.view.actor_size)[joint]
    w, h = ed.renderer.size
    px, _ = st.view.camera.project(pos[None], w, h)
    view = ctx.item_info("//Viewport/##view").rect_full
    return imgui.ImVec2(view.min.x + px[0, 0], view.min.y + px[0, 1])


def quick_tooltips(ctx) -> None:
    """Tooltips at once (a person waits 0.3 s for one; a test of every control need not),
    and time for a long test (the Test Engine's watchdog stops a test at 60 s)."""
    style = imgui.get_style()
    style.hover_stationary_delay = style.hover_delay_short = 0.0
    imgui.test_engine.get_io(ctx.engine).config_watchdog_kill_test = 600.0


def hover_tip(ctx, pos: imgui.ImVec2, frames: int = 15) -> str:
    tips.last_shown[0] = ""
    ctx.mouse_move_to_pos(pos)
    ctx.yield_(frames)
    return tips.last_shown[0]


def test_click_a_joint_to_inspect_it(shots):
    ed = Editor([demo_file("demo_step_touch")], ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        st.set_frame(200)
        hover_viewport(ctx)
        ctx.key_press(imgui.Key.f)  # framed now: the camera stands still while the mouse aims
        ctx.yield_(2)
        a = st.actors["A"]
        j = a.motion.skeleton.index("LeftForeArm")
        at = joint_on_screen(ctx, ed, "A", j)
        seen["hover"] = hover_tip(ctx, at)
        ctx.mouse_click(0)
        ctx.yield_(3)
        seen["picked"] = (st.picked.label, st.picked.joint)
        seen["info"] = st.joint_info()
        seen["trail"] = viewport.trail_overlay(st)
        seen["place"] = (a.origin.copy(), a.offset.copy(), a.motion.meters_per_unit * st.view.actor_size)
        testing.capture(ctx, str(shots / "50_joint_inspected.png"))
        ctx.key_press(imgui.Key.n)  # numbered points: names on hover
        ctx.yield_(2)
        k = a.motion.skeleton.index("RightFoot")
        seen["points_hover"] = hover_tip(ctx, joint_on_screen(ctx, ed, "A", k))
        seen["labels"] = list(marks.drawn_labels)
        testing.capture(ctx, str(shots / "51_numbered_points_hover.png"))
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(2)
        seen["let_go"] = st.picked
        ctx.mouse_move_to_pos(imgui.ImVec2(at.x + 300, at.y - 150))  # empty space
        ctx.mouse_click(0)
        seen["empty_click"] = st.picked

        # TRC markers: their names drawn, and on hover
        ed.on_drop([str(fixture_file("trc", "walk_mm.trc")).encode()])
        settle(ctx, ed)
        st.assign(st.bin[-1], "A")
        ctx.yield_(20)
        m = st.actors["A"].motion
        seen["markers"] = list(m.names)
        seen["marker_hover"] = hover_tip(ctx, joint_on_screen(ctx, ed, "A", 0))
        seen["marker_labels"] = [t for t, *_ in marks.drawn_labels]
        testing.capture(ctx, str(shots / "52_trc_marker_names.png"))

    run(ed, test)
    clip = st.bin[0].motion
    j = clip.skeleton.index("LeftForeArm")
    assert "LeftForeArm" in seen["hover"] and seen["picked"] == ("A", j)
    info = seen["info"]
    assert info["name"] == "LeftForeArm" and info["parent"] == f"LeftArm ({clip.skeleton.index('LeftArm')})"
    f = info["frame"]
    assert f == 200
    q = clip.rotations[f, j]
    expect = Rotation.from_quat(q, scalar_first=True).as_euler(clip.skeleton.rotation_order(j), degrees=True)
    np.testing.assert_allclose(info["rotation"], expect, atol=1e-6)
    origin, offset, scale = seen["place"]

    def world(p):  # file units to the editor's world, independently of Actor.to_world
        w = (p - origin) * scale
        w[..., 0] += offset[0]
        w[..., 2] += offset[1]
        return w

    every = fk.positions(clip)
    np.testing.assert_allclose(info["file"], every[f, j], atol=1e-9)
    np.testing.assert_allclose(info["world_m"], world(every[f, j]), atol=1e-9)
    v = seen["trail"][:, :3]  # segments: a second before and after frame 200, at 60 fps
    np.testing.assert_allclose(np.r_[v[0::2], v[-1:]], world(every[f - 60 : f + 61, j]), atol=1e-9)
    assert "RightFoot" in seen["points_hover"]
    labels = seen["labels"]  # numbered points: many numbers, none drawn over another
    assert len(labels) >= 12, labels
    for k, (_, x, y, w, h) in enumerate(labels):
        for _, x2, y2, w2, h2 in labels[k + 1 :]:
            assert x + w <= x2 or x2 + w2 <= x or y + h <= y2 or y2 + h2 <= y, (labels[k], (x2, y2, w2, h2))
    assert set(seen["marker_labels"]) <= set(seen["markers"]) and seen["marker_labels"]  # names, not numbers
    assert seen["let_go"] is None and seen["empty_click"] is None
    assert seen["markers"][0] in seen["marker_hover"], (seen["markers"][:3], seen["marker_hover"])


def busiest(ctx, ed) -> None:
    """Every panel with the most it shows: two compression results, B corrected by IK, a
    joint inspected, a failed file in the bin, long names."""
    st = ed.state
    ctx.yield_(3)
    assert compress(ctx, st, "seam", 1.0) and compress(ctx, st, "seam", 0.5)
    ctx.set_ref("Foot slide")
    ctx.window_focus("")
    ctx.item_check("**/IK correction on B")
    assert wait(ctx, lambda: st.footslide.repaired(st.result_for(st.actors["B"]).decoded) is not None)
    ctx.yield_(3)
    st.set_frame(250)
    hover_viewport(ctx)
    ctx.key_press(imgui.Key.f)
    ctx.yield_(2)
    j = st.actors["A"].motion.skeleton.index("RightHandIndex1_End")
    ctx.mouse_move_to_pos(joint_on_screen(ctx, ed, "A", j))
    ctx.mouse_click(0)
    ctx.yield_(3)
    assert st.picked is not None


@pytest.mark.slow  # a sweep: every control of every panel hovered (65 s); CI runs it
def test_every_panel_fits_at_1280x720_and_every_control_explains_itself(shots, tmp_path):
    broken = tmp_path / "a_capture_file_with_a_really_rather_long_name_take_0042.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n")
    ed = Editor([demo_file("demo_box_turn"), broken], ini_path=None)  # 1280x720
    seen = {"silent": [], "overflow": {}}

    def test(ctx):
        quick_tooltips(ctx)
        busiest(ctx, ed)
        for name in PANELS:
            ctx.set_ref(name)
            ctx.window_focus("")
            ctx.yield_(2)
            w = ctx.window_info(f"//{name}").window
            assert w is not None, name
            inner = w.inner_rect.max.x - w.inner_rect.min.x
            # what the content would need against what the panel has (no horizontal scrolling)
            seen["overflow"][name] = w.content_size_ideal.x - (inner - 2 * imgui.get_style().window_padding.x)
            shot = f"6{PANELS.index(name)}_{name.replace(' ', '_').lower()}"
            testing.capture(ctx, str(shots / f"{shot}.png"), window=name)
            items = imgui.test_engine.TestItemList()
            ctx.gather_items(items, ctx.get_ref(), -1)
            view = ctx.item_info("//Viewport/##view").id_ if name == "Viewport" else None
            for k in range(items.get_size()):
                item = items.get_by_index(k)
                if item.id_ == view:  # the view itself: its tooltip is the joint under the mouse
                    continue
                ctx.scroll_to_item(imgui.test_engine.TestRef(item.id_), imgui.internal.Axis.y)
                info = ctx.item_info(imgui.test_engine.TestRef(item.id_))
                r = info.rect_clipped
                if r.max.y - r.min.y < 2:  # a scrollbar's or a table's own item
                    continue
                text = hover_tip(ctx, imgui.ImVec2((r.min.x + r.max.x) / 2, (r.min.y + r.max.y) / 2), 3)
                if not text:
                    box = (int(r.min.x), int(r.min.y), int(r.max.x), int(r.max.y))
                    seen["silent"].append((name, hex(item.id_), box))
            ctx.scroll_to_bottom("")
            testing.capture(ctx, str(shots / f"{shot}_end.png"), window=name)
            ctx.scroll_to_top("")
        testing.capture(ctx, str(shots / "60_busiest_1280x720.png"))
        # a tooltip quotes the key from the one list the Help overlay shows
        ctx.set_ref("Viewport")
        seen["frame_tip"] = hover_tip(ctx, ctx.item_info("**/Frame (F)").rect_full.get_center())

    run(ed, test)
    assert not seen["silent"], seen["silent"]
    assert all(v <= 1 for v in seen["overflow"].values()), list(seen["overflow"].items())
    assert seen["frame_tip"].endswith(f"({tips.keys('frame')})")
