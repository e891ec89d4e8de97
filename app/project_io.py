"""The editor's file work on the edit: New, Open, Save and Save As of a project, its
autosave and the offer to restore it, Export sequence, choosing the motion database, and
undo/redo. A mixin of app.main.Editor: it uses the editor's state, jobs and path prompt."""

from __future__ import annotations

import datetime
import json
import os
from collections.abc import Callable
from typing import TYPE_CHECKING

from imgui_bundle import hello_imgui, imgui

from core import io
from core import project as proj
from core.sequence import Renderer, Sequence

from .edit import clips_of
from .state import BinItem, read_files

if TYPE_CHECKING:
    from .state import AppState

PROJECT_FILTERS = ["Seam projects", "*.seamproj", "All files", "*"]
RECENT = 10  # files in File > Open recent


class ProjectActions:
    # provided by app.main.Editor
    state: AppState
    config_dir: str | None
    params: hello_imgui.RunnerParams
    offer_autosave: bool
    unsaved_ask: tuple[str, Callable[[], object]] | None
    unsaved_open: bool
    recent: list[str]
    _title: str
    _pixels_to: str | None

    if TYPE_CHECKING:  # methods of app.main.Editor

        def ask_path(
            self,
            title: str,
            hint: str,
            action: Callable[[str], object],
            native: tuple[str, list[str] | None, bool] | None = None,
        ) -> None: ...

        def request_pixels(self) -> None: ...

    # --- undo ---------------------------------------------------------------------------------

    def undo(self) -> None:
        label = self.state.edit.undo()
        self.state.status = f"Undo {label}" if label else "Nothing to undo"
        self.state.render_sequence()

    def redo(self) -> None:
        label = self.state.edit.redo()
        self.state.status = f"Redo {label}" if label else "Nothing to redo"
        self.state.render_sequence()

    def delete_selected(self) -> None:
        st = self.state
        sel = st.edit.selection
        if sel is None:
            return
        kind, i = sel
        if kind == "cut" and i < len(st.edit.sequence.cuts):
            st.edit_sequence(st.edit.sequence.remove(i), "delete cut")
            st.status = f"Deleted cut {i + 1}"
        else:
            st.status = "A transition goes with its cuts: delete one of them, or set the transition to direct"

    # --- the project file ---------------------------------------------------------------------

    def _settings(self) -> dict:
        st = self.state
        v = st.view
        return {
            "view": {"mode": v.mode, "actor_size": v.actor_size, "floor_size": v.floor_size},
            "playback": {"speed": st.playback.speed, "loop": st.playback.loop},
            "compare_direct": st.edit.worker.compare,
        }

    def _apply_settings(self, settings: dict) -> None:
        st = self.state
        view, pb = settings.get("view", {}), settings.get("playback", {})
        try:
            if view.get("mode") in ("stick", "points"):
                st.view.mode = view["mode"]
            st.view.actor_size = float(view.get("actor_size", st.view.actor_size))
            st.view.floor_size = float(view.get("floor_size", st.view.floor_size))
            st.playback.speed = float(pb.get("speed", st.playback.speed))
            st.playback.loop = bool(pb.get("loop", st.playback.loop))
            st.edit.worker.compare = bool(settings.get("compare_direct", st.edit.worker.compare))
        except (TypeError, ValueError, AttributeError):  # someone's hand-edited settings: keep ours
            pass

    def new_project(self) -> None:
        """File > New project: asks first when there are unsaved changes."""
        self.guarded("starting a new project", self.new_project_now)

    def new_project_now(self) -> None:
        st = self.state
        self._set_project(None, [], Sequence(), None, {})
        st.status = "New project"

    # --- unsaved changes ------------------------------------------------------------------

    def unsaved(self) -> bool:
        st = self.state
        return st.edit.dirty(st.bin_paths())

    def guarded(self, doing: str, then: Callable[[], object]) -> None:
        """`then()`, now or, with unsaved changes, once the person has answered Save, Don't
        save or Cancel (what every desktop editor asks before quitting, New and Open)."""
        if not self.unsaved():
            then()
            return
        self.unsaved_ask = (doing, then)
        self.unsaved_open = True

    def answer_unsaved(self, answer: str) -> None:
        """'save', 'discard' or 'cancel' to the question guarded() asked. Save saves (asking
        where, for an untitled project) and then goes on, only if the save worked; Don't
        save drops the autosave and goes on; Cancel does nothing."""
        if self.unsaved_ask is None:
            return
        doing, then = self.unsaved_ask
        self.unsaved_ask = None
        st = self.state
        if answer == "cancel":
            st.status = f"Not {doing}: the changes are still here"
        elif answer == "discard":
            st.edit.drop_autosave()
            then()
        elif st.edit.path is not None:
            if self.save_project_to(st.edit.path):
                then()
        else:
            self.ask_path(
                "Save project as",
                "where to save the project (.seamproj)",
                lambda path: self.save_project_to(path) and then(),
                ("save", PROJECT_FILTERS, False),
            )

    def _unsaved_prompt(self) -> None:
        title = "Unsaved changes"
        if self.unsaved_ask is None:
            return
        if self.unsaved_open:
            imgui.open_popup(title)
            self.unsaved_open = False
        if imgui.begin_popup_modal(title, None, imgui.WindowFlags_.always_auto_resize)[0]:
            doing, _ = self.unsaved_ask
            ed = self.state.edit
            name = os.path.basename(ed.path) if ed.path else "the untitled project"
            imgui.text(f"Save the changes to {name} before {doing}?")
            n = len(ed.sequence.cuts)
            imgui.text_disabled(
                f"{n} cut{'s' if n != 1 else ''}. Don't save loses the changes since the last save."
                " Enter saves, Esc cancels."
            )
            K = imgui.Key
            answer = None
            if (
                imgui.button("Save")
                or imgui.is_key_pressed(K.enter, False)
                or imgui.is_key_pressed(K.keypad_enter, False)
            ):
                answer = "save"
            imgui.same_line()
            if imgui.button("Don't save"):
                answer = "discard"
            imgui.same_line()
            if imgui.button("Cancel") or imgui.is_key_pressed(K.escape, False):
                answer = "cancel"
            if answer is not None:
                imgui.close_current_popup()
            imgui.end_popup()
            if answer is not None:
                self.answer_unsaved(answer)
        elif self.unsaved_ask is not None and not imgui.is_popup_open(title):
            self.unsaved_open = True

    def _set_project(
        self, path, items: list[BinItem], sequence: Sequence, database: str | None, settings, model: str | None = None
    ) -> None:
        st = self.state
        for a in st.actors.values():
            a.item, a._cached = None, None
        st.bin = list(items)
        st.bin_selection = None
        ed = st.edit
        ed.path = os.path.abspath(path) if path else None
        ed.sequence = sequence
        ed.undo_stack.clear()
        ed.redo_stack.clear()
        ed.selection = None
        ed.marks.clear()
        ed.result = None
        st.sequence_on_actors = True
        st._sequence_start = None
        self._apply_settings(settings or {})
        ed.settings = dict(settings or {})
        if database != ed.database_folder:
            ed.database, ed.database_folder = None, None
            if database:
                self.set_database(database)
        if model != ed.model_path:
            ed.model, ed.model_path = None, None
            if model:
                self.set_model(model)
        ed.mark_saved(st.bin_paths())
        st.render_sequence()
        shown = [i for i in items if i.ok]
        if not sequence.cuts:
            for item, label in zip(shown, ("A", "B")):
                st.assign(item, label)

    def open_project_dialog(self) -> None:
        """File > Open project: asks first when there are unsaved changes."""
        self.guarded(
            "opening another project",
            lambda: self.ask_path(
                "Open project", "the path of a .seamproj file", self.open_project, ("open", PROJECT_FILTERS, False)
            ),
        )

    def _read_project(self, path):
        try:
            return proj.load(path), None
        except proj.ProjectError as e:
            return None, str(e)

    def open_project(self, path: str) -> None:
        """Open a project: its clips are read off the UI thread; a clip that is not there
        stays in the bin as missing and its cuts are marked."""
        p, problem = self._read_project(path)
        if p is None:
            self.state.status = f"Could not open the project: {problem}"
            return
        self.state.status = f"Opening {os.path.basename(path)}..."
        self.state.jobs.start(
            "open project",
            lambda job: read_files(p.clips, job.step),
            on_done=lambda items: self._opened_project(path, p, items),
            on_error=lambda e: setattr(self.state, "status", f"Opening stopped: {e}"),
        )

    def open_project_now(self, path: str) -> None:
        p, problem = self._read_project(path)
        if p is None:
            self.state.status = f"Could not open the project: {problem}"
            return
        self._opened_project(path, p, read_files(p.clips))

    def _opened_project(self, path: str, p: proj.Project, items: list[BinItem]) -> None:
        self._set_project(path, items, p.sequence, p.database, p.settings, p.model)
        self.remember([path])
        missing = [i.name for i in items if not i.ok]
        st = self.state
        st.status = f"Opened {os.path.basename(path)}" + (
            f": {len(missing)} clip(s) missing ({', '.join(missing)})" if missing else ""
        )
        recent = st.edit.newer_autosave()
        if recent and self.offer_autosave:
            st.edit.offer = recent

    def offer_untitled_autosave(self) -> None:
        recent = self.state.edit.newer_autosave()
        if recent and self.state.edit.path is None and self.offer_autosave:
            self.state.edit.offer = recent

    def save_project(self) -> None:
        if self.state.edit.path is None:
            self.save_project_as()
        else:
            self.save_project_to(self.state.edit.path)

    def save_project_as(self) -> None:
        self.ask_path(
            "Save project as",
            "where to save the project (.seamproj)",
            self.save_project_to,
            ("save", PROJECT_FILTERS, False),
        )

    def save_project_to(self, path: str) -> bool:
        st = self.state
        if not path:
            return False
        if not path.endswith(proj.SUFFIX):
            path += proj.SUFFIX
        ed = st.edit
        ed.settings = self._settings()
        project, problem = ed.project(st.bin)
        if project is None:
            st.status = f"Not saved: {problem}"
            return False
        old_sidecar = ed.autosave_path()
        try:
            proj.save(project, path)
        except OSError as e:
            st.status = f"Not saved: {path}: {e.strerror or e}"
            return False
        ed.path = os.path.abspath(path)
        ed.mark_saved(st.bin_paths())
        self.remember([path])
        for sidecar in {old_sidecar, ed.autosave_path()}:
            if sidecar and os.path.exists(sidecar):
                try:
                    os.unlink(sidecar)
                except OSError:
                    pass
        st.status = f"Saved {path}"
        return True

    # --- autosave -----------------------------------------------------------------------------

    def autosave_tick(self, force: bool = False) -> None:
        st = self.state
        ed = st.edit
        ed.settings = self._settings()
        if ed.autosave(st.bin, st.bin_paths(), force):
            st.status = f"Autosaved to {ed.autosave_path()}"

    def _autosave_offer(self) -> None:
        ed = self.state.edit
        if ed.offer is None:
            return
        title = "Restore unsaved work?"
        if not imgui.is_popup_open(title):
            imgui.open_popup(title)
        if imgui.begin_popup_modal(title, None, imgui.WindowFlags_.always_auto_resize)[0]:
            try:
                when = datetime.datetime.fromtimestamp(os.path.getmtime(ed.offer)).strftime("%Y-%m-%d %H:%M:%S")
            except OSError:
                when = "a time unknown"
            what = os.path.basename(ed.path) if ed.path else "an untitled project"
            imgui.text(f"Seam kept changes to {what} that were not saved (autosave of {when}).")
            imgui.text_disabled(self._autosave_holds(ed.offer))
            if imgui.button("Restore"):
                self.restore_autosave()
                imgui.close_current_popup()
            imgui.same_line()
            if imgui.button("Discard"):
                try:
                    os.unlink(ed.offer)
                except OSError:
                    pass
                ed.offer = None
                imgui.close_current_popup()
            imgui.same_line()
            if imgui.button("Keep for later"):  # offered again next time; nothing is deleted
                ed.offer = None
                imgui.close_current_popup()
            imgui.end_popup()

    def _autosave_holds(self, path: str) -> str:
        """What an autosave holds, in a line: its clips and cuts."""
        try:
            p = proj.load(path)
        except proj.ProjectError as e:
            return f"(it cannot be read: {e})"
        names = ", ".join(os.path.basename(c) for c in p.clips[:4]) + (", ..." if len(p.clips) > 4 else "")
        n = len(p.sequence.cuts)
        return f"It holds {len(p.clips)} clip(s) ({names}) and {n} cut{'s' if n != 1 else ''}."

    def restore_autosave(self) -> None:
        st = self.state
        ed = st.edit
        sidecar, ed.offer = ed.offer, None
        if sidecar is None:
            return
        p, problem = self._read_project(sidecar)
        if p is None:
            st.status = f"The autosave could not be read: {problem}"
            return
        path = ed.path
        items = read_files(p.clips)
        self._set_project(path, items, p.sequence, p.database, p.settings, p.model)
        ed._saved = None  # what was restored is not saved yet
        st.status = "Restored the autosave: save to keep it"

    # --- export and the database --------------------------------------------------------------

    def export_sequence_dialog(self) -> None:
        if not self.state.edit.sequence.cuts:
            self.state.status = "Nothing to export: the sequence has no cut"
            return
        self.ask_path(
            "Export sequence",
            "where to write the sequence (.bvh)",
            self.export_sequence,
            ("save", ["BVH", "*.bvh"], False),
        )

    def export_sequence(self, path: str) -> None:
        """The sequence rendered anew (as `seam render-sequence` renders its project) and
        written as BVH, off the UI thread, atomically."""
        st = self.state
        if not path:
            return
        if not path.lower().endswith(".bvh"):
            path += ".bvh"
        inputs = {os.path.abspath(p) for p in st.bin_paths() if p}
        if os.path.abspath(path) in inputs:
            st.status = f"Not exported: {path} is one of the bin's clips"
            return
        seq, clips, db = st.edit.sequence, clips_of(st.bin), st.edit.database

        def work(job):
            rendered = Renderer(db).render(seq, clips, lambda done, total: job.step(done, total + 1, "blending"))
            if rendered.clip is None:
                raise ValueError("no cut of the sequence can be rendered")
            job.step(1, 1, "writing")
            io.save(rendered.clip, path)
            return rendered

        st.jobs.start(
            "export",
            work,
            on_done=lambda r: setattr(st, "status", f"Exported {r.n_frames} frames to {path}"),
            on_error=lambda e: setattr(st, "status", f"Not exported: {e}"),
        )

    def choose_database(self) -> None:
        self.ask_path(
            "Motion database",
            "the folder of capture files transitions are searched in",
            self.set_database,
            ("folder", None, False),
        )

    def set_database(self, folder: str) -> None:
        from core.transition import database

        st = self.state
        folder = os.path.abspath(folder)
        if not os.path.isdir(folder):
            st.status = f"{folder}: no such folder (the motion database)"
            return
        for j in st.jobs.running:
            if j.name == "database":
                j.cancel()

        def work(job):
            return database.build([folder], progress=lambda done, total, name: job.step(done, total, name))

        def done(db):
            if not db.groups:
                st.status = f"{folder}: no capture file there can be read (the motion database is empty)"
                return
            st.edit.database, st.edit.database_folder = db, folder
            st.status = f"Motion database: {db.n_files} files, {db.n_frames:,} frames"
            st.render_sequence()

        st.edit.database_folder = folder  # the project keeps it even before it is read
        st.jobs.start("database", work, on_done=done, on_error=lambda e: setattr(st, "status", f"Database: {e}"))

    def choose_model(self) -> None:
        self.ask_path(
            "In-betweening model",
            "a model file made by seam train-inbetween (learned transitions use it)",
            self.set_model,
            ("open", ["Seam in-betweening model", "*.seamnn"], False),
        )

    def set_model(self, path: str) -> None:
        """Read the in-betweening model of learned transitions (off the UI thread)."""
        from core.learn import modelfile

        st = self.state
        path = os.path.abspath(path)
        for j in st.jobs.running:
            if j.name == "model":
                j.cancel()

        def done(model):
            st.edit.model, st.edit.model_path = model, path
            s = model.sizes
            st.status = (
                f"In-betweening model: {os.path.basename(path)}, {model.n_joints} joints at {s.fps:g} fps, "
                f"gaps up to {s.max_missing / s.fps:g} s"
            )
            st.render_sequence()

        st.edit.model_path = path  # the project keeps it even before it is read
        st.jobs.start(
            "model",
            lambda job: modelfile.load(path),
            on_done=done,
            on_error=lambda e: setattr(st, "status", f"In-betweening model: {e}"),
        )

    # --- clips, results and screenshots -------------------------------------------------------

    def export_clip_dialog(self, item) -> None:
        self.ask_path(
            "Export clip",
            f"where to write {item.name} (.bvh)",
            lambda path: self.export_clip(item, path),
            ("save", ["BVH", "*.bvh"], False),
        )

    def export_clip(self, item, path: str) -> None:
        """A bin clip (a decoded or repaired one too) written as BVH, off the UI thread,
        atomically; never over one of the bin's files."""
        st = self.state
        if not path:
            return
        if not path.lower().endswith(".bvh"):
            path += ".bvh"
        if not item.can_export:
            st.status = f"Not exported: {item.name} has no skeleton (markers cannot be written as BVH)"
            return
        if os.path.abspath(path) in {os.path.abspath(p) for p in st.bin_paths() if p}:
            st.status = f"Not exported: {path} is one of the bin's clips"
            return
        clip = item.motion

        def work(job):
            job.step(0, 1, "writing")
            io.save(clip, path)
            return path

        def done(written: str) -> None:
            st.status = f"Exported {item.name} to {written}"
            self.remember([written])

        st.jobs.start("export clip", work, on_done=done, on_error=lambda e: st.tell(f"Not exported: {e}", "error"))

    def save_seamz(self, item) -> None:
        self.ask_path(
            "Save .seamz",
            f"where to write {item.name} (.seamz)",
            lambda path: self.save_seamz_to(item, path),
            ("save", ["Seam compressed clips", "*.seamz"], False),
        )

    def save_seamz_to(self, item, path: str) -> bool:
        from core.io.atomic import write_bytes

        st = self.state
        r = item.preview
        if not path or r is None or not r.data:
            return False
        if not path.endswith(".seamz"):
            path += ".seamz"
        try:
            write_bytes(path, r.data)
        except OSError as e:
            st.tell(f"Not saved: {path}: {e.strerror or e}", "error")
            return False
        st.status = f"Saved {item.name} to {path} ({len(r.data):,} bytes)"
        return True

    def screenshot_dialog(self) -> None:
        self.ask_path(
            "Save screenshot",
            "where to write the viewport as PNG",
            self.save_screenshot,
            ("save", ["PNG", "*.png"], False),
        )

    def save_screenshot(self, path: str) -> None:
        """The viewport's next frame written as PNG (read where GL is current, after it is drawn)."""
        if not path:
            return
        if not path.lower().endswith(".png"):
            path += ".png"
        self.request_pixels()
        self._pixels_to = path

    def write_screenshot(self, path: str, pixels) -> None:
        from .render import png

        try:
            png.save(path, pixels)
        except OSError as e:
            self.state.tell(f"Not saved: {path}: {e.strerror or e}", "error")
            return
        self.state.status = f"Saved the viewport ({pixels.shape[1]}x{pixels.shape[0]}) to {path}"

    # --- recent files -------------------------------------------------------------------------

    def recent_path(self) -> str | None:
        return os.path.join(self.config_dir, "recent.json") if self.config_dir else None

    def read_recent(self) -> list[str]:
        path = self.recent_path()
        try:
            with open(path) as f:  # type: ignore[arg-type]
                data = json.load(f)
            return [p for p in data if isinstance(p, str)][:RECENT]
        except (OSError, TypeError, ValueError):  # none yet, or not ours: start afresh
            return []

    def remember(self, paths) -> None:
        """The files opened or written last, newest first (File > Open recent), kept in the
        config folder."""
        for p in paths:
            p = os.path.abspath(p)
            self.recent = [p] + [q for q in self.recent if q != p]
        del self.recent[RECENT:]
        target = self.recent_path()
        if target is None:
            return
        try:
            from core.io.atomic import atomic_open

            os.makedirs(os.path.dirname(target), exist_ok=True)
            with atomic_open(target, "w", encoding="utf-8") as f:
                json.dump(self.recent, f, indent=1)
        except OSError:  # a convenience: never a reason to stop
            pass

    # --- the window title ---------------------------------------------------------------------

    def window_title(self) -> str:
        st = self.state
        name = os.path.basename(st.edit.path) if st.edit.path else "untitled"
        return f"Seam - {name}{' *' if st.edit.dirty(st.bin_paths()) else ''}"

    def _update_title(self) -> None:
        title = self.window_title()
        if title == self._title:
            return
        self._title = title
        try:
            import glfw
            from imgui_bundle import glfw_utils

            glfw.set_window_title(glfw_utils.glfw_window_hello_imgui(), title)
        except Exception:  # a title is a convenience; never a reason to stop
            pass
