"""The editor: runner params, the docking layout and the frame loop's phases.

Phases each frame, in order: files (command line, drops, dialog answers), advance time,
keys that act everywhere (transport, open, help), then the panels; the viewport samples
the pose (FK of the current frame only), moves the camera and renders.
"""

from __future__ import annotations

import functools
import os
import shutil
import sys
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from imgui_bundle import hello_imgui, imgui, immapp

from core import demo
from core import project as proj
from core.io import FormatError

from .panels import bin as bin_panel
from .panels import compression as compression_panel
from .panels import footslide as footslide_panel
from .panels import inspector, menus, shortcuts, status, timeline, transport, viewport
from .panels import match as match_panel
from .panels import sequence as sequence_panel
from .panels.tips import tip
from .project_io import ProjectActions
from .render import png
from .render.renderer import Renderer
from .state import AppState, read_files

if TYPE_CHECKING:
    from imgui_bundle import portable_file_dialogs as pfd

DIALOG_TOOLS = ("zenity", "kdialog", "matedialog", "qarma")


CAPTURE_FILTERS = ["Capture files", "*.bvh *.BVH *.ase *.ASE *.trc *.TRC *.c3d *.C3D", "All files", "*"]


def user_data_dir() -> str:
    """Where an untitled project's autosave goes: $XDG_DATA_HOME/seam (~/.local/share/seam)."""
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return os.path.join(base, "seam")


def user_config_dir() -> str:
    return os.path.join(hello_imgui.ini_folder_location(hello_imgui.IniFolderType.app_user_config_folder), "Seam")


