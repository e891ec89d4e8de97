"""The Match view in the real editor, on the demo clips: the grid of A's out-points against
B's in-points around the selected transition's cut; hovering a cell puts the actors in
its two poses, a click cuts there (one undo step), Snap and M move the cut to what
core.transition.match.snap says, and the grid follows a dragged cut within the frame.
A grid too large for a frame is computed in the background (progress, Cancel) while the
last one stays; a pair of clips that cannot match says why in one line."""

from __future__ import annotations

import statistics
import threading
import time

import numpy as np
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app import match_view
from app.main import Editor
from app.panels import match as match_panel
from app.panels import tips, viewport
from core import fk
from core.motion_root import body_joints
from core.transition import match
from tests.app.conftest import color_pixels, read_png
from tests.app.drive import run, settle
from tests.conftest import fixture_file

A_OUT, B_IN = 400, 100  # the cut the tests start from: mid-clip in both demo phrases


def build(ctx, ed: Editor) -> None:
    """The two demo phrases cut one after the other, A out at A_OUT and B in at B_IN."""
    st = ed.state
    ctx.yield_(3)
    st.add_cut(st.bin[0])
    st.add_cut(st.bin[1])
    st.edit_sequence(st.edit.sequence.with_cut(0, end=A_OUT).with_cut(1, start=B_IN), "cut")
    settle(ctx, ed)


def wait_grid(ctx, ed: Editor, frames: int = 600) -> None:
    mv = ed.state.match
    for _ in range(frames):
        ctx.yield_(1)
        p = match_panel.selected(ed.state)
        if mv.shown is not None and not mv.busy and isinstance(p, match_view.CutPoints):
            if mv.shown.is_for(p.a, p.b, mv.ranges(p)):
                break
    ctx.yield_(2)


def wait_snap(ctx, st, frames: int = 600) -> None:
    """Until the snap's job has handed its answer back."""
    ctx.yield_(1)
    for _ in range(frames):
        if not st.jobs.busy("snap"):
            break
        ctx.yield_(1)
    ctx.yield_(2)


def at(drawn: dict, a_out: float, b_in: float) -> tuple[float, float]:
    """Where a heat map as drawn shows A's frame a_out against B's b_in (A runs down)."""
    x, y, w, h = drawn["area"]
    (x0, x1), (y0, y1) = drawn["x"], drawn["y"]
    return x + (b_in - x0) / (x1 - x0) * w, y + (a_out - y0) / (y1 - y0) * h


def cell_pixel(a_out: float, b_in: float) -> imgui.ImVec2:
    return imgui.ImVec2(*at(match_panel.drawn, a_out, b_in))


def colourful(img: np.ndarray) -> np.ndarray:
    """Pixels of a colour, not a grey (text, the panel's background)."""
    return (img.max(axis=2).astype(int) - img.min(axis=2)) > 40


def window_rect(ctx, name: str) -> tuple[float, float, float, float]:
    w = ctx.window_info(f"//{name}").window
    return w.pos.x, w.pos.y, w.pos.x + w.size.x, w.pos.y + w.size.y


def fits(ctx, name: str) -> float:
    """What the panel's content would need beyond the width it has (pixels)."""
    w = ctx.window_info(f"//{name}").window
    inner = w.inner_rect.max.x - w.inner_rect.min.x
    return w.content_size_ideal.x - (inner - 2 * imgui.get_style().window_padding.x)


def cuts(st) -> tuple[int, int]:
    c = st.edit.sequence.cuts
    return c[0].end, c[1].start


def relative_pose(positions: np.ndarray, clip) -> np.ndarray:
    """A pose about its hips (the ground point under them, and its floor, differ by place)."""
    hips = positions[body_joints(clip.skeleton)[0]]
    return positions - hips


def timed_panel(monkeypatch) -> list[tuple[float, int]]:
    """The Match panel's time per frame it is drawn, with how many grids it had computed."""
    times: list[tuple[float, int]] = []
    show = match_panel.show

    def timed(state, actions):
        t = time.perf_counter()
        show(state, actions)
        times.append((time.perf_counter() - t, state.match.computed))

    monkeypatch.setattr(match_panel, "show", timed)
    return times


