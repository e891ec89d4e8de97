"""The editor: runner params, the docking layout and the frame loop's phases.

Phases each frame, in order: files (command line, drops, dialog answers), advance time,
keys that act everywhere (transport, open, help), then the panels; the viewport samples
the pose (FK of the current frame only), moves the camera and renders.
"""

from __future__ import annotations

import os
import shutil
import sys
import time

from imgui_bundle import hello_imgui, imgui, immapp

from core import demo
from core.io import FormatError

from .panels import bin as bin_panel
from .panels import compression as compression_panel
from .panels import footslide as footslide_panel
from .panels import inspector, menus, shortcuts, status, timeline, transport, viewport
from .render import png
from .render.renderer import Renderer
from .state import AppState

DIALOG_TOOLS = ("zenity", "kdialog", "matedialog", "qarma")


class Editor:
    def __init__(self, files=(), size=(1280, 720), ini_path: str | None = "user", demo_clips=True):
        self.state = AppState()
        self.renderer: Renderer | None = None
        self.dialog = None
        self.path_popup = False
        self.path_text = ""
        self.frames = 0
        self._drop_callback = None
        self.on_frame = None  # hook for scripted runs (screenshots, benches)
        self.pixels = None  # the viewport's last frame, when asked for (tests)
        files = list(files)
        if files:
            self.state.pending_files.extend(files)
        elif demo_clips:
            self.load_demos()
        self.params = self._params(size, ini_path)

    # --- actions -------------------------------------------------------------------------

    def load_demos(self) -> None:
        items = [self.state.add_motion(d.clip) for d in demo.demos()]
        self.state.assign(items[0], "A")
        self.state.assign(items[1], "B")
        self.state.status = "Demo clips: a step-touch on A, a box step turning on B"

    def open_files(self, paths) -> None:
        """Files into the bin; the first two that load go on A and B when those are empty."""
        items = self.state.open_files(paths)
        for item in items:
            if not item.ok:
                continue
            for label in ("A", "B"):
                if self.state.actors[label].item is None:
                    self.state.assign(item, label)
                    break

    def open_dialog(self) -> None:
        if any(shutil.which(t) for t in DIALOG_TOOLS):
            from imgui_bundle import portable_file_dialogs as pfd

            self.dialog = pfd.open_file(
                "Open capture files",
                os.getcwd(),
                ["Capture files", "*.bvh *.BVH *.ase *.ASE *.trc *.TRC", "All files", "*"],
                pfd.opt.multiselect,
            )
        else:  # no native dialog on this machine: ask for a path
            self.path_popup = True

    def on_drop(self, paths) -> None:
        self.state.pending_files.extend(os.fsdecode(p) for p in paths)

    # --- phases --------------------------------------------------------------------------

    def _timed(self, fn):
        def run(*args):
            t = time.perf_counter()
            try:
                return fn(*args)
            finally:
                self.state.perf["python"] += time.perf_counter() - t

        return run

    def _post_init(self) -> None:
        self.renderer = Renderer()
        imgui.get_io().config_windows_move_from_title_bar_only = True
        try:
            import glfw
            from imgui_bundle import glfw_utils

            self._drop_callback = lambda _win, paths: self.on_drop(paths)
            glfw.set_drop_callback(glfw_utils.glfw_window_hello_imgui(), self._drop_callback)
        except Exception as e:  # drops are a convenience; the editor works without them
            self.state.status = f"Dropping files is not available here ({type(e).__name__})"

    def _style(self) -> None:
        """Windows without backgrounds: the cleared frame is their background. A software
        rasteriser spends as long on one full-window fill as on the rest of the frame,
        and docking draws the background twice."""
        style = imgui.get_style()
        bg = style.color_(imgui.Col_.window_bg)
        if bg.w > 0:
            self._bg = imgui.ImVec4(bg.x, bg.y, bg.z, 1.0)
            self.params.imgui_window_params.background_color = self._bg
            style.set_color_(imgui.Col_.window_bg, imgui.ImVec4(bg.x, bg.y, bg.z, 0.0))
            style.set_color_(imgui.Col_.docking_empty_bg, imgui.ImVec4(bg.x, bg.y, bg.z, 0.0))

    def _panel_background(self) -> None:
        """A floating (undocked) panel still gets a background of its own."""
        if not imgui.is_window_docked() and getattr(self, "_bg", None) is not None:
            pos, size = imgui.get_window_pos(), imgui.get_window_size()
            top = pos.y + imgui.get_frame_height()
            imgui.get_window_draw_list().add_rect_filled(
                imgui.ImVec2(pos.x, top), imgui.ImVec2(pos.x + size.x, pos.y + size.y), imgui.get_color_u32(self._bg)
            )

    def _pre_new_frame(self) -> None:
        self._style()
        st = self.state
        if st.pending_files:
            files, st.pending_files = st.pending_files, []
            self.open_files(files)
        st.poll_jobs()
        if self.dialog is not None and self.dialog.ready(0):
            chosen = self.dialog.result()
            self.dialog = None
            if chosen:
                self.open_files(chosen)
        st.advance(imgui.get_io().delta_time if self.frames else 0.0)
        moving = st.playback.playing or st.view.follow.moving
        self.params.fps_idling.enable_idling = st.view.idling and not moving
        self.frames += 1
        if self.on_frame is not None:
            self.on_frame(self)

    def _global_keys(self) -> None:
        """Keys that act whatever has focus, except while a text field is typed in or a
        widget is held; the viewport's own keys (camera, actors) stay in the viewport."""
        io = imgui.get_io()
        if not io.want_text_input and not imgui.is_any_item_active():
            transport.handle_keys(self.state)
            if io.key_ctrl and imgui.is_key_pressed(imgui.Key.o, False):
                self.open_dialog()
            if imgui.is_key_pressed(imgui.Key.f1, False) or (io.key_shift and imgui.is_key_pressed(imgui.Key.slash)):
                self.state.view.help_open = not self.state.view.help_open
        self._path_dialog()
        shortcuts.show(self.state)

    def _path_dialog(self) -> None:
        if self.path_popup:
            imgui.open_popup("Open file")
            self.path_popup = False
        if imgui.begin_popup_modal("Open file", None, imgui.WindowFlags_.always_auto_resize)[0]:
            imgui.text("No native file dialog on this machine: type the path of a BVH, ASE or TRC file.")
            imgui.set_next_item_width(520)
            enter, self.path_text = imgui.input_text("Path", self.path_text, imgui.InputTextFlags_.enter_returns_true)
            if imgui.button("Open") or enter:
                self.open_files([os.path.expanduser(self.path_text.strip())])
                imgui.close_current_popup()
            imgui.same_line()
            if imgui.button("Cancel"):
                imgui.close_current_popup()
            imgui.end_popup()

    def _menus(self) -> None:
        if imgui.begin_menu("File"):
            if imgui.menu_item("Open...", "Ctrl+O", False)[0]:
                self.open_dialog()
            if imgui.menu_item("Demo clips", "", False)[0]:
                self.load_demos()
            imgui.separator()
            if imgui.menu_item("Quit", "", False)[0]:
                self.params.app_shall_exit = True
            imgui.end_menu()
        menus.view_menu(self.state, self.params)
        if imgui.begin_menu("Playback"):
            transport.menu(self.state)
            imgui.end_menu()
        menus.help_menu(self.state)

    def request_pixels(self) -> None:
        """Ask for the viewport's pixels; read on the render thread after the next frame
        (the Test Engine runs tests in a coroutine thread, where GL is not current)."""
        self.pixels = None
        self._want_pixels = True

    def _viewport(self) -> None:
        viewport.show(self.state, self.renderer)
        if getattr(self, "_want_pixels", False):
            self.pixels = self.renderer.read_pixels()
            self._want_pixels = False

    def _status(self) -> None:
        status.show(self.state)

    # --- layout --------------------------------------------------------------------------

    def _params(self, size, ini_path) -> hello_imgui.RunnerParams:
        p = hello_imgui.RunnerParams()
        p.app_window_params.window_title = "Seam"
        p.app_window_params.window_geometry.size = tuple(size)
        p.imgui_window_params.default_imgui_window_type = (
            hello_imgui.DefaultImGuiWindowType.provide_full_screen_dock_space
        )
        p.imgui_window_params.show_menu_bar = True
        p.imgui_window_params.show_menu_app = False
        p.imgui_window_params.show_menu_view = False  # ours, after File, in _menus
        p.imgui_window_params.show_status_bar = True
        p.imgui_window_params.show_status_fps = False  # View > Developer
        p.imgui_window_params.remember_status_bar_settings = False
        p.imgui_window_params.remember_theme = False
        p.fps_idling.fps_idle = 10.0
        if ini_path is None:
            p.ini_disable = True
        elif ini_path == "user":
            p.ini_folder_type = hello_imgui.IniFolderType.app_user_config_folder
            p.ini_filename = os.path.join("Seam", "seam.ini")
        else:
            p.ini_folder_type = hello_imgui.IniFolderType.absolute_path
            p.ini_filename = os.path.abspath(ini_path)
        cb = p.callbacks
        cb.post_init = self._post_init
        cb.pre_new_frame = self._timed(self._pre_new_frame)
        cb.show_gui = self._timed(self._global_keys)
        cb.show_menus = self._timed(self._menus)
        cb.show_status = self._timed(self._status)

        def split(new, direction, ratio, initial="MainDockSpace"):
            s = hello_imgui.DockingSplit()
            s.initial_dock, s.new_dock, s.direction, s.ratio = initial, new, direction, ratio
            return s

        p.docking_params.docking_splits = [
            split("TimelineSpace", imgui.Dir.down, 0.16),
            split("BinSpace", imgui.Dir.left, 0.17),
            split("InspectorSpace", imgui.Dir.right, 0.34),
            split("CompressionSpace", imgui.Dir.down, 0.55, initial="InspectorSpace"),
        ]
        # one close button per panel (its tab's), not a second one at the dock node's right
        p.docking_params.main_dock_space_node_flags |= imgui.internal.DockNodeFlagsPrivate_.no_close_button
        st = self.state

        def window(label, dock, fn):
            def gui():
                self._panel_background()
                fn()

            w = hello_imgui.DockableWindow()
            w.label, w.dock_space_name, w.gui_function = label, dock, self._timed(gui)
            return w

        p.docking_params.dockable_windows = [
            window("Clip Bin", "BinSpace", lambda: bin_panel.show(st, self)),
            window("Viewport", "MainDockSpace", self._viewport),
            window("Timeline", "TimelineSpace", lambda: timeline.show(st)),
            window("Inspector", "InspectorSpace", lambda: inspector.show(st)),
            window("Compression", "CompressionSpace", lambda: compression_panel.show(st)),
            window("Foot slide", "CompressionSpace", lambda: footslide_panel.show(st)),
        ]
        return p

    @property
    def addons(self) -> immapp.AddOnsParams:
        return immapp.AddOnsParams(with_implot=True)

    def run(self) -> None:
        immapp.run(self.params, self.addons)


def run(files, screenshot=None, frame=0, size=(1280, 720)) -> int:
    """`seam [FILES...]`: the editor; with `screenshot`, render once at `frame` and save."""
    if screenshot is None:
        Editor(files, size=size).run()
        return 0
    ed = Editor(files, size=size, ini_path=None)
    # open the files now so that a bad one is reported before any window opens
    ed.state.pending_files = []
    ed.open_files(files)
    bad = [i for i in ed.state.bin if not i.ok]
    for item in bad:
        print(f"seam: {item.error}", file=sys.stderr)
    if files and not ed.state.active_actors():
        return 1
    ed.state.set_frame(frame, ed.state.actors["A"] if ed.state.actors["A"].motion else None)

    def finish(editor):
        if editor.frames >= 6:
            editor.params.app_shall_exit = True

    ed.on_frame = finish
    ed.params.fps_idling.enable_idling = False
    ed.run()
    image = hello_imgui.final_app_window_screenshot()
    png.save(screenshot, image)
    print(f"{screenshot}: {image.shape[1]}x{image.shape[0]}, frame {frame}")
    return 0 if not bad else 1


__all__ = ["Editor", "run", "FormatError"]
