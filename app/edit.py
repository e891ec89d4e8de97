"""The edit as the editor holds it: the sequence, its undo history, the project file and
its autosave, and the worker that renders the sequence (and its directly joined twin for
actor B) off the UI thread. Plain state and threads; no GL, no imgui: computing is
core.sequence's."""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, replace

from core import project as proj
from core.clip import Clip
from core.sequence import Curves, Rendered, Renderer, Sequence, SequenceError, Transition, curves
from core.transition import join

from .jobs import Cancelled, lower_priority

HISTORY = 200  # undo steps kept
# while a handle is dragged, a search transition averages this many of its best pieces (the
# final render on release averages join.AVERAGE): a re-blend then keeps up with the drag
DRAFT_AVERAGE = 5
# and re-blends at most this often (s): the UI thread and the software rasteriser share two
# cores with the worker, and a length that changes every frame need not be blended every frame
DRAFT_INTERVAL_S = 1 / 30
AUTOSAVE_S = 60.0  # seconds between autosaves while edits go on without a pause
SETTLE_S = 2.0  # an edit is autosaved this long after the last change, once they pause


@dataclass
class Result:
    """One finished render: the sequence as asked, what it gave, its curves, the same
    sequence joined directly (for B), or the error that stopped it."""

    sequence: Sequence
    rendered: Rendered | None
    curves: Curves | None
    direct: Rendered | None
    error: str | None
    seconds: float
    complete: bool = True  # False: the sequence alone, its curves and direct twin to follow
    draft: bool = False  # made while dragging, with DRAFT_AVERAGE pieces


def direct_twin(seq: Sequence, rendered: Rendered) -> Sequence:
    """The sequence with every transition direct and as long as the rendered one, so that
    both versions keep time with each other."""
    lengths = {t.index: t.frames for t in rendered.transitions}
    return Sequence(
        seq.cuts,
        tuple(
            Transition("direct", lengths.get(i, t.length), None, None, t.shape, t.foot_alternating, t.foot_lock)
            for i, t in enumerate(seq.transitions)
        ),
    )


class RenderWorker:
    """One thread rendering the newest sequence asked for (requests that came meanwhile are
    dropped but the last). The rendered sequence is handed back at once; then its curves,
    its direct twin and their foot-slide analyses, unless a newer request is waiting, as it
    is while a handle is dragged: A follows the drag at the rate of one blend."""

    def __init__(self, analyse=None):
        self.renderer = Renderer()
        self.direct_renderer = Renderer()
        self.analyse = analyse  # called with each rendered clip in the worker (foot-slide analysis)
        self._lock = threading.Condition()
        self._wanted: tuple | None = None
        self._result: Result | None = None
        self._busy = False
        self._last = 0.0  # when the last render began
        self._closed = False
        self.compare = True
        self._thread: threading.Thread | None = None  # started by the first submit()

    def close(self, timeout: float = 5.0) -> None:
        """End the thread (after the render it is in, if any): an editor that closes leaves
        no thread of its own in the process, holding its clips and its GL objects' owners."""
        with self._lock:
            self._closed = True
            self._wanted = None
            self._lock.notify()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout)

    def submit(self, sequence: Sequence, clips: list, database, draft: bool = False, model=None) -> None:
        """Render `sequence` next; `draft`: while dragging (fewer pieces averaged, no extras).
        `model`: the in-betweening model of learned transitions."""
        with self._lock:
            self._wanted = (sequence, list(clips), database, self.compare, draft, model)
            self._closed = False
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._loop, name="seam-render", daemon=True)
                self._thread.start()
            self._lock.notify()

    @property
    def busy(self) -> bool:
        return self._busy or self._wanted is not None

    def take(self) -> Result | None:
        """The newest finished result, once."""
        with self._lock:
            r, self._result = self._result, None
            return r

    def wait(self, timeout: float = 60.0) -> None:
        end = time.monotonic() + timeout
        while self.busy and time.monotonic() < end:
            time.sleep(0.002)

    def _newer(self, *_):
        if self._wanted is not None or self._closed:
            raise Cancelled("a newer sequence")

    def _publish(self, res: Result) -> None:
        with self._lock:
            self._result = res

    def _loop(self) -> None:
        lower_priority()
        while True:
            with self._lock:
                while self._wanted is None and not self._closed:
                    self._lock.wait()
                if self._closed:
                    return
                due = self._last + DRAFT_INTERVAL_S
                while self._wanted is not None and self._wanted[4] and time.perf_counter() < due:
                    self._busy = True  # a draft: newer lengths come meanwhile
                    self._lock.wait(due - time.perf_counter())
                if self._closed or self._wanted is None:
                    self._busy = False
                    if self._closed:
                        return
                    continue
                seq, clips, db, compare, draft, model = self._wanted
                self._wanted = None
                self._busy = True
            t0 = self._last = time.perf_counter()
            try:
                self._render(seq, clips, db, compare, t0, draft, model)
            except Cancelled:  # the extras, dropped for a newer sequence
                pass
            except Exception as e:  # shown in the Sequence panel; the editor carries on
                self._publish(Result(seq, None, None, None, f"rendering failed: {type(e).__name__}: {e}", 0.0))
            with self._lock:
                self._busy = False

    def _render(self, seq, clips, db, compare, t0, draft: bool = False, model=None) -> None:
        self.renderer.set_database(db)
        self.direct_renderer.set_database(db)
        self.renderer.set_model(model)
        self.renderer.average = DRAFT_AVERAGE if draft else join.AVERAGE
        try:
            rendered = self.renderer.render(seq, clips)
        except SequenceError as e:
            self._publish(Result(seq, None, None, None, str(e), time.perf_counter() - t0))
            return
        self._publish(Result(seq, rendered, None, None, None, time.perf_counter() - t0, complete=False, draft=draft))
        if draft:  # the extras come with the final render, on release
            return
        self._newer()
        cv = curves(rendered)
        self._newer()
        if rendered.clip is not None and self.analyse is not None:
            self.analyse(rendered.clip)
        direct = None
        if compare and rendered.transitions:
            self._newer()
            direct = self.direct_renderer.render(direct_twin(seq, rendered), clips, self._newer)
            if direct.clip is not None and self.analyse is not None:
                self._newer()
                self.analyse(direct.clip)
        self._publish(Result(seq, rendered, cv, direct, None, time.perf_counter() - t0))