def test_match_view_hover_click_snap_key_and_drag(shots, monkeypatch):
    times = timed_panel(monkeypatch)
    ed = Editor(ini_path=None, config_dir=None)  # 1280x720, the demo clips
    st = ed.state
    seen: dict = {}
    empty, grid, hovered = shots / "80_match_empty.png", shots / "81_match_grid.png", shots / "82_match_hover.png"

    def test(ctx):
        build(ctx, ed)
        # no transition selected and the playhead in cut 1: the panel says what to do
        st.playback.time = 0.0
        ctx.yield_(3)
        seen["none"] = (match_panel.selected(st), st.match.computed)
        seen["window"] = window_rect(ctx, "Match")
        testing.capture(ctx, str(empty))
        # the transition clicked on the timeline: its grid
        ctx.set_ref("Timeline")
        ctx.item_click("transition0")
        wait_grid(ctx, ed)
        seen["shown"] = st.match.shown
        seen["drawn"] = dict(match_panel.drawn)
        seen["layout"] = {n: window_rect(ctx, n) for n in ("Match", "Viewport", "Timeline")}
        seen["overflow"] = fits(ctx, "Match")
        ctx.mouse_move_to_pos(imgui.ImVec2(100, 300))  # over the bin: no tooltip on the map
        ctx.yield_(3)
        testing.capture(ctx, str(grid))
        # hover the best match (1): its frames, and the actors in its poses
        x, y = match_panel.drawn["markers"][0]
        ctx.mouse_move_to_pos(imgui.ImVec2(x, y))
        ctx.yield_(3)
        seen["hover_best"] = st.match.hovered(imgui.get_frame_count())
        seen["poses"] = st.match_poses(imgui.get_frame_count())
        seen["figures"] = {a.label: (a.motion, pos.copy()) for a, pos, _ in viewport.figures(st)}
        ctx.yield_(30)  # the tooltip's delay
        seen["tip"] = tips.last_shown[0]
        testing.capture(ctx, str(hovered))
        # a cell away from every numbered match
        seen["free"] = free = (300, 50)
        ctx.mouse_move_to_pos(cell_pixel(*free))
        ctx.yield_(3)
        seen["hover_cell"] = st.match.hovered(imgui.get_frame_count())
        ctx.mouse_move_to_pos(imgui.ImVec2(100, 300))
        ctx.yield_(3)
        seen["hover_gone"] = (st.match.hovered(imgui.get_frame_count()), st.match_poses(imgui.get_frame_count()))
        # a click there cuts there: one undo step for both points
        undo = len(st.edit.undo_stack)
        ctx.mouse_move_to_pos(cell_pixel(*free))
        ctx.yield_(2)
        ctx.mouse_click(0)
        ctx.yield_(3)
        seen["clicked"] = (cuts(st), len(st.edit.undo_stack) - undo)
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(3)
        seen["undone"] = (cuts(st), len(st.edit.undo_stack) - undo)
        # Snap, the button and the key
        ctx.set_ref("Match")
        ctx.item_click("Snap to best match")
        wait_snap(ctx, st)
        seen["snap_button"] = cuts(st)
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(3)
        seen["snap_undone"] = cuts(st)
        ctx.mouse_move_to_pos(imgui.ImVec2(100, 300))
        ctx.key_press(imgui.Key.m)
        wait_snap(ctx, st)
        seen["snap_key"] = (cuts(st), st.status)
        ctx.key_press(imgui.Key.m)  # there already
        wait_snap(ctx, st)
        seen["snap_again"] = (cuts(st), st.status)
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(3)
        # F1 lists M
        ctx.key_press(imgui.Key.f1)
        ctx.yield_(3)
        seen["help"] = st.view.help_open
        testing.capture(ctx, str(shots / "83_match_shortcut_listed.png"))
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(3)
        # drag cut 1's out-point: the grid follows within the frame, computed live
        settle(ctx, ed)
        live0 = st.match.live
        ctx.set_ref("Timeline")
        rect = ctx.item_info("cut0_out").rect_full
        hx, hy = (rect.min.x + rect.max.x) / 2, (rect.min.y + rect.max.y) / 2
        ctx.mouse_move_to_pos(imgui.ImVec2(hx, hy))
        ctx.mouse_down(0)
        follow = []
        for k in range(1, 9):
            ctx.mouse_move_to_pos(imgui.ImVec2(hx - 5 * k, hy))
            ctx.yield_(1)
            sh = st.match.shown
            follow.append((st.edit.dragging, cuts(st)[0], sh.ranges[0], sh.stride))
            seen.setdefault("live_s", set()).add((sh.ranges, sh.seconds))
        ctx.mouse_up(0)
        settle(ctx, ed)
        ctx.yield_(3)
        seen["follow"] = follow
        seen["live"] = st.match.live - live0
        seen["after_drag"] = (cuts(st)[0], st.match.shown.ranges[0], st.edit.dragging)

    run(ed, test)
    a, b = st.bin[0].motion, st.bin[1].motion
    # nothing selected: no grid, and nothing computed
    assert seen["none"] == (None, 0)
    # the grid: ±2 s around the cut, the same as match.compute's
    shown = seen["shown"]
    assert shown.ranges == ((A_OUT - 120, A_OUT + 120), (0, B_IN + 120)) and shown.error is None
    want = match.compute(a, b, *shown.ranges)
    r = shown.result
    np.testing.assert_array_equal(r.cost, want.cost)
    assert [(m.a_out, m.b_in) for m in r.matches] == [(m.a_out, m.b_in) for m in want.matches]
    assert len(seen["drawn"]["markers"]) == len(want.matches) >= 2
    # the panel sits beside the viewport, over none of it, and fits its width
    mx0, my0, mx1, my1 = seen["layout"]["Match"]
    vx0, vy0, vx1, vy1 = seen["layout"]["Viewport"]
    assert mx0 >= vx1 - 1 or mx1 <= vx0 + 1 or my0 >= vy1 - 1 or my1 <= vy0 + 1, seen["layout"]
    px, py, pw, ph = seen["drawn"]["area"]
    assert mx0 <= px and px + pw <= mx1 and my0 <= py and py + ph <= my1 and pw > 150 and ph > 100
    assert seen["overflow"] <= 1
    # hovering: the frames of match 1, the actors in its poses (about their hips: A's clip at
    # A's frame, B's at B's), and the tooltip says so; gone when the mouse leaves
    best = want.matches[0]
    assert seen["hover_best"] == (best.a_out, best.b_in)
    poses = seen["poses"]
    for label, clip, f in (("A", a, best.a_out), ("B", b, best.b_in)):
        got_clip, pos = poses[label]
        assert got_clip is clip
        expect = relative_pose(fk.frame(clip, f), clip) * clip.meters_per_unit * st.view.actor_size
        np.testing.assert_allclose(relative_pose(pos, clip), expect, atol=1e-9)
        np.testing.assert_allclose(seen["figures"][label][1], pos)
    assert f"A frame {best.a_out}, B frame {best.b_in}: {best.distance_cm:.1f} cm" in seen["tip"]
    # (a pixel is more than a frame at this size, and the mouse stands on whole pixels)
    d = seen["drawn"]
    per_px = ((d["y"][1] - d["y"][0]) / d["area"][3], (d["x"][1] - d["x"][0]) / d["area"][2])
    for got, asked, k in zip(seen["hover_cell"], seen["free"], per_px):
        assert abs(got - asked) <= 1.5 * k + 1, (seen["hover_cell"], seen["free"], per_px)
    assert seen["hover_gone"] == (None, {})
    # the click: both points in one step, and one Ctrl+Z takes both back
    assert seen["clicked"] == (seen["hover_cell"], 1)
    assert seen["undone"] == ((A_OUT, B_IN), 0)
    # Snap and M do what match.snap says
    snapped = match.snap(a, A_OUT, b, B_IN, match_view.SNAP_S).match
    assert snapped is not None and (snapped.a_out, snapped.b_in) != (A_OUT, B_IN)
    assert seen["snap_button"] == (snapped.a_out, snapped.b_in)
    assert seen["snap_undone"] == (A_OUT, B_IN)
    assert seen["snap_key"][0] == (snapped.a_out, snapped.b_in)
    again = match.snap(a, snapped.a_out, b, snapped.b_in, match_view.SNAP_S).match  # from where it went
    assert again is not None and seen["snap_again"][0] == (again.a_out, again.b_in)
    if (again.a_out, again.b_in) == (snapped.a_out, snapped.b_in):
        assert "already" in seen["snap_again"][1]
    assert seen["help"] and tips.SHORTCUTS["match_snap"].keys == "M"
    # the drag: every frame's grid was around that frame's out-point
    follow = seen["follow"]
    assert len({f[1] for f in follow}) >= 3, follow
    for dragging, out, rows, stride in follow:
        assert dragging and rows == match_view.span(a, out, 2.0) and stride == 1, follow
    assert seen["live"] >= 3
    out, rows, dragging = seen["after_drag"]
    assert not dragging and rows == match_view.span(a, out, 2.0)
    # pixels: the map is drawn where the panel said, in the colours of its scale, with the
    # numbered matches in their pink; the empty panel has neither
    img, before = read_png(grid), read_png(empty)
    x0, y0, x1, y1 = int(px) + 1, int(py) + 1, int(px + pw) - 1, int(py + ph) - 1
    crop, crop_before = img[y0:y1, x0:x1], before[y0:y1, x0:x1]
    assert crop.std(axis=(0, 1)).max() > 20 and colourful(crop).mean() > 0.9 and colourful(crop_before).mean() < 0.01
    assert color_pixels(crop, match_panel.MARKER) >= 5 * len(want.matches)
    assert color_pixels(crop_before, match_panel.MARKER) == 0
    top = float(r.cm.max())
    lut = match_panel.colours(r.cm, top)
    cut_x, cut_y = at(d, A_OUT, B_IN)
    checked = 0
    for i in range(5, len(r.a_frames) - 5, 17):  # cells clear of the marks and the crosshair
        for j in range(5, len(r.b_frames) - 5, 23):
            cx, cy = at(d, r.a_frames[i], r.b_frames[j])
            if any((x - cx) ** 2 + (y - cy) ** 2 < 20**2 for x, y in d["markers"]):
                continue
            if abs(cx - cut_x) < 4 or abs(cy - cut_y) < 4:
                continue
            got = img[int(cy), int(cx)].astype(int)
            near = lut[i - 1 : i + 2, j - 1 : j + 2, :3].reshape(-1, 3).astype(int)  # a cell is under a pixel here
            assert np.abs(near - got).max(axis=1).min() <= 8, (i, j, got, lut[i, j])
            checked += 1
    assert checked >= 20
    assert read_png(hovered).shape[:2] == (720, 1280)
    cached = [t for (t, n), (_, n_before) in zip(times[1:], times[:-1]) if n == n_before]
    print(f"screenshots: {grid} {hovered}")
    print(f"Match panel, grid cached: median {1000 * statistics.median(cached):.2f} ms over {len(cached)} frames")
    live_ms = sorted(1000 * t for _, t in seen["live_s"])
    print(f"grids computed in the frame while dragging: {len(live_ms)}, median {statistics.median(live_ms):.1f} ms")
    print(f"the first grid (a job: the clips' positions too): {1000 * shown.seconds:.0f} ms")


