"""Transport keys whatever has focus, the Playback, View and Help menus, the keyboard
shortcuts overlay, and the status bar's history."""

from __future__ import annotations

from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import tips
from tests.app.drive import hover_viewport, run, settle
from tests.conftest import demo_file, fixture_file

FILE_A = demo_file("demo_step_touch")


def test_transport_keys_act_whatever_has_focus_but_not_while_typing(shots, monkeypatch):
    monkeypatch.setattr("shutil.which", lambda name: None)  # no native dialog: the path popup
    ed = Editor([FILE_A], ini_path=None)
    st = ed.state
    seen = {}

    def frame():
        return st.actors["A"].frame_at(st.playback.time)

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        st.set_frame(100)
        for window in ("Timeline", "Inspector", "Clip Bin", "Viewport"):
            ctx.set_ref(window)
            ctx.window_focus("")
            ctx.mouse_move_to_pos(ctx.window_info("").window.pos + imgui.ImVec2(60, 40))
            f = frame()
            ctx.key_press(imgui.Key.right_arrow)
            ctx.yield_()
            seen[f"right in {window}"] = frame() - f
            f = frame()
            ctx.key_press(imgui.Key.left_arrow)
            seen[f"left in {window}"] = frame() - f
        ctx.set_ref("Timeline")
        ctx.window_focus("")
        f = frame()
        ctx.key_down(imgui.Key.mod_shift)
        ctx.key_press(imgui.Key.right_arrow)
        ctx.key_up(imgui.Key.mod_shift)
        seen["shift right"] = frame() - f
        ctx.key_press(imgui.Key.end)
        seen["end"] = frame()
        ctx.key_press(imgui.Key.home)
        seen["home"] = frame()
        ctx.key_press(imgui.Key.space)
        ctx.yield_(5)
        seen["space plays"] = st.playback.playing
        ctx.key_press(imgui.Key.space)
        seen["space pauses"] = not st.playback.playing

        # while a text field is typed in, the keys are the text's
        ctx.set_ref("##MainMenuBar")
        ctx.menu_click("File/Open...")
        ctx.yield_(2)
        ctx.set_ref("Open file")
        ctx.item_click("Path")
        f = frame()
        ctx.key_chars("a b")  # a space typed into the path
        ctx.key_press(imgui.Key.right_arrow)
        ctx.key_press(imgui.Key.space)
        ctx.yield_(3)
        seen["typing"] = (frame() - f, st.playback.playing, ed.path_text)
        ctx.item_click("Cancel")

    run(ed, test)
    for window in ("Timeline", "Inspector", "Clip Bin", "Viewport"):
        assert seen[f"right in {window}"] == 1 and seen[f"left in {window}"] == -1, seen
    assert seen["shift right"] == 10
    assert seen["end"] == st.actors["A"].motion.n_frames - 1 and seen["home"] == 0
    assert seen["space plays"] and seen["space pauses"]
    assert seen["typing"] == (0, False, "a b"), seen