class Editor(ProjectActions):
    def __init__(
        self,
        files=(),
        size=(1280, 720),
        ini_path: str | None = "user",
        demo_clips=True,
        config_dir: str | None = "user",
        project: str | None = None,
        offer_autosave: bool = True,
    ):
        # scripted runs (tests, screenshots: no ini file) keep no untitled autosave of their own
        user = config_dir == "user"
        if user:
            config_dir = user_config_dir() if ini_path is not None else None
        self.config_dir = config_dir
        self.state = AppState(self.config_dir)
        self.state.edit.data_dir = user_data_dir() if user and ini_path is not None else config_dir
        self.offer_autosave = offer_autosave  # screenshots: never a dialog in the picture
        self._quitting = False
        self.unsaved_ask: tuple[str, Callable[[], object]] | None = None  # (what the person is doing, what follows)
        self.unsaved_open = False
        self.renderer: Renderer | None = None
        self.dialog: pfd.open_file | pfd.save_file | pfd.select_folder | None = None
        self.dialog_action: Callable[[str], object] | None = None  # what the native dialog's answer is for
        # (title, hint, action) of a path prompt
        self.prompt: tuple[str, str, Callable[[str], object]] | None = None
        self.prompt_open = False
        self.path_text = ""
        self._title = ""
        self.panel_errors: list[str] = []
        self._had_cuts = False
        self._pixels_to: str | None = None  # where the next viewport frame is saved as PNG
        self.recent = self.read_recent()
        self.frames = 0
        self._drop_callback: Callable[[Any, list[str]], None] | None = None
        self.on_frame: Callable[[Editor], None] | None = None  # hook for scripted runs (screenshots, benches)
        self.pixels: np.ndarray | None = None  # the viewport's last frame, when asked for (tests)
        files = list(files)
        if project is not None:
            self.open_project_now(project)
        elif files:
            self.state.pending_files.extend(files)
        elif demo_clips:
            self.load_demos()
        if project is None:
            self.offer_untitled_autosave()
        self.params = self._params(size, ini_path)

    # --- actions -------------------------------------------------------------------------

    def load_demos(self) -> None:
        items = [self.state.add_motion(d.clip) for d in demo.demos()]
        self.state.assign(items[0], "A")
        self.state.assign(items[1], "B")
        self.state.status = "Demo clips: a step-touch on A, a box step turning on B"

    def open_files(self, paths) -> None:
        """Files into the bin, read off the UI thread (a progress bar in the status bar, and
        Cancel); the first two that load go on A and B when those are empty."""
        paths = [os.fspath(p) for p in paths]
        if not paths:
            return
        self.state.status = f"Opening {len(paths)} file(s)..."
        self.state.jobs.start(
            "open",
            lambda job: read_files(paths, job.step),
            on_done=self._opened,
            on_error=lambda e: setattr(self.state, "status", f"Opening stopped: {e}"),
        )

    def open_files_now(self, paths) -> None:
        self._opened(read_files(paths))

    def _opened(self, items) -> None:
        self.state.add_items(items)
        self.remember([i.path for i in items if i.ok and i.path])
        for item in items:
            if not item.ok:
                continue
            for label in ("A", "B"):
                if self.state.actors[label].item is None:
                    self.state.assign(item, label)
                    break
        self.state.render_sequence()  # a missing clip of the sequence may be here now

    def locate(self, item) -> None:
        """Ask where a clip that is not there is now (the bin's Locate..., a red block)."""
        self.ask_path(
            f"Locate {item.name}",
            f"where {item.name} is now (it was {item.path})",
            lambda path: self.state.relink(item, path),
            native=(
                "open",
                ["Capture files", "*.bvh *.BVH *.ase *.ASE *.trc *.TRC *.c3d *.C3D", "All files", "*"],
                False,
            ),
        )

    def open_dialog(self) -> None:
        self.ask_path(
            "Open file",
            "the path of a BVH, ASE, TRC or C3D file",
            lambda path: self.open_files([path]),
            native=("open", CAPTURE_FILTERS, True),
        )

    def ask_path(
        self,
        title: str,
        hint: str,
        action: Callable[[str], object],
        native: tuple[str, list[str] | None, bool] | None = None,
    ) -> None:
        """A path from the person: the system's file dialog where there is one (native =
        (kind, filters, many)), else a path box. `action(path)` gets the answer."""
        if native is not None and any(shutil.which(t) for t in DIALOG_TOOLS):
            from imgui_bundle import portable_file_dialogs as pfd

            kind, filters, many = native
            if kind == "open":
                self.dialog = pfd.open_file(title, os.getcwd(), filters, pfd.opt.multiselect if many else pfd.opt.none)
            elif kind == "save":
                self.dialog = pfd.save_file(title, os.getcwd(), filters)
            else:
                self.dialog = pfd.select_folder(title, os.getcwd())
            self.dialog_action = action
            return
        self.prompt = (title, hint, action)
        self.prompt_open = True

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

    def _guarded(self, label: str, fn) -> None:
        """A panel's bug must not take the editor (and a person's unsaved work) down: the
        panel's imgui state is recovered, the error shown, and the editor goes on. Tests
        (SEAM_STRICT=1) want it raised."""
        saved = imgui.internal.ErrorRecoveryState()
        imgui.internal.error_recovery_store_state(saved)
        try:
            fn()
        except Exception as e:
            if os.environ.get("SEAM_STRICT") == "1":
                raise
            imgui.internal.error_recovery_try_to_recover_window_state(saved)
            message = f"{label}: {type(e).__name__}: {e}"
            if message not in self.panel_errors:
                self.panel_errors.append(message)
                traceback.print_exc()
            self.state.status = f"Internal error in the {message} (the editor carries on; please report it)"

    def _before_exit(self) -> None:
        """The window is closing: the render thread ends and the GL objects are freed while
        their context is still current, so that nothing of this editor runs on in a process
        that goes on (a test run, a script that opened the editor and then runs core.batch)."""
        self.state.edit.worker.close()
        if self.renderer is not None:
            self.renderer.release()

    def _post_init(self) -> None:
        self.renderer = Renderer()
        io = imgui.get_io()
        io.config_windows_move_from_title_bar_only = True
        if os.environ.get("SEAM_STRICT") != "1":
            io.config_error_recovery_enable_assert = False  # recover, as _guarded asks
        try:
            import glfw
            from imgui_bundle import glfw_utils

            self._drop_callback = lambda _win, paths: self.on_drop(paths)
            # the stubs give the C callback's (window, count, paths); pyGLFW calls ours with (window, paths)
            glfw.set_drop_callback(glfw_utils.glfw_window_hello_imgui(), self._drop_callback)  # type: ignore[arg-type]
        except Exception as e:  # drops are a convenience; the editor works without them
            self.state.status = f"Dropping files is not available here ({type(e).__name__})"
        try:
            import glfw
            from imgui_bundle import glfw_utils

            self._close_callback = lambda win: self.on_close_request(win)
            glfw.set_window_close_callback(glfw_utils.glfw_window_hello_imgui(), self._close_callback)
        except Exception as e:  # without it, closing the window quits as Quit would not
            self.state.status = f"Closing the window cannot ask about unsaved changes here ({type(e).__name__})"

    def on_close_request(self, window) -> None:
        """The window's close button (or Alt+F4): with unsaved changes, the window stays
        and the editor asks, as Quit does."""
        if self._quitting or not self.unsaved():
            return
        import glfw

        glfw.set_window_should_close(window, False)
        self.params.app_shall_exit = False
        self.guarded("closing", self.quit_now)

    def quit(self) -> None:
        """File > Quit: asks first when there are unsaved changes."""
        self.guarded("quitting", self.quit_now)

    def quit_now(self) -> None:
        self._quitting = True
        self.params.app_shall_exit = True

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
            self.dialog, action = None, self.dialog_action
            if chosen and action is not None:
                for path in [chosen] if isinstance(chosen, str) else chosen:
                    action(path)
        self.autosave_tick()
        self._update_title()
        if st.locate_request is not None:
            item, st.locate_request = st.locate_request, None
            self.locate(item)
        if st.focus_panel is not None:
            self.params.docking_params.focus_dockable_window(st.focus_panel)
            st.focus_panel = None
        has_cuts = bool(st.edit.sequence.cuts)
        if has_cuts and not self._had_cuts and self.frames:  # a sequence begins: its panels to the front
            self.params.docking_params.focus_dockable_window("Sequence")
            self.params.docking_params.focus_dockable_window("Match")
        self._had_cuts = has_cuts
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
        K = imgui.Key
        if not io.want_text_input and not imgui.is_any_item_active():
            transport.handle_keys(self.state)
            if io.key_ctrl:
                if imgui.is_key_pressed(K.o, False):
                    self.open_project_dialog() if io.key_shift else self.open_dialog()
                if imgui.is_key_pressed(K.s, False):
                    self.save_project_as() if io.key_shift else self.save_project()
                if imgui.is_key_pressed(K.z, False):
                    self.redo() if io.key_shift else self.undo()
                if imgui.is_key_pressed(K.y, False):
                    self.redo()
                if imgui.is_key_pressed(K.e, False):
                    self.export_sequence_dialog()
                if imgui.is_key_pressed(K.n, False):
                    self.new_project()
                if imgui.is_key_pressed(K.q, False):
                    self.quit()
            else:
                if imgui.is_key_pressed(K.m, False):  # the viewport has no M of its own
                    match_panel.snap(self.state)
                if not viewport.has_keys():  # I and O in the viewport move the actors
                    if imgui.is_key_pressed(K.i, False):
                        self.state.mark(0)
                    if imgui.is_key_pressed(K.o, False):
                        self.state.mark(1)
                    if imgui.is_key_pressed(K.delete, False) and self.state.edit.selection is not None:
                        self.delete_selected()
            if imgui.is_key_pressed(K.f1, False) or (io.key_shift and imgui.is_key_pressed(K.slash)):
                self.state.view.help_open = not self.state.view.help_open
        self._path_prompt()
        self._unsaved_prompt()
        self._autosave_offer()
        shortcuts.show(self.state)

    def _path_prompt(self) -> None:
        if self.prompt is None:
            return
        title, hint, action = self.prompt
        if self.prompt_open:
            imgui.open_popup(title)
            self.prompt_open = False
        if imgui.begin_popup_modal(title, None, imgui.WindowFlags_.always_auto_resize)[0]:
            imgui.text(f"No native file dialog on this machine: type {hint}.")
            imgui.set_next_item_width(520)
            enter, self.path_text = imgui.input_text("Path", self.path_text, imgui.InputTextFlags_.enter_returns_true)
            if imgui.button("OK") or enter:
                imgui.close_current_popup()
                self.prompt = None
                action(os.path.expanduser(self.path_text.strip()))
            imgui.same_line()
            if imgui.button("Cancel"):
                imgui.close_current_popup()
                self.prompt = None
            imgui.end_popup()

    def _menus(self) -> None:
        if imgui.begin_menu("File"):
            if imgui.menu_item("Open...", "Ctrl+O", False)[0]:
                self.open_dialog()
            if imgui.menu_item("Demo clips", "", False)[0]:
                self.load_demos()
            imgui.separator()
            if imgui.menu_item("New project", "Ctrl+N", False)[0]:
                self.new_project()
            if imgui.menu_item("Open project...", "Ctrl+Shift+O", False)[0]:
                self.open_project_dialog()
            if imgui.menu_item("Save project", "Ctrl+S", False)[0]:
                self.save_project()
            if imgui.menu_item("Save project as...", "Ctrl+Shift+S", False)[0]:
                self.save_project_as()
            if imgui.begin_menu("Open recent", bool(self.recent)):
                for k, path in enumerate(self.recent):
                    if imgui.menu_item(f"{os.path.basename(path)}###recent{k}", "", False)[0]:
                        if path.endswith(proj.SUFFIX):
                            self.guarded("opening another project", functools.partial(self.open_project, path))
                        else:
                            self.open_files([path])
                    tip(path)
                imgui.end_menu()
            imgui.separator()
            if imgui.menu_item("Export sequence (BVH)...", "Ctrl+E", False, bool(self.state.edit.sequence.cuts))[0]:
                self.export_sequence_dialog()
            item = self.state.selected_item()
            if imgui.menu_item("Export clip (BVH)...", "", False, item is not None and item.can_export)[0]:
                self.export_clip_dialog(item)
            if imgui.menu_item("Save screenshot (PNG)...", "", False)[0]:
                self.screenshot_dialog()
            if imgui.menu_item("Motion database...", "", False)[0]:
                self.choose_database()
            if imgui.menu_item("In-betweening model...", "", False)[0]:
                self.choose_model()
            imgui.separator()
            if imgui.menu_item("Quit", "Ctrl+Q", False)[0]:
                self.quit()
            imgui.end_menu()
        if imgui.begin_menu("Edit"):
            ed = self.state.edit
            undo = ed.undo_stack[-1][0] if ed.undo_stack else ""
            redo = ed.redo_stack[-1][0] if ed.redo_stack else ""
            if imgui.menu_item(f"Undo {undo}###undo", "Ctrl+Z", False, bool(undo))[0]:
                self.undo()
            if imgui.menu_item(f"Redo {redo}###redo", "Ctrl+Shift+Z", False, bool(redo))[0]:
                self.redo()
            imgui.separator()
            if imgui.menu_item("Delete", "Delete", False, ed.selection is not None)[0]:
                self.delete_selected()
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
        assert self.renderer is not None, "made in _post_init, before the first frame"
        viewport.show(self.state, self.renderer)
        if getattr(self, "_want_pixels", False):
            self.pixels = self.renderer.read_pixels()
            self._want_pixels = False
            if self._pixels_to is not None:  # File > Save screenshot: the frame just drawn
                path, self._pixels_to = self._pixels_to, None
                self.write_screenshot(path, self.pixels)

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
        # No multisampled window: ImGui anti-aliases its own edges and text, and the
        # viewport draws into a framebuffer of its own. hello_imgui asks for 8 samples; on a
        # software rasteriser (Mesa's llvmpipe: no GPU) 4 of them double every frame's cost
        # for 0.06% of pixels that differ by a few levels on a rounded corner.
        p.renderer_backend_options.open_gl_options.anti_aliasing_samples = 0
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
        cb.before_exit = self._before_exit
        cb.pre_new_frame = self._timed(self._pre_new_frame)
        cb.show_gui = self._timed(self._global_keys)
        cb.show_menus = self._timed(self._menus)
        cb.show_status = self._timed(self._status)

        def split(new, direction, ratio, initial="MainDockSpace"):
            s = hello_imgui.DockingSplit()
            s.initial_dock, s.new_dock, s.direction, s.ratio = initial, new, direction, ratio
            return s

        # the right column runs the window's height (the Inspector and the Sequence panel read
        # best tall); the timeline runs under the bin and the viewport, as tall as its rows
        # need, the viewport taking what is left
        w, h = size
        p.docking_params.docking_splits = [
            split("InspectorSpace", imgui.Dir.right, RIGHT_COLUMN),
            split("TimelineSpace", imgui.Dir.down, min(0.4, TIMELINE_PX / max(h - MENU_STATUS_PX, 1))),
            split("BinSpace", imgui.Dir.left, min(0.4, BIN_PX / max(w * (1 - RIGHT_COLUMN), 1))),
            # the Inspector's space holds the Match view too
            split("CompressionSpace", imgui.Dir.down, 0.55, initial="InspectorSpace"),
        ]
        # one close button per panel (its tab's), not a second one at the dock node's right
        p.docking_params.main_dock_space_node_flags |= imgui.internal.DockNodeFlagsPrivate_.no_close_button
        st = self.state

        def window(label, dock, fn):
            def gui():
                self._panel_background()
                self._guarded(label, fn)

            w = hello_imgui.DockableWindow()
            w.label, w.dock_space_name, w.gui_function = label, dock, self._timed(gui)
            if label == "Timeline":  # its wheel zooms and scrolls the timeline, never the panel
                w.imgui_window_flags = imgui.WindowFlags_.no_scroll_with_mouse
            return w

        p.docking_params.dockable_windows = [
            window("Clip Bin", "BinSpace", lambda: bin_panel.show(st, self)),
            window("Viewport", "MainDockSpace", self._viewport),
            window("Timeline", "TimelineSpace", lambda: timeline.show(st)),
            window("Inspector", "InspectorSpace", lambda: inspector.show(st)),
            window("Match", "InspectorSpace", lambda: match_panel.show(st, self)),
            window("Compression", "CompressionSpace", lambda: compression_panel.show(st, self)),
            window("Foot slide", "CompressionSpace", lambda: footslide_panel.show(st)),
            window("Sequence", "CompressionSpace", lambda: sequence_panel.show(st, self)),
        ]
        return p

    @property
    def addons(self) -> immapp.AddOnsParams:
        return immapp.AddOnsParams(with_implot=True)

    def run(self) -> None:
        immapp.run(self.params, self.addons)


