"""The editor on files from the wild: what a reader forgave shows in the Clip Bin as a note."""

from __future__ import annotations

import numpy as np
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import bin as bin_panel
from tests.app.conftest import color_pixels, read_png
from tests.app.drive import run, settle
from tests.conftest import fixture_file


def window_crop(ctx, img, name: str):
    w = ctx.window_info(f"//{name}").window
    y0, x0 = int(w.pos.y), int(w.pos.x)
    return img[y0 : y0 + int(w.size.y), x0 : x0 + int(w.size.x)]


NOTE_RGB = (bin_panel.NOTE_COLOR.x, bin_panel.NOTE_COLOR.y, bin_panel.NOTE_COLOR.z)


def test_a_sloppy_file_opens_with_its_note_in_the_bin(shots):
    ed = Editor(demo_clips=False, ini_path=None)
    st = ed.state
    seen = {}

    def note_pixels(ctx, shot):
        testing.capture(ctx, str(shots / shot))
        return color_pixels(window_crop(ctx, read_png(shots / shot), "Clip Bin"), NOTE_RGB)

    def test(ctx):
        ed.open_files([str(fixture_file("wild", "clean.bvh"))])
        settle(ctx, ed)  # the files open in the background
        seen["clean"] = note_pixels(ctx, "10_bin_clean.png")
        ed.open_files([str(fixture_file("wild", "end_site_names.bvh"))])
        settle(ctx, ed)
        seen["sloppy"] = note_pixels(ctx, "11_bin_note.png")
        seen["items"] = [(i.name, i.ok, list(i.motion.notes) if i.ok else i.error) for i in st.bin]

    run(ed, test)
    (clean, ok0, notes0), (sloppy, ok1, notes1) = seen["items"]
    assert ok0 and ok1 and notes0 == [] and "End Site" in notes1[0]
    assert seen["clean"] == 0 and seen["sloppy"] > 100, seen


def test_a_c3d_file_plays_as_numbered_points(shots, monkeypatch):
    from app.panels import viewport
    from app.state import ACTOR_COLORS
    from core.clip import Markers
    from tests.app.test_editor import open_through_menu

    monkeypatch.setattr("shutil.which", lambda name: None)  # no native dialog: the path popup
    path = fixture_file("c3d", "markers.c3d")
    ed = Editor(demo_clips=False, ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        open_through_menu(ctx, path)
        settle(ctx, ed)  # the files open in the background
        a = st.actors["A"]
        seen["motion"] = a.motion
        figs = viewport.figures(st)
        seen["fig"] = [(len(f.positions), len(f.bones)) for act, _, f in figs if act.label == "A"][0]
        testing.capture(ctx, str(shots / "12_c3d_points.png"))
        img = read_png(shots / "12_c3d_points.png")
        seen["pixels"] = color_pixels(window_crop(ctx, img, "Viewport"), ACTOR_COLORS["A"])
        st.playback.time = 12 / a.motion.fps  # a frame where marker 1 (RASI) is invalid
        ctx.yield_(3)
        seen["gap"] = a.world_positions(a.frame_at(st.playback.time), 1.0)
        testing.capture(ctx, str(shots / "13_c3d_gap.png"))

    run(ed, test)
    m = seen["motion"]
    assert isinstance(m, Markers) and m.format == "c3d" and m.source == str(path)
    assert seen["fig"] == (4, 0)  # four points, no bones
    assert seen["pixels"] > 40, seen["pixels"]
    gap = seen["gap"]
    assert np.isnan(gap[1]).all() and np.isfinite(gap[[0, 2, 3]]).all()