def test_playback_view_and_help_menus(shots):
    ed = Editor([FILE_A], ini_path=None)
    st = ed.state
    seen = {}

    def test(ctx):
        settle(ctx, ed)  # the files open in the background
        ctx.set_ref("##MainMenuBar")
        ctx.menu_click("Playback/Step forward")
        ctx.menu_click("Playback/Step forward")
        seen["stepped"] = st.actors["A"].frame_at(st.playback.time)
        ctx.menu_click("Playback/Step back")
        seen["back"] = st.actors["A"].frame_at(st.playback.time)
        ctx.menu_click("Playback/Go to end")
        seen["end"] = st.actors["A"].frame_at(st.playback.time)
        ctx.menu_click("Playback/Go to start")
        seen["start"] = st.playback.time
        ctx.menu_click("Playback/Speed/2x")
        seen["speed"] = st.playback.speed
        ctx.menu_click("Playback/Loop")
        seen["loop"] = st.playback.loop
        ctx.menu_click("Playback/Play")
        ctx.yield_(3)
        seen["playing"] = st.playback.playing
        ctx.menu_click("Playback/Pause")

        ctx.menu_click("View/Follow the selected actors")
        seen["follow"] = st.view.follow.on
        ctx.menu_click("View/Floor")
        seen["floor"] = st.view.show_floor
        ctx.menu_click("View/Top view")
        seen["top"] = st.view.camera.pitch
        ctx.menu_click("View/Inspector")
        seen["inspector"] = ed.params.docking_params.dockable_window_of_name("Inspector").is_visible
        ctx.menu_click("View/Inspector")
        ctx.menu_click("View/Developer/Frame rate in the status bar")
        seen["fps"] = ed.params.imgui_window_params.show_status_fps
        ctx.menu_click("View/Developer/Idle while nothing moves")
        seen["idling"] = st.view.idling
        ctx.menu_click("View/Developer/Frame rate in the status bar")
        ctx.menu_click("View")  # open, to see it once in the bar and its items
        ctx.yield_(2)
        testing.capture(ctx, str(shots / "30_view_menu.png"))
        ctx.menu_click("View")

        ctx.menu_click("Help/Keyboard shortcuts")
        ctx.yield_(2)
        seen["help_menu"] = st.view.help_open  # False again if the popup was not drawn
        testing.capture(ctx, str(shots / "31_keyboard_shortcuts.png"))
        ctx.key_press(imgui.Key.escape)
        ctx.yield_(2)
        seen["esc_closes"] = not st.view.help_open
        hover_viewport(ctx)
        ctx.key_press(imgui.Key.f1)
        ctx.yield_(2)
        seen["f1"] = st.view.help_open
        ctx.key_press(imgui.Key.f1)
        ctx.yield_(2)
        seen["f1_again"] = st.view.help_open
        ctx.key_down(imgui.Key.mod_shift)
        ctx.key_press(imgui.Key.slash)  # ?
        ctx.key_up(imgui.Key.mod_shift)
        ctx.yield_(2)
        seen["question"] = st.view.help_open
        ctx.key_press(imgui.Key.escape)

    run(ed, test)
    n = st.actors["A"].motion.n_frames
    assert (seen["stepped"], seen["back"], seen["end"], seen["start"]) == (2, 1, n - 1, 0.0)
    assert seen["speed"] == 2.0 and seen["loop"] is False and seen["playing"]
    assert seen["follow"] is False and seen["floor"] is False and seen["top"] > 1.5
    assert seen["inspector"] is False
    assert seen["fps"] is True and seen["idling"] is False
    assert seen["help_menu"] and seen["esc_closes"]
    assert seen["f1"] and not seen["f1_again"] and seen["question"]


def test_errors_stay_in_the_status_bar_until_read_and_a_failed_file_can_be_retried(shots, tmp_path):
    broken = tmp_path / "take.bvh"
    broken.write_text("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0\n")
    ed = Editor(ini_path=None)  # demo clips
    st = ed.state
    seen = {}

    def test(ctx):
        ctx.yield_(2)
        ed.on_drop([str(broken).encode(), str(fixture_file("bvh", "sine.bvh")).encode()])
        settle(ctx, ed)
        seen["after_good_file"] = (st.status, [m.text for m in st.unread_errors()])
        testing.capture(ctx, str(shots / "32_error_kept_in_status.png"))
        ctx.set_ref("StatusBar")
        ctx.item_click("###messages")
        ctx.yield_(2)
        testing.capture(ctx, str(shots / "33_messages.png"))
        seen["read"] = len(st.unread_errors())
        ctx.popup_close_all()

        # the file is put right: Retry reads it again, in place
        broken.write_text(fixture_file("bvh", "sine.bvh").read_text())
        index = next(i for i, item in enumerate(st.bin) if item.name == "take.bvh")
        ctx.set_ref("Clip Bin")
        ctx.item_click(f"**/Retry##bin{index}")
        ctx.yield_(2)
        seen["retried"] = (st.bin[index].name, st.bin[index].ok, len(st.bin))
        ctx.item_click(f"**/Remove##bin{index}")
        ctx.yield_(2)
        seen["removed"] = [i.name for i in st.bin]
        seen["tip"] = tips.last_shown[0]

    run(ed, test)
    status, errors = seen["after_good_file"]
    assert status == "Opened sine.bvh" and len(errors) == 1 and "take.bvh" in errors[0]
    assert seen["read"] == 0
    assert seen["retried"] == ("take.bvh", True, 4)
    assert seen["removed"] == ["demo_step_touch", "demo_box_turn", "sine.bvh"]