# the default layout, in pixels where a panel's rows decide it (hello_imgui takes ratios)
RIGHT_COLUMN = 0.3  # of the window's width: Inspector and Match above, Compression, Foot slide, Sequence below
TIMELINE_PX = 178  # its title, transport, ruler, two actor bars, the track and the range bar
BIN_PX = 220
MENU_STATUS_PX = 52  # the menu bar and the status bar

NO_DISPLAY = (
    "seam: no display to open a window on{why}: run the editor on a desktop, or under a virtual "
    "display: xvfb-run -a seam ..."
)


def _display_problem() -> str | None:
    """Why no window can open here (Linux without X or Wayland), or None."""
    if not sys.platform.startswith("linux"):
        return None
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return " (DISPLAY is not set)"
    try:  # a display that is set but cannot be reached: ask glfw quietly, before the window
        import glfw

        glfw.ERROR_REPORTING = "ignore"
        ok = glfw.init()
        if ok:
            glfw.terminate()
    except Exception:  # no python glfw to ask: the window will tell
        return None
    return None if ok else f" ({os.environ.get('DISPLAY') or os.environ.get('WAYLAND_DISPLAY')!r} cannot be opened)"


def _run_window(ed: Editor) -> int:
    """ed.run(), or one line and status 1 where no window can open."""
    try:
        ed.run()
    except RuntimeError as e:
        if "glfwInit" in str(e) or "window" in str(e).lower():
            print(NO_DISPLAY.format(why=f" ({os.environ.get('DISPLAY', '')!r} cannot be opened)"), file=sys.stderr)
            return 1
        raise
    return 0