class Edit:
    """The sequence being edited, with undo/redo (one step per edit; a drag is one step),
    the project file it belongs to, and the latest render."""

    def __init__(self, config_dir: str | None = None, analyse=None):
        self.sequence = Sequence()
        self.undo_stack: list[tuple[str, Sequence]] = []
        self.redo_stack: list[tuple[str, Sequence]] = []
        self.path: str | None = None  # the project file, once saved or opened
        self.database_folder: str | None = None
        self.database = None
        self.model_path: str | None = None  # the in-betweening model of learned transitions
        self.model = None  # core.learn.model.Model, once read
        self.settings: dict = {}  # the editor's settings as the project file keeps them
        self.selection: tuple[str, int] | None = None  # ("cut", i) or ("transition", i)
        self.worker = RenderWorker(analyse)
        self.result: Result | None = None
        self.marks: dict[int, list[int | None]] = {}  # bin item id -> [in, out] marked with I and O
        self.config_dir = config_dir
        self._drag: tuple[str, Sequence] | None = None
        self._saved: tuple | None = self.snapshot([])
        self._last_autosave = time.monotonic()
        self._seen: tuple | None = self._saved  # the project as the last autosave tick saw it
        self._changed_at = time.monotonic()  # when it last changed
        self._autosaved: tuple | None = self._saved  # what the last autosave holds
        self.data_dir = config_dir  # where an untitled project's autosave goes
        self.offer: str | None = None  # an autosave to offer back
        self.message = ""

    # --- edits -------------------------------------------------------------------------------

    def apply(self, sequence: Sequence, label: str) -> None:
        """Make `sequence` the edit, as one undo step called `label`."""
        if sequence == self.sequence:
            return
        self.undo_stack.append((label, self.sequence))
        del self.undo_stack[:-HISTORY]
        self.redo_stack.clear()
        self.sequence = sequence
        self._keep_selection()

    def begin_drag(self, label: str) -> None:
        self._drag = (label, self.sequence)

    def drag_to(self, sequence: Sequence) -> None:
        """While dragging: the edit follows the handle; nothing is recorded yet."""
        self.sequence = sequence

    def end_drag(self) -> None:
        """The drag is over: one undo step from where it began, if anything changed."""
        if self._drag is None:
            return
        label, before = self._drag
        self._drag = None
        if before != self.sequence:
            self.undo_stack.append((label, before))
            del self.undo_stack[:-HISTORY]
            self.redo_stack.clear()

    @property
    def dragging(self) -> bool:
        return self._drag is not None

    def undo(self) -> str | None:
        if not self.undo_stack:
            return None
        label, before = self.undo_stack.pop()
        self.redo_stack.append((label, self.sequence))
        self.sequence = before
        self._keep_selection()
        return label

    def redo(self) -> str | None:
        if not self.redo_stack:
            return None
        label, after = self.redo_stack.pop()
        self.undo_stack.append((label, self.sequence))
        self.sequence = after
        self._keep_selection()
        return label

    def renumber(self, removed: int) -> None:
        """Bin item `removed` is gone: clip numbers after it move down, here and in the
        history (a cut of it in an older state becomes a missing cut)."""

        def fix(s: Sequence) -> Sequence:
            cuts = tuple(
                replace(c, clip=-1) if c.clip == removed else replace(c, clip=c.clip - 1) if c.clip > removed else c
                for c in s.cuts
            )
            return Sequence(cuts, s.transitions)

        self.sequence = fix(self.sequence)
        self.undo_stack = [(lb, fix(s)) for lb, s in self.undo_stack]
        self.redo_stack = [(lb, fix(s)) for lb, s in self.redo_stack]
        if self._drag is not None:
            self._drag = (self._drag[0], fix(self._drag[1]))

    def _keep_selection(self) -> None:
        if self.selection is None:
            return
        kind, i = self.selection
        n = len(self.sequence.cuts) if kind == "cut" else len(self.sequence.transitions)
        if i >= n:
            self.selection = (kind, n - 1) if n else None

    # --- rendering ---------------------------------------------------------------------------

    def request_render(self, clips: list) -> None:
        self.worker.submit(self.sequence, clips, self.database, draft=self.dragging, model=self.model)

    def poll(self) -> Result | None:
        r = self.worker.take()
        if r is not None:
            self.result = r
        return r

    @property
    def rendered(self) -> Rendered | None:
        return self.result.rendered if self.result is not None else None

    # --- the project file --------------------------------------------------------------------

    def snapshot(self, bin_paths: list) -> tuple:
        return (self.sequence, tuple(bin_paths), self.database_folder, self.model_path)

    def dirty(self, bin_paths: list, snap: tuple | None = None) -> bool:
        """Unsaved changes: the project differs from what was saved or opened. Clips opened
        to look at, with no sequence and no project file, are nothing to save. `snap`: the
        snapshot of bin_paths, if the caller has it."""
        if self.path is None and not self.sequence.cuts:
            return False
        return (self.snapshot(bin_paths) if snap is None else snap) != self._saved

    def mark_saved(self, bin_paths: list) -> None:
        self._saved = self.snapshot(bin_paths)

    def project(self, bin_items: list) -> tuple[proj.Project | None, str | None]:
        """The project of the bin and the sequence, or why it cannot be saved: a cut of a
        clip made in the editor, with no file."""
        paths: list[str] = []
        index: dict[int, int] = {}
        for i, item in enumerate(bin_items):
            if item.path and not item.derived:
                index[i] = len(paths)
                paths.append(os.path.abspath(item.path))
        cuts = []
        for k, c in enumerate(self.sequence.cuts):
            if c.clip not in index:
                name = bin_items[c.clip].name if 0 <= c.clip < len(bin_items) else "a missing clip"
                return None, f"cut {k + 1} is of {name}, which has no file: export it (File > Export clip) and use that"
            cuts.append(replace(c, clip=index[c.clip]))
        seq = Sequence(tuple(cuts), self.sequence.transitions)
        return proj.Project(paths, seq, self.database_folder, dict(self.settings), self.model_path), None

    def autosave_path(self) -> str | None:
        if self.path is not None:
            return proj.autosave_path(self.path)
        if self.data_dir is None:
            return None
        return os.path.join(self.data_dir, "untitled.seamproj.autosave")

    def autosave(self, bin_items: list, bin_paths: list, force: bool = False) -> bool:
        """Write the autosave sidecar (atomically; the project file itself is never touched)
        when there are unsaved changes it does not hold yet: SETTLE_S after the last change,
        or AUTOSAVE_S after the last autosave while changes go on, or now with `force`.
        Called once a frame."""
        now = time.monotonic()
        snap = self.snapshot(bin_paths)
        if snap != self._seen:
            self._seen, self._changed_at = snap, now
        if not self.dirty(bin_paths, snap) or (snap == self._autosaved and not force):
            return False
        settled = now - self._changed_at >= SETTLE_S and not self.dragging
        if not (force or settled or now - self._last_autosave >= AUTOSAVE_S):
            return False
        self._last_autosave = now
        before, self._autosaved = self._autosaved, snap  # dealt with: not tried again every frame
        target = self.autosave_path()
        project, problem = self.project(bin_items)
        if target is None or project is None:
            return False
        try:
            os.makedirs(os.path.dirname(target), exist_ok=True)
            proj.save(project, target)
        except OSError as e:
            self.message = f"autosave failed: {e.strerror or e}"
            self._autosaved = before  # tried again on the minute's timer
            return False
        return True

    def drop_autosave(self) -> None:
        target = self.autosave_path()
        if target and os.path.exists(target):
            try:
                os.unlink(target)
            except OSError:
                pass

    def newer_autosave(self) -> str | None:
        """The sidecar to offer back: there, and newer than the project file (or untitled)."""
        target = self.autosave_path()
        if not target or not os.path.exists(target):
            return None
        if self.path is not None and os.path.exists(self.path):
            if os.path.getmtime(target) <= os.path.getmtime(self.path):
                return None
        return target


def clips_of(bin_items: list) -> list:
    """The bin as the renderer sees it: each item's clip, None where it has none."""
    return [i.motion if i.ok and isinstance(i.motion, Clip) else None for i in bin_items]
