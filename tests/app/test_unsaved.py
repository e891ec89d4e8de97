"""Never lose an edit (issue 22): Quit, closing the window and New with unsaved changes ask
Save / Don't save / Cancel and each answer does what it says; an editor killed with
SIGKILL seconds after an edit leaves an autosave that a restart offers and restores
exactly; a screenshot run offers nothing."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

from imgui_bundle import glfw_utils, imgui
from imgui_bundle.immapp import testing

from app.edit import SETTLE_S
from app.main import Editor
from core import project as proj
from core.sequence import Cut, Sequence, Transition
from tests.app.drive import run, settle
from tests.conftest import ROOT
from tests.core.transition_fixtures import write_demo_folder


def saved_project(tmp_path):
    a, b = write_demo_folder(tmp_path / "takes")
    path = tmp_path / "dance.seamproj"
    cuts = (Cut(0, 0, 200), Cut(1, 50, 300))
    proj.save(proj.Project([str(a), str(b)], Sequence(cuts, (Transition("direct"),))), path)
    os.utime(path, (1_000_000_000, 1_000_000_000))  # older than any autosave to come
    return path


def quit_menu(ctx) -> None:
    ctx.set_ref("##MainMenuBar")
    ctx.menu_click("File/Quit")


def test_quit_close_and_new_ask_and_each_answer_does_what_it_says(tmp_path, shots):
    path = saved_project(tmp_path)
    ed = Editor(project=str(path), ini_path=None, config_dir=str(tmp_path / "config"))
    quits: list[int] = []
    ed.quit_now = lambda: quits.append(ed.frames)  # type: ignore[method-assign]
    seen: dict = {}

    def edit(st, end):
        st.edit_sequence(st.edit.sequence.with_cut(0, end=end), "cut out")

    def asking():  # the question is up (the test clicks its buttons, which are there only then)
        return ed.unsaved_ask is not None

    def test(ctx):
        st = ed.state
        settle(ctx, ed)
        # nothing unsaved: Quit quits at once
        quit_menu(ctx)
        ctx.yield_(2)
        seen["clean_quit"] = list(quits)
        quits.clear()
        # Cancel: nothing happens, the edit stays
        edit(st, 150)
        quit_menu(ctx)
        ctx.yield_(3)
        seen["asked"] = asking()
        testing.capture(ctx, str(shots / "90_unsaved_quit.png"))
        ctx.set_ref("Unsaved changes")
        ctx.item_click("Cancel")
        ctx.yield_(2)
        seen["cancel"] = (list(quits), st.edit.sequence.cuts[0].end, st.status, asking())
        # Esc is Cancel too, for the window's close button
        w = glfw_utils.glfw_window_hello_imgui()
        import glfw

        glfw.set_window_should_close(w, True)
        ed.on_close_request(w)
        ctx.yield_(3)
        seen["close_asked"] = (asking(), glfw.window_should_close(w), ed.params.app_shall_exit)
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(2)
        seen["escape"] = (list(quits), asking())
        # Don't save: it quits, and the autosave goes with the changes
        ed.autosave_tick(force=True)
        seen["sidecar_before"] = os.path.exists(proj.autosave_path(path))
        quit_menu(ctx)
        ctx.yield_(3)
        ctx.set_ref("Unsaved changes")
        ctx.item_click("Don't save")
        ctx.yield_(2)
        seen["discard"] = (list(quits), os.path.exists(proj.autosave_path(path)), proj.load(path).sequence.cuts[0].end)
        quits.clear()
        # New project asks too; Enter is Save: the project is written, then the new one starts
        edit(st, 120)
        ctx.key_press(imgui.Key.n | imgui.Key.mod_ctrl)
        ctx.yield_(3)
        seen["new_asked"] = asking()
        ctx.key_press(imgui.Key.enter)
        ctx.yield_(3)
        settle(ctx, ed)
        seen["saved"] = (proj.load(path).sequence.cuts[0].end, st.edit.path, len(st.edit.sequence.cuts), list(quits))

    run(ed, test)
    assert seen["clean_quit"], "Quit without unsaved changes quits at once"
    assert seen["asked"]
    quits_after_cancel, end, status, still_asking = seen["cancel"]
    assert quits_after_cancel == [] and end == 150 and not still_asking and "still here" in status
    assert seen["close_asked"] == (True, False, False)  # the window stays, and asks
    assert seen["escape"] == ([], False)
    assert seen["sidecar_before"]
    quitted, sidecar_after, on_disk = seen["discard"]
    assert quitted and not sidecar_after and on_disk == 200  # quit, nothing written, autosave gone
    assert seen["new_asked"]
    on_disk, now_path, cuts, quitted = seen["saved"]
    assert on_disk == 120 and now_path is None and cuts == 0 and quitted == []


CHILD = """
import sys, time
from app.main import Editor
ed = Editor(project=sys.argv[1], ini_path=None, config_dir=sys.argv[2])

