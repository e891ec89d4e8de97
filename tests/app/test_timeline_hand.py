"""The timeline as a hand uses it (issue 22, item 2): the wheel zooms over the ruler, the
track and its blocks alike, Shift/Ctrl+wheel scrolls, and the panel itself never scrolls;
a click on a block selects it and brings the Sequence panel forward; a cut's block dragged
to another place moves the cut there as one undo step."""

from __future__ import annotations

from imgui_bundle import imgui

from app.main import Editor
from tests.app.drive import run, settle


def centre(ctx, ref: str) -> imgui.ImVec2:
    r = ctx.item_info(ref).rect_full
    return imgui.ImVec2((r.min.x + r.max.x) / 2, (r.min.y + r.max.y) / 2)


def front(ctx, name: str) -> bool:
    """The panel is the one its dock node shows (drawn this frame)."""
    w = ctx.window_info(f"//{name}").window
    return w is not None and w.active and not w.hidden


def test_wheel_click_and_drag_on_the_track():
    ed = Editor(ini_path=None, config_dir=None)
    seen: dict = {}

    def test(ctx):
        st = ed.state
        settle(ctx, ed)
        st.add_cut(st.bin[0])
        st.add_cut(st.bin[1])
        st.add_cut(st.bin[0])
        settle(ctx, ed)
        ctx.yield_(5)
        order = [c.clip for c in st.edit.sequence.cuts]
        seen["order"] = order
        tv = st.timeline
        # the wheel over a block zooms around the mouse; the panel does not scroll
        timeline_scroll = ctx.window_info("//Timeline").window.scroll.y
        ctx.mouse_move_to_pos(centre(ctx, "**/cut1"))
        ctx.yield_(2)
        ctx.mouse_wheel_y(2.0)
        ctx.yield_(3)
        seen["zoomed"] = (tv.span, tv.start)
        seen["panel_scroll"] = (timeline_scroll, ctx.window_info("//Timeline").window.scroll.y)
        ctx.key_down(imgui.Key.mod_shift)
        ctx.mouse_wheel_y(-1.0)
        ctx.key_up(imgui.Key.mod_shift)
        ctx.yield_(3)
        seen["scrolled"] = tv.start
        ctx.key_down(imgui.Key.mod_ctrl)
        ctx.mouse_wheel_y(1.0)
        ctx.key_up(imgui.Key.mod_ctrl)
        ctx.yield_(3)
        seen["ctrl_scrolled"] = (tv.start, tv.span)
        tv.start, tv.span = 0.0, None  # all of it again
        ctx.yield_(3)
        # a click selects the block and brings Sequence forward
        ed.params.docking_params.focus_dockable_window("Compression")
        ctx.yield_(3)
        seen["sequence_before"] = front(ctx, "Sequence")
        ctx.mouse_move_to_pos(centre(ctx, "**/cut2"))
        ctx.mouse_click(0)
        ctx.yield_(4)
        seen["clicked"] = (st.edit.selection, front(ctx, "Sequence"))
        # drag cut 0 past the last: it moves to the end, one undo step
        undo = len(st.edit.undo_stack)
        start = centre(ctx, "**/cut0")
        end = centre(ctx, "**/cut2")
        ctx.mouse_move_to_pos(start)
        ctx.mouse_down(0)
        for k in range(1, 11):
            ctx.mouse_move_to_pos(imgui.ImVec2(start.x + (end.x + 60 - start.x) * k / 10, start.y))
        ctx.mouse_up(0)
        ctx.yield_(3)
        settle(ctx, ed)
        seen["moved"] = ([c.clip for c in st.edit.sequence.cuts], len(st.edit.undo_stack) - undo)
        ctx.key_press(imgui.Key.z | imgui.Key.mod_ctrl)
        ctx.yield_(3)
        seen["undone"] = [c.clip for c in st.edit.sequence.cuts]

    run(ed, test)
    assert seen["order"] == [0, 1, 0]
    span, start = seen["zoomed"]
    assert span is not None and span < ed.state.end_time * 0.9  # zoomed in
    before, after = seen["panel_scroll"]
    assert before == after == 0.0
    assert seen["scrolled"] != start
    assert seen["ctrl_scrolled"][0] != seen["scrolled"] and seen["ctrl_scrolled"][1] == span
    assert seen["sequence_before"] is False
    assert seen["clicked"] == (("cut", 2), True)
    assert seen["moved"] == ([1, 0, 0], 1)
    assert seen["undone"] == [0, 1, 0]
