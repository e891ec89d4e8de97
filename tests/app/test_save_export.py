"""Save and export from the editor (issue 15 item 5), as a person does it through the menus
and the panels: a decoded clip exported as BVH and read back, a compression result saved
as .seamz, the viewport saved as PNG, and the files opened kept in File > Open recent."""

from __future__ import annotations

import json

import numpy as np
from imgui_bundle.immapp import testing

from app.main import Editor
from core.codec import container
from core.io import load
from tests.app.conftest import read_png
from tests.app.drive import answer_path, run
from tests.app.test_previews import compress, wait
from tests.conftest import demo_file


def jobs_done(ctx, ed) -> None:
    wait(ctx, lambda: not ed.state.jobs.running)
    ctx.yield_(2)


def test_export_a_decoded_clip_save_seamz_and_a_screenshot(shots, tmp_path, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)
    src = demo_file("demo_box_turn")
    ed = Editor([src], ini_path=None, config_dir=str(tmp_path / "config"))
    st = ed.state
    seen = {}

    def test(ctx):
        jobs_done(ctx, ed)
        seen["compressed"] = compress(ctx, st, "seam", 0.5)
        item = st.previews()[-1]
        seen["decoded"] = item.preview.decoded
        seen["data"] = item.preview.data
        st.bin_selection = next(k for k, i in enumerate(st.bin) if i is item)
        answer_path(ctx, "File/Export clip (BVH)...", "Export clip", tmp_path / "decoded")  # .bvh is added
        jobs_done(ctx, ed)
        ctx.set_ref("Compression")
        ctx.item_click("**/Save .seamz...")
        ctx.yield_(2)
        answer_path(ctx, None, "Save .seamz", tmp_path / "result.seamz")
        answer_path(ctx, "File/Save screenshot (PNG)...", "Save screenshot", tmp_path / "view.png")
        ctx.yield_(4)
        seen["viewport"] = ed.renderer.size
        seen["recent"] = list(ed.recent)
        testing.capture(ctx, str(shots / "70_saved.png"))

    run(ed, test)
    assert seen["compressed"]
    back = load(tmp_path / "decoded.bvh")  # the decoded clip, read back from the BVH written
    dec = seen["decoded"]
    assert back.n_frames == dec.n_frames
    assert np.abs(np.abs(np.sum(back.rotations * dec.rotations, axis=-1)) - 1).max() < 1e-6  # BVH prints 6 digits
    assert np.allclose(back.translations[:, 0], dec.translations[:, 0], atol=1e-5)
    data = (tmp_path / "result.seamz").read_bytes()
    assert data == seen["data"] and container.load(tmp_path / "result.seamz").clip().n_frames == dec.n_frames
    img = read_png(tmp_path / "view.png")
    assert img.shape[:2] == (seen["viewport"][1], seen["viewport"][0]) and img.std() > 1
    # the files opened and written, newest first, kept in the config folder
    assert seen["recent"][:2] == [str(tmp_path / "decoded.bvh"), str(src)]
    assert json.loads((tmp_path / "config" / "recent.json").read_text())[:2] == seen["recent"][:2]
    again = Editor(ini_path=None, config_dir=str(tmp_path / "config"), demo_clips=False)
    assert again.recent[:2] == seen["recent"][:2]


def test_open_recent_reopens_a_file(tmp_path):
    cfg = tmp_path / "config"
    cfg.mkdir()
    src = demo_file("demo_step_touch")
    (cfg / "recent.json").write_text(json.dumps([str(src), 7, str(tmp_path / "gone.bvh")]))
    ed = Editor(ini_path=None, config_dir=str(cfg), demo_clips=False)
    assert ed.recent == [str(src), str(tmp_path / "gone.bvh")]  # what is not a path is dropped
    seen = {}

    def test(ctx):
        ctx.set_ref("##MainMenuBar")
        ctx.menu_click("File/Open recent/###recent0")
        jobs_done(ctx, ed)
        seen["bin"] = [i.name for i in ed.state.bin]

    run(ed, test)
    assert seen["bin"] == ["demo_step_touch.bvh"]