def test_whole_clips_in_the_background_on_a_large_window_and_a_pair_that_cannot_match(shots, monkeypatch):
    """1920x1080, or as much of it as the display has (pytest-xvfb's is 1600x1000)."""
    gate = threading.Event()
    real = match.compute

    def held(*args, progress=None, **kw):
        """The background grid held until the test lets it go (a long take's, here)."""
        if progress is not None:
            k = 0
            while not gate.wait(0.01):
                k += 1
                progress(min(0.9, k / 200))
        return real(*args, progress=progress, **kw)

    ed = Editor(ini_path=None, config_dir=None, size=(1920, 1080))
    st = ed.state
    seen: dict = {}
    shot = shots / "84_match_large.png"

    def test(ctx):
        build(ctx, ed)
        ctx.set_ref("Timeline")
        ctx.item_click("transition0")
        wait_grid(ctx, ed)
        seen["layout"] = {n: window_rect(ctx, n) for n in ("Match", "Viewport")}
        seen["area"] = match_panel.drawn["area"]
        seen["overflow"] = fits(ctx, "Match")
        seen["size"] = tuple(imgui.get_main_viewport().size)
        x, y = match_panel.drawn["markers"][0]
        ctx.mouse_move_to_pos(imgui.ImVec2(x, y))
        ctx.yield_(30)
        testing.capture(ctx, str(shot))
        first = st.match.shown
        # whole clips: more pairs than a frame holds, so a job; the ±2 s grid stays meanwhile
        monkeypatch.setattr(match, "compute", held)
        ctx.set_ref("Match")
        ctx.combo_click("Range/whole clips")
        ctx.yield_(5)
        seen["busy"] = (st.match.busy, st.match.shown is first, ctx.item_exists("Cancel##match"))
        seen["progress"] = st.match.job.progress if st.match.job is not None else None
        testing.capture(ctx, str(shots / "85_match_computing.png"))
        ctx.item_click("Cancel##match")
        ctx.yield_(10)
        seen["cancelled"] = (st.match.busy, st.match.shown is first)
        ctx.combo_click("Range/±5 s")  # fits in a frame: at once
        ctx.yield_(3)
        seen["five"] = (st.match.busy, st.match.shown.ranges)
        ctx.combo_click("Range/whole clips")
        ctx.yield_(3)
        seen["asked_again"] = st.match.busy
        gate.set()
        wait_grid(ctx, ed)
        monkeypatch.setattr(match, "compute", real)
        seen["whole"] = st.match.shown
        # with whole clips the grid does not depend on the cut: a new cut computes nothing
        n = st.match.computed
        st.edit_sequence(st.edit.sequence.with_cut(0, end=A_OUT + 30), "cut out")
        ctx.yield_(3)
        seen["kept"] = st.match.computed - n
        # a third cut of another skeleton: its transition says why in one line
        ed.open_files_now([fixture_file("bvh", "sine.bvh")])
        st.add_cut(st.bin[2])
        settle(ctx, ed)
        st.edit.selection = ("transition", 1)
        wait_grid(ctx, ed)
        seen["error"] = st.match.shown.error
        ctx.key_press(imgui.Key.m)
        ctx.yield_(2)
        seen["snap_status"] = st.status
        testing.capture(ctx, str(shots / "86_match_error.png"))

    run(ed, test)
    a, b = st.bin[0].motion, st.bin[1].motion
    mx0, my0, mx1, my1 = seen["layout"]["Match"]
    vx0, vy0, vx1, vy1 = seen["layout"]["Viewport"]
    assert mx0 >= vx1 - 1 or mx1 <= vx0 + 1 or my0 >= vy1 - 1 or my1 <= vy0 + 1
    px, py, pw, ph = seen["area"]
    assert mx0 <= px and px + pw <= mx1 and my0 <= py and py + ph <= my1 and pw > 250 and ph > 200
    assert seen["overflow"] <= 1
    assert seen["busy"] == (True, True, True) and seen["progress"] is not None and seen["progress"] > 0
    assert seen["cancelled"] == (False, True)
    assert seen["five"] == (False, ((A_OUT - 300, a.n_frames - 1), (0, B_IN + 300)))
    assert seen["asked_again"]
    whole = seen["whole"]
    assert whole.ranges == (None, None) and whole.error is None
    want = real(a, b)
    np.testing.assert_array_equal(whole.result.cost, want.cost)
    assert [(m.a_out, m.b_in) for m in whole.result.matches] == [(m.a_out, m.b_in) for m in want.matches]
    assert seen["kept"] == 0
    err = seen["error"]
    assert err is not None and "different skeletons" in err and "\n" not in err
    assert "different skeletons" in seen["snap_status"]
    print(f"screenshot: {shot} ({seen['size'][0]:.0f}x{seen['size'][1]:.0f})")