def run(files, screenshot=None, frame=0, size=(1280, 720), project=None) -> int:
    """`seam [FILES...]`: the editor; with `screenshot`, render once at `frame` and save;
    with `project`, that project open."""
    if project is not None:
        try:
            proj.load(project)
        except proj.ProjectError as e:
            print(f"seam: {e}", file=sys.stderr)
            return 2
    if screenshot is not None:
        folder = os.path.dirname(os.path.abspath(screenshot))
        if not os.path.isdir(folder):
            print(f"seam: {screenshot}: the folder {folder} does not exist", file=sys.stderr)
            return 2
    why = _display_problem()
    if why is not None:
        print(NO_DISPLAY.format(why=why), file=sys.stderr)
        return 1
    if screenshot is None:
        ed = Editor(files, size=size, project=project)
        return _run_window(ed)
    ed = Editor(
        files, size=size, ini_path=None, config_dir=None, project=project, demo_clips=not project, offer_autosave=False
    )
    # open the files now so that a bad one is reported before any window opens
    ed.state.pending_files = []
    ed.open_files_now(files)
    ed.state.jobs.wait_all(600)  # a project's database
    ed.state.edit.worker.wait(600)
    ed.state.poll_jobs()
    bad = [i for i in ed.state.bin if not i.ok]
    for item in bad:
        print(f"seam: {item.error}", file=sys.stderr)
    if (files or project) and not ed.state.active_actors():
        return 1
    shown = ed.state.actors["A"] if ed.state.actors["A"].motion else None
    if shown is not None and not 0 <= frame < shown.motion.n_frames:
        what = shown.item.name if shown.item is not None else "A's clip"
        print(
            f"seam: --frame {frame} is outside {what} (frames 0-{shown.motion.n_frames - 1})",
            file=sys.stderr,
        )
        return 2
    ed.state.set_frame(frame, shown)

    def finish(editor):
        if editor.frames >= 6:
            editor.params.app_shall_exit = True

    ed.on_frame = finish
    ed.params.fps_idling.enable_idling = False
    status = _run_window(ed)
    if status:
        return status
    image = hello_imgui.final_app_window_screenshot()
    png.save(screenshot, image)
    print(f"{screenshot}: {image.shape[1]}x{image.shape[0]}, frame {frame}")
    return 0 if not bad else 1


__all__ = ["Editor", "run", "FormatError"]
