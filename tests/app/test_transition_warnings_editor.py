"""A join's warnings in the editor: a cut onto a B that dances 30 cm up (on a box) warns
of the floor; its red tick over the transition on the timeline says so when hovered, a
click on it goes to its first frame and selects the transition, and the Sequence panel
lists the warning. On the project's own demo phrases."""

from __future__ import annotations

from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from core import project as proj
from core.io import bvh, load
from core.sequence import Cut, Sequence, Transition
from tests.app.conftest import color_pixels, read_png
from tests.app.drive import run, settle
from tests.core.transition_fixtures import write_demo_folder


def test_a_floor_warning_ticks_the_track_and_lists_in_the_inspector(shots, tmp_path):
    a, b = write_demo_folder(tmp_path / "takes")
    clip = load(b)
    tr = clip.translations.copy()
    tr[:, 0, 1] += 30.0 / clip.cm_per_unit
    box = tmp_path / "takes" / "on_a_box.bvh"
    bvh.write(clip.with_motion(clip.rotations, tr), box)
    seq = Sequence((Cut(0, 0, 200), Cut(1, 50, 300)), (Transition("direct", 30, 30),))
    path = tmp_path / "box.seamproj"
    proj.save(proj.Project([str(a), str(box)], seq), path)
    ed = Editor(project=str(path), ini_path=None, config_dir=str(tmp_path / "config"))
    st = ed.state
    shot = shots / "27_transition_warnings.png"
    seen: dict = {}

    def test(ctx):
        settle(ctx, ed)
        span = st.edit.rendered.transitions[0]
        seen["span"] = (span.start, span.frames)
        seen["warnings"] = list(span.warnings)
        k = next(n for n, w in enumerate(span.warnings) if w.kind == "floor")
        seen["k"] = k
        ctx.set_ref("Timeline")
        name = f"warning0_{k}"
        seen["tick"] = ctx.item_exists(name)
        rect = ctx.item_info(name).rect_full
        seen["tick_x"] = (rect.min.x + rect.max.x) / 2
        st.playback.time = 0.0
        ctx.mouse_move(name)
        ctx.yield_(30)  # the tooltip's delay
        tips = [imgui.internal.find_window_by_name(f"##Tooltip_{i:02d}") for i in range(3)]
        seen["tooltip"] = any(w is not None and w.active for w in tips)
        ctx.item_click(name)
        ctx.yield_(3)
        fps = st.edit.rendered.clip.fps
        seen["frame"] = int(round(st.playback.time * fps))
        seen["selection"] = st.edit.selection
        ctx.window_focus("//Sequence")
        ctx.yield_(3)
        ctx.set_ref("//Sequence")
        seen["listed"] = ctx.item_exists(f"**/floor##warning{k}")
        ctx.set_ref("Timeline")
        ctx.mouse_move(name)  # the tooltip over the tick, in the screenshot
        ctx.yield_(30)
        testing.capture(ctx, str(shot))
        w = ctx.window_info("//Timeline").window
        seen["timeline"] = (int(w.pos.x), int(w.pos.y), int(w.size.x), int(w.size.y))

    run(ed, test)
    print(f"screenshot: {shot}")
    start, frames = seen["span"]
    floor = seen["warnings"][seen["k"]]
    assert floor.frames == (start, start + frames - 1) and "30 cm above" in floor.detail
    assert seen["tick"] and seen["tooltip"]
    assert seen["frame"] == floor.frames[0] and seen["selection"] == ("transition", 0)
    assert seen["listed"]
    # the tick is drawn in the warning's red, above the transition block
    img = read_png(shot)
    x0, y0, w, h = seen["timeline"]
    crop = img[y0 : y0 + h, x0 : x0 + w]
    assert color_pixels(crop, (1.0, 0.25, 0.2)) > 10
