"""Compression previews that do not take over: each result is its own bin item, B shows
one only when asked and gets its own clip and place back after; the plots start at zero,
draw the bound, and go to the frame clicked; the panels drop a result that is gone."""

from __future__ import annotations

import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import plots
from tests.app.drive import run, settle


def wait(ctx, done, frames=3000) -> bool:
    for _ in range(frames):
        if done():
            return True
        ctx.yield_()
    return False


def compress(ctx, st, codec: str, bound: float | None = None) -> bool:
    n = len(st.previews())
    ctx.set_ref("Compression")
    ctx.window_focus("")
    ctx.item_click("**/Seam" if codec == "seam" else "**/Seed (thesis)")
    if bound is not None:
        ctx.item_input_value("**/cm##bound", bound)
    ctx.item_click("**/Compress")
    return wait(ctx, lambda: len(st.previews()) == n + 1 and not st.compression.running)


def test_two_results_compared_and_b_given_back(shots):
    ed = Editor(ini_path=None)  # the demo clips: step-touch on A, box step on B
    st = ed.state
    a, b = st.actors["A"], st.actors["B"]
    b.offset[:] = (2.5, 1.0)  # B stands somewhere of its own
    b_item, b_origin = b.item, b.origin.copy()
    seen = {}

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        seen["first"] = compress(ctx, st, "seam", 0.05)
        ctx.yield_(3)
        first = st.previews()[0]
        seen["b_shows_first"] = b.item is first and np.allclose(b.offset, a.offset)
        seen["a_is_source"] = a.motion is first.preview.source
        seen["second"] = compress(ctx, st, "seed")
        ctx.yield_(3)
        results = st.previews()
        seen["results"] = [(i.preview.codec, i.preview.bound_cm) for i in results]
        seen["b_shows_second"] = b.item is results[1]
        seen["rows"] = [ctx.item_exists(f"**/###res{k}") for k in range(2)]
        testing.capture(ctx, str(shots / "40_two_results.png"))

        ctx.item_uncheck("**/Show on B")  # dismissed: B gets its clip and place back
        ctx.yield_(2)
        seen["restored"] = (b.item is b_item, tuple(b.offset), np.allclose(b.origin, b_origin))
        seen["both_kept"] = len(st.previews()) == 2
        ctx.item_click("**/###res0")  # the seam result's figures; B stays as it is
        ctx.yield_(2)
        seen["current_first"] = st.compression.current is results[0] and b.item is b_item
        ctx.item_check("**/Show on B")
        ctx.yield_(2)
        seen["b_shows_first_again"] = b.item is results[0]

        # the error plot: from zero, past the bound; a click goes to that frame
        ctx.set_ref("Compression")
        ctx.scroll_to_bottom("")
        ctx.yield_(2)
        plot = plots.drawn["err"]
        seen["axes"] = plot["x"] + plot["y"]
        left, top, width, height = plot["area"]
        (x0, x1), n = plot["x"], b.motion.n_frames
        clicks = []
        for fx in (0.3, 0.7):
            ctx.mouse_move_to_pos(imgui.ImVec2(left + width * fx, top + height / 2))
            ctx.mouse_click(0)
            ctx.yield_(2)
            mx = imgui.get_io().mouse_pos.x  # where the mouse really is (whole pixels)
            clicks.append((b.frame_at(st.playback.time), round(x0 + (x1 - x0) * (mx - left) / width)))
        seen["clicks"] = (clicks, n)
        testing.capture(ctx, str(shots / "41_error_plot_clicked.png"))

        # the result shown is removed from the bin: B comes back, the panel lets go of it
        index = next(k for k, i in enumerate(st.bin) if i is results[0])
        ctx.set_ref("Clip Bin")
        ctx.item_click(f"**/Remove##bin{index}")
        ctx.yield_(3)
        seen["after_remove"] = (st.compression.current, b.item is b_item, len(st.previews()))
        ctx.set_ref("Foot slide")
        ctx.window_focus("")
        ctx.yield_(2)
        seen["no_ik_toggle"] = not ctx.item_exists("**/IK correction on B")
        testing.capture(ctx, str(shots / "42_result_removed.png"))

    run(ed, test)
    assert seen["first"] and seen["second"]
    assert seen["b_shows_first"] and seen["a_is_source"]
    assert seen["results"] == [("seam", pytest.approx(0.05)), ("seed", None)]
    assert seen["b_shows_second"] and all(seen["rows"])
    assert seen["restored"] == (True, (2.5, 1.0), True), seen["restored"]
    assert seen["both_kept"] and seen["current_first"] and seen["b_shows_first_again"]
    x0, x1, y0, y1 = seen["axes"]
    clicks, n = seen["clicks"]
    assert y0 == 0.0 and y1 > 0.05 and x0 <= 0 and x1 >= n - 1, seen["axes"]  # zero and the bound in view
    assert all(abs(got - want) <= 1 for got, want in clicks) and clicks[0][0] < clicks[1][0] < n, clicks
    assert seen["after_remove"] == (None, True, 1), seen["after_remove"]
    assert seen["no_ik_toggle"]