def step(editor):
    st = editor.state
    if editor.frames == 30:
        st.edit_sequence(st.edit.sequence.with_cut(0, end=123).with_cut(1, start=77), "cut")
        open(sys.argv[3], "w").write(str(time.time()))
    if editor.frames > 30:
        time.sleep(0.01)

ed.on_frame = step
ed.params.fps_idling.enable_idling = False
ed.run()
"""


def test_an_editor_killed_after_an_edit_leaves_an_autosave_that_restores_it(tmp_path):
    path = saved_project(tmp_path)
    marker = tmp_path / "edited"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(tmp_path / "config"), str(marker)],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        for _ in range(1200):
            if marker.exists() or child.poll() is not None:
                break
            time.sleep(0.05)
        assert marker.exists(), child.stderr.read().decode() if child.poll() is not None else "no edit"
        sidecar = proj.autosave_path(path)
        edited = float(marker.read_text())
        for _ in range(200):  # the edit settles (SETTLE_S, 2 s) and is autosaved; 10 s at most
            if os.path.exists(sidecar) or child.poll() is not None:
                break
            time.sleep(0.05)
        saved_after = time.time() - edited
        os.kill(child.pid, signal.SIGKILL)
        child.wait(30)
    finally:
        if child.poll() is None:
            child.kill()
    assert os.path.exists(sidecar), "no autosave 10 s after the edit"
    assert saved_after >= SETTLE_S  # not before the edit settled
    assert proj.load(path).sequence.cuts[0].end == 200  # the project itself untouched
    ed = Editor(project=str(path), ini_path=None, config_dir=str(tmp_path / "config"))
    seen: dict = {}

    def test(ctx):
        settle(ctx, ed)
        seen["offer"] = ed.state.edit.offer
        ctx.set_ref("Restore unsaved work?")
        ctx.item_click("Restore")
        settle(ctx, ed)
        seen["restored"] = ed.state.edit.sequence

    run(ed, test)
    assert seen["offer"] == sidecar
    cuts = seen["restored"].cuts
    assert (cuts[0].end, cuts[1].start) == (123, 77)
    assert seen["restored"] == proj.load(sidecar).sequence


def test_a_screenshot_offers_no_autosave(tmp_path):
    path = saved_project(tmp_path)
    ed = Editor(project=str(path), ini_path=None, config_dir=None)
    ed.state.edit_sequence(ed.state.edit.sequence.with_cut(0, end=111), "cut")
    ed.autosave_tick(force=True)
    assert os.path.exists(proj.autosave_path(path))
    offered = Editor(project=str(path), ini_path=None, config_dir=None)
    quiet = Editor(project=str(path), ini_path=None, config_dir=None, offer_autosave=False)
    assert offered.state.edit.offer == proj.autosave_path(path)
    assert quiet.state.edit.offer is None
