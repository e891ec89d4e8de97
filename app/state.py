"""AppState: everything the editor knows, as plain data (no GL, no imgui).

Panels read it and change it through its methods; the frame loop's phases advance it.
Every default sits here.
"""

from __future__ import annotations

import math
import os
import weakref
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from core import fk, quat
from core.clip import Clip, Markers
from core.io import FormatError, load
from core.motion_root import body_joints

from . import follow
from .compression import CompressionPreview, PreviewResult
from .edit import Edit, clips_of
from .follow import Follow
from .footslide_view import FootSlideView
from .jobs import Jobs
from .match_view import MatchView, preview_pose
from .placement import placement
from .render.camera import Camera
from .rigs import Held, Rig, database_families, rig_of

if TYPE_CHECKING:
    from core.sequence import Cut

ACTOR_COLORS = {"A": (1.00, 0.52, 0.12), "B": (0.15, 0.70, 1.00)}
SPEED_RANGE = (0.1, 4.0)
MAX_MESSAGES = 30  # the status bar's history
SIZE_RANGE = (0.25, 3.0)
FLOOR_RANGE = (2.0, 40.0)


@dataclass
class BinItem:
    """One entry of the clip bin: a motion, or the error that stopped it from loading."""

    name: str
    path: str | None = None
    motion: Clip | Markers | None = None
    error: str | None = None
    derived: bool = False  # made in the editor (a decoded preview), not read from a file
    preview: PreviewResult | None = None  # a compression result
    _rig: tuple | None = field(default=None, repr=False, compare=False)  # (the motion, its Rig)

    @property
    def ok(self) -> bool:
        return self.motion is not None

    @property
    def rig(self) -> Rig | None:
        """The motion's rig family and body-part map (app.rigs), found once per motion: the
        file readers find it off the UI thread; a motion set later, on first asking."""
        m = self.motion
        if self._rig is None or self._rig[0] is not m:
            self._rig = (m, rig_of(m))
        return self._rig[1]

    @property
    def can_export(self) -> bool:
        """A clip with a skeleton (a decoded or IK-repaired one too) can be written as BVH."""
        return isinstance(self.motion, Clip)

    def summary(self) -> dict:
        m = self.motion
        if m is None:
            return {}
        return {
            "format": m.format.upper(),
            "joints": m.n_joints,
            "points": "markers" if isinstance(m, Markers) else "joints",
            "frames": m.n_frames,
            "fps": m.display_fps,
            "duration": m.duration,
            "unit": m.unit,
            "notes": list(m.notes),
        }


@dataclass
class Actor:
    """A dancer in the viewport: a bin item placed on the ground.

    World space is metres, Y up. A clip's file-unit positions map to world by removing
    its start position on the ground and its floor height, scaling to metres (and by the
    actor-size dial), then adding the actor's own ground offset (moved with I J K L)."""

    label: str
    color: tuple[float, float, float]
    item: BinItem | None = None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # file units
    anchor: np.ndarray | None = None  # (F, 2) per-frame ground shift, file units (B compared: anchored)
    _cached: tuple | None = None

    @property
    def motion(self):
        return self.item.motion if self.item is not None else None

    def frame_at(self, t: float) -> int:
        m = self.motion
        if m is None:
            return 0
        return int(min(m.n_frames - 1, max(0, math.floor(t * m.fps + 1e-6))))

    def last_time(self) -> float:
        m = self.motion
        return (m.n_frames - 1) / m.fps if m is not None else 0.0

    def local_positions(self, f: int) -> np.ndarray:
        """(J, 3) positions of frame f in file units (FK of that frame only)."""
        m = self.motion
        if self._cached is not None and self._cached[0] == (id(m), f):
            return self._cached[1]
        pos = m.positions[f] if isinstance(m, Markers) else fk.frame(m, f)
        self._cached = ((id(m), f), pos)
        return pos

    def world_positions(self, f: int, size: float) -> np.ndarray:
        pos = self.local_positions(f)
        if self.anchor is not None and 0 <= f < len(self.anchor):
            pos = pos.copy()
            pos[..., 0] += self.anchor[f, 0]
            pos[..., 2] += self.anchor[f, 1]
        return self.to_world(pos, size)

    def to_world(self, pos: np.ndarray, size: float) -> np.ndarray:
        """File-unit positions (..., 3) of this actor's clip to world metres."""
        p = (pos - self.origin) * (self.motion.meters_per_unit * size)
        p[..., 0] += self.offset[0]
        p[..., 2] += self.offset[1]
        return p


def cut_anchors(a, b) -> np.ndarray | None:
    """Per frame of b (a Rendered: the sequence joined directly), the ground shift (file
    units, (F, 2)) that puts its body where a's (the sequence as rendered) is at the first
    frame of each cut, eased across the transitions between: compared side by side, the two
    dancers start every cut together instead of drifting apart as their transitions
    differ. None where the two do not have the same cuts."""
    if a is None or b is None or a.clip is None or b.clip is None or len(a.cuts) != len(b.cuts) or not b.cuts:
        return None
    body = body_joints(b.clip.skeleton)[0]
    fa = [c.start for c in a.cuts]
    fb = [c.start for c in b.cuts]
    pa = np.array([fk.frame(a.clip, f)[body][[0, 2]] for f in fa])
    pb = np.array([fk.frame(b.clip, f)[body][[0, 2]] for f in fb])
    off = pa - pb  # (K, 2), at each cut's first frame
    out = np.empty((b.clip.n_frames, 2))
    starts = np.array(fb)
    ends = np.array([c.start + c.frames for c in b.cuts])  # one past each cut's last frame
    for k in range(len(b.cuts)):
        lo = 0 if k == 0 else ends[k - 1]
        out[lo : starts[k]] = off[k - 1] if k else off[0]
        if k:  # the transition before cut k: eased from the last cut's shift to this one's
            n = starts[k] - lo
            if n > 0:
                u = (np.arange(n) + 1) / (n + 1)
                u = u * u * (3 - 2 * u)
                out[lo : starts[k]] = off[k - 1] + u[:, None] * (off[k] - off[k - 1])
        out[starts[k] : ends[k]] = off[k]
    out[ends[-1] :] = off[-1]
    return out


def read_file(path) -> BinItem:
    """A bin entry for a file: its motion, or the error that stopped it from loading."""
    path = os.fspath(path)
    name = os.path.basename(path)
    try:
        motion = load(path)
        # its rig is found here, in the job that reads the file, not in a frame of the bin
        return BinItem(name, path, motion=motion, _rig=(motion, rig_of(motion)))
    except FormatError as e:
        return BinItem(name, path, error=str(e))
    except OSError as e:
        return BinItem(name, path, error=f"{path}: cannot open: {e.strerror or e}")
    except Exception as e:  # the editor must survive anything a file does to a reader
        return BinItem(name, path, error=f"{path}: {type(e).__name__}: {e}")


def read_files(paths, step=None) -> list[BinItem]:
    """read_file of each path; `step(done, total, name)` after each (a job's progress)."""
    paths = [os.fspath(p) for p in paths]
    out = []
    for k, p in enumerate(paths):
        if step is not None:
            step(k, len(paths), os.path.basename(p))
        out.append(read_file(p))
    return out


def body_of(motion) -> slice | list[int]:
    """The joints of a motion that are its body: not a static reference joint above the
    hips (core.motion_root), which the camera and the placement leave out."""
    if motion is None or isinstance(motion, Markers):
        return slice(None)
    return body_joints(motion.skeleton)


@dataclass
class TimelineView:
    """What part of the timeline is shown: seconds from `start`, `span` seconds wide
    (None: all of it)."""

    start: float = 0.0
    span: float | None = None
    drag: tuple | None = None  # a handle being dragged: (mouse x, sequence, frames) at its start
    moving: int | None = None  # a cut block being dragged to another place in the sequence


@dataclass
class Message:
    """A line of the status bar's history; an error stays marked until it is read."""

    text: str
    level: str = "info"  # or "error"
    read: bool = False


@dataclass
class Pick:
    """A joint under inspection: its actor, its index, and the clip it was picked on (the
    pick lets go when the actor shows another clip)."""

    label: str
    joint: int
    motion: object


def joint_names(motion) -> list[str]:
    return list(motion.names) if isinstance(motion, Markers) else list(motion.skeleton.names)


@dataclass
class Playback:
    time: float = 0.0
    playing: bool = False
    speed: float = 1.0
    loop: bool = True


@dataclass
class ViewSettings:
    mode: str = "stick"  # or "points" (joint numbers shown)
    actor_size: float = 1.0
    floor_size: float = 10.0
    show_floor: bool = True
    camera: Camera = field(default_factory=Camera)
    follow: Follow = field(default_factory=Follow)
    aspect: float = 16 / 9  # of the viewport, as last drawn
    idling: bool = True  # (View > Developer) redraw only on input while nothing plays
    help_open: bool = False  # the keyboard shortcuts over the window (F1)
    trail: bool = True  # the inspected joint's path, a second either side of now
    trail_seconds: float = 1.0


class AppState:
    def __init__(self, config_dir: str | None = None):
        self.bin: list[BinItem] = []
        self.actors = {k: Actor(k, c) for k, c in ACTOR_COLORS.items()}
        self.actors["A"].offset[:] = (-0.75, 0.0)
        self.actors["B"].offset[:] = (0.75, 0.0)
        self.selected = {"A": True, "B": False}
        self.bin_selection: int | None = None
        self.playback = Playback()
        self.view = ViewSettings()
        self.messages: list[Message] = []
        self.pending_files: list[str] = []
        self.frame_camera_pending = True
        self.perf = {"python": 0.0, "gl": 0.0}
        self.compression = CompressionPreview()
        self.preview_restore: dict | None = None  # what a preview took over on A and B
        self.footslide = FootSlideView()
        self.match = MatchView()
        self.jobs = Jobs()
        self.edit = Edit(config_dir, analyse=lambda clip: self.footslide.analysis(clip))
        self.focus_panel: str | None = None  # a panel to bring to the front
        self.locate_request: BinItem | None = None  # a missing clip to ask the file of
        self.timeline = TimelineView()
        # the rendered sequence (played on A) and its directly joined twin (on B): not bin clips
        self.sequence_item = BinItem("Sequence", None, derived=True)
        self.direct_item = BinItem("Sequence, joined directly", None, derived=True)
        self.sequence_on_actors = True  # A (and B, comparing) show the sequence once it has cuts
        self._sequence_start: Cut | None = None  # the first cut A was placed for
        self.picked: Pick | None = None
        self._path: tuple | None = None  # (clip, joint, its path): the trail's cache
        self._families: tuple | None = None  # (the database, its frames per rig family)

    def database_families(self) -> list[Held]:
        """What the motion database holds of each rig family, most frames first; found once
        per database (app.rigs)."""
        db = self.edit.database
        if db is None:
            return []
        if self._families is None or self._families[0] is not db:
            self._families = (db, database_families(db))
        return self._families[1]

    # --- the status bar ------------------------------------------------------------------

    @property
    def status(self) -> str:
        """The latest message (setting it adds one to the history)."""
        return self.messages[-1].text if self.messages else "Ready"

    @status.setter
    def status(self, text: str) -> None:
        self.tell(text)

    def tell(self, text: str, level: str = "info") -> None:
        if self.messages and self.messages[-1].text == text and self.messages[-1].level == level:
            return
        self.messages.append(Message(text, level, read=level != "error"))
        del self.messages[:-MAX_MESSAGES]

    def unread_errors(self) -> list[Message]:
        return [m for m in self.messages if not m.read]

    def mark_read(self) -> None:
        for m in self.messages:
            m.read = True

    # --- the bin -------------------------------------------------------------------------

    def open_files(self, paths) -> list[BinItem]:
        """Load files into the bin now; a file that fails becomes an entry with its error."""
        return self.add_items(read_files(paths))

    def add_items(self, items: list[BinItem]) -> list[BinItem]:
        for item in items:
            self.bin.append(item)
            if item.ok:
                self.status = f"Opened {item.name}"
            else:
                self.tell(f"Could not open {item.name}: {item.error}", "error")
        return items

    def retry(self, item: BinItem) -> bool:
        """Read a failed entry's file again, in place (it may have been fixed or put back)."""
        if item.ok or item.path is None:
            return item.ok
        again = read_file(item.path)
        item.motion, item.error = again.motion, again.error
        if item.ok:
            self.status = f"Opened {item.name}"
            self.render_sequence()  # a cut of it that was missing is there now
        else:
            self.tell(f"Could not open {item.name}: {item.error}", "error")
        return item.ok

    def relink(self, item: BinItem, path: str) -> bool:
        """A clip that is not there pointed at where it is now: read from `path`, in place,
        so that its cuts find it; the project keeps the new path when saved."""
        again = read_file(path)
        if not again.ok:
            self.tell(f"Could not use {path} for {item.name}: {again.error}", "error")
            return False
        item.path, item.motion, item.error = again.path, again.motion, None
        self.status = f"{item.name} is read from {path} now: save the project to keep it"
        self.render_sequence()
        return True

    def add_motion(self, motion, name: str | None = None) -> BinItem:
        item = BinItem(name or motion.name, motion.source, motion=motion)
        self.bin.append(item)
        return item

    def assign(self, item: BinItem, label: str) -> None:
        if label == "A" and item is not self.sequence_item:
            self.sequence_on_actors = False  # A shows this clip until the sequence is asked back
        if not item.ok:
            self.tell(f"{item.name} did not load: it cannot be shown", "error")
            return
        actor = self.actors[label]
        actor.item = item
        actor.origin = placement(item.motion)
        actor.anchor = None  # a clip of its own plays where it goes
        actor._cached = None
        self.frame_camera_pending = True
        self.status = f"{item.name} on {label}"

    def remove(self, item: BinItem) -> None:
        """Out of the bin and off the actors; a preview's IK version goes with it, and B gets
        back what it showed before the preview. A clip the sequence cuts stays (the cuts
        name it): delete those cuts first."""
        gone = [item]
        if item.preview is not None:
            fixed = self.footslide.repaired(item.preview.decoded)
            gone += [i for i in self.bin if fixed is not None and i.motion is fixed]
        indices = sorted((k for k, i in enumerate(self.bin) if any(i is g for g in gone)), reverse=True)
        if not indices:
            return
        used = [k + 1 for k, c in enumerate(self.edit.sequence.cuts) if c.clip in indices]
        if used:
            self.status = f"{item.name} is in the sequence (cut {', '.join(map(str, used))}): delete those cuts first"
            return
        if item.preview is not None and any(self.result_for(self.actors[k]) is item.preview for k in self.actors):
            self.hide_preview()
        for actor in self.actors.values():
            if actor.item in gone:
                actor.item = None
                actor._cached = None
        self.bin = [i for i in self.bin if all(i is not g for g in gone)]
        for index in indices:  # clip numbers after a removed one move down
            self.edit.renumber(index)
        for g in gone:
            self.edit.marks.pop(id(g), None)
        if self.compression.current in gone:
            self.compression.current = None
        self.bin_selection = None
        self.status = f"Removed {item.name}"

    # --- the sequence --------------------------------------------------------------------

    def bin_paths(self) -> list:
        return [i.path if i.path and not i.derived else None for i in self.bin]

    def focus(self, panel: str) -> None:
        """Bring a panel to the front (the editor does it before the next frame)."""
        self.focus_panel = panel

    def edit_sequence(self, sequence, label: str) -> None:
        """An edit of the sequence: one undo step, and the sequence rendered anew."""
        self.edit.apply(sequence, label)
        self.render_sequence()

    def render_sequence(self) -> None:
        self.edit.request_render(clips_of(self.bin))

    def selected_item(self) -> BinItem | None:
        """The bin's selected entry, or else what actor A shows if it is a bin clip."""
        if self.bin_selection is not None and self.bin_selection < len(self.bin):
            return self.bin[self.bin_selection]
        a = self.actors["A"].item
        return a if any(a is i for i in self.bin) else None

    def add_cut(self, item: BinItem, at: int | None = None) -> bool:
        """A cut of a bin clip into the sequence at position `at` (default: the end): the
        frames its I and O marks say, or all of it."""
        from core.sequence import Cut

        index = self.index_of(item)
        if index is None or not item.ok:
            self.status = f"{item.name} did not load: it cannot be cut"
            return False
        if not isinstance(item.motion, Clip):
            self.status = f"{item.name} has markers, not a skeleton: it cannot be cut into a sequence"
            return False
        n = item.motion.n_frames
        mark_in, mark_out = self.edit.marks.get(id(item), [None, None])
        a = 0 if mark_in is None else int(mark_in)
        b = n - 1 if mark_out is None else int(mark_out)
        if b < a:
            a, b = b, a
        seq = self.edit.sequence
        at = len(seq.cuts) if at is None else at
        first = self._first_cut_item(seq, at)
        self.edit_sequence(seq.insert(at, Cut(index, a, b)), f"add {item.name}")
        self.edit.selection = ("cut", min(at, len(self.edit.sequence.cuts) - 1))
        self.sequence_on_actors = True
        self.status = f"Cut {at + 1}: {item.name} frames {a}-{b}"
        from core.sequence import same_skeleton

        if first is not None and isinstance(first.motion, Clip) and not same_skeleton(first.motion, item.motion):
            theirs, mine = first.rig, item.rig
            self.status += (
                f", retargeted from its rig ({mine.family if mine else 'other'}) onto "
                f"{first.name}'s ({theirs.family if theirs else 'other'}): Ctrl+Z undoes"
            )
        return True

    def _first_cut_item(self, seq, at: int) -> BinItem | None:
        """The bin clip whose rig the sequence has when a cut goes in at `at`: the first
        cut's; None when the new cut goes first (its own rig is the sequence's then)."""
        if not seq.cuts or at == 0:
            return None
        k = seq.cuts[0].clip
        item = self.bin[k] if 0 <= k < len(self.bin) else None
        return item if item is not None and isinstance(item.motion, Clip) else None

    def mark(self, which: int) -> None:
        """I (which 0) or O (1): the bin-selected clip's in or out point at the frame its
        actor shows."""
        item = (
            self.bin[self.bin_selection]
            if self.bin_selection is not None and self.bin_selection < len(self.bin)
            else None
        )
        actor = next((a for a in self.actors.values() if item is not None and a.item is item), None)
        if item is None or actor is None:
            self.status = "Select a clip in the bin and show it on A or B to mark its in and out points (I, O)"
            return
        f = actor.frame_at(self.playback.time)
        marks = self.edit.marks.setdefault(id(item), [None, None])
        marks[which] = f
        self.status = f"{item.name}: {'in' if which == 0 else 'out'} at frame {f}"

    def index_of(self, item: BinItem) -> int | None:
        return next((k for k, i in enumerate(self.bin) if i is item), None)

    def _show_sequence(self) -> None:
        """A new render: A plays the sequence (and B its direct twin, when comparing)."""
        r = self.edit.result
        if r is None or r.rendered is None or r.rendered.clip is None or not self.sequence_on_actors:
            return
        a = self.actors["A"]
        first_cut = r.sequence.cuts[r.rendered.cuts[0].cut] if r.rendered.cuts else None
        same_start = self._sequence_start == first_cut and a.item is self.sequence_item
        self.sequence_item.motion = r.rendered.clip
        if same_start:  # the same first cut: the dancer stays where it stands
            a._cached = None
        else:  # placed anew on the ground where A stands
            self._sequence_start = first_cut
            self.assign(self.sequence_item, "A")
        b = self.actors["B"]
        if not r.complete:  # B keeps the twin it has until the new one comes
            return
        # a compression preview on B stays; a clip there gives way while comparing (the bin's
        # B button turns comparing off)
        b_free = self.result_for(b) is None
        if r.direct is not None and r.direct.clip is not None and self.edit.worker.compare and b_free:
            self.direct_item.motion = r.direct.clip
            if b.item is not self.direct_item:
                b.item = self.direct_item
            b.origin = a.origin.copy()
            b.anchor = cut_anchors(r.rendered, r.direct)
            b._cached = None
        elif b.item is self.direct_item:
            b.item, b._cached, b.anchor = None, None, None

    # --- compression previews ------------------------------------------------------------

    def poll_jobs(self) -> None:
        """Finished work handed back: jobs, the sequence's latest render (A plays it), and a
        finished compression, which becomes a bin item of its own, shown on B if wanted."""
        self.jobs.poll()
        if self.edit.poll() is not None:
            self._show_sequence()
        cp = self.compression
        r, failed = cp.take()
        if failed:
            self.tell(failed, "error")
        if r is not None:
            self._add_result(r)
        self._sync_ik()

    def _add_result(self, r) -> None:
        cp = self.compression
        names = {i.name for i in self.bin}
        name, k = r.decoded.name, 2
        while name in names:  # the same settings twice: both results stay, told apart
            name, k = f"{r.decoded.name} #{k}", k + 1
        r.decoded.name = name
        item = BinItem(name, None, motion=r.decoded, derived=True, preview=r)
        self.bin.append(item)
        cp.current = item
        self.status = (
            f"{name}: {r.size.ratio:.2f}:1, {r.size.bits_per_joint_sample:.2f} bits per "
            f"joint-sample, max error {r.error.max:.4f} cm"
        )
        if cp.auto_show:
            self.show_preview(item)

    def previews(self) -> list[BinItem]:
        """The compression results in the bin, oldest first."""
        return [i for i in self.bin if i.preview is not None]

    def result_for(self, actor: Actor) -> PreviewResult | None:
        """The compression result `actor` shows (decoded, or its IK version), if any."""
        m = actor.motion
        if m is None:
            return None
        for i in self.bin:
            r = i.preview
            if r is not None and (m is r.decoded or m is self.footslide.repaired(r.decoded)):
                return r
        return None

    def show_preview(self, item: BinItem) -> None:
        """Put a result on B over (or beside) its original on A; what A and B showed, and
        where, comes back with hide_preview."""
        r = item.preview
        assert r is not None, "a preview is a compression result's bin item"
        a, b = self.actors["A"], self.actors["B"]
        if self.preview_restore is None:
            self.preview_restore = {"B": (b.item, b.origin.copy(), b.offset.copy()), "A": None}
        if a.motion is not r.source:
            source = next((i for i in self.bin if i.motion is r.source), None)
            if source is not None:
                if self.preview_restore["A"] is None:
                    self.preview_restore["A"] = (a.item, a.origin.copy(), a.offset.copy(), source)
                self.assign(source, "A")
        self.assign(item, "B")
        b.origin = a.origin.copy()
        if self.compression.overlay:
            b.offset = a.offset.copy()
        self.compression.current = item
        self.compression.auto_show = True
        before = self.preview_restore["B"][0]
        self.status = f"B shows {item.name}" + (
            f" (for now: {before.name} comes back on B when you hide it)" if before is not None else ""
        )

    def hide_preview(self) -> None:
        """B (and A, if the preview changed it) back to the clip and place it had before."""
        restore, self.preview_restore = self.preview_restore, None
        self.compression.auto_show = False
        if restore is None:
            return
        a, b = self.actors["A"], self.actors["B"]
        back = []
        if self.result_for(b) is not None:
            back.append((b, restore["B"]))
        if restore["A"] is not None and a.item is restore["A"][3]:
            back.append((a, restore["A"][:3]))
        for actor, (item, origin, offset) in back:
            actor.item = item if item is not None and any(i is item for i in self.bin) else None
            actor.origin, actor.offset, actor._cached = origin, offset, None
        b_item = self.actors["B"].item
        self.status = f"Preview hidden: B shows {b_item.name} again" if b_item else "Preview hidden"

    def _sync_ik(self) -> None:
        """Actor B shows the decoded preview, or its IK-corrected version when asked for."""
        fs = self.footslide
        b = self.actors["B"]
        r = self.result_for(b)
        if r is None:
            return
        want = fs.repaired(r.decoded) if fs.ik_on_b else r.decoded
        if want is None:  # IK asked for and not made yet (r.decoded is never None)
            fs.start_repair(r.decoded, r.plants)
            return
        if b.motion is not want:
            item = next((i for i in self.bin if i.motion is want), None)
            if item is None:
                item = BinItem(want.name, None, motion=want, derived=True)
                self.bin.append(item)
            origin, offset = b.origin.copy(), b.offset.copy()
            b.item, b._cached = item, None
            b.origin, b.offset = origin, offset
            self.status = f"B: {want.name}"

    def slide_reference(self, actor) -> Clip | None:
        """The clip whose contacts measure `actor`'s slide: the original, for a decoded preview."""
        r = self.result_for(actor)
        if r is not None:
            return r.source
        return actor.motion if isinstance(actor.motion, Clip) else None

    def slide_analysis(self, actor):
        ref = self.slide_reference(actor)
        if ref is None:
            return None
        if actor.item in (self.sequence_item, self.direct_item):
            # analysed by the render worker; never on the UI thread while a drag re-renders
            return self.footslide.cached(actor.motion)
        return self.footslide.analysis(actor.motion, ref)

    def shown_result(self, actor: Actor) -> PreviewResult | None:
        """The result whose decoded clip (not its IK version) `actor` shows, if any."""
        r = self.result_for(actor)
        return r if r is not None and actor.motion is r.decoded else None

    def preview_errors(self, actor) -> np.ndarray | None:
        """Per-joint errors (cm) to colour `actor` by, if it shows a decoded preview."""
        r = self.shown_result(actor)
        return None if r is None else r.joint_errors(actor.frame_at(self.playback.time))

    # --- playback ------------------------------------------------------------------------

    def active_actors(self) -> list[Actor]:
        return [a for a in self.actors.values() if a.motion is not None]

    @property
    def end_time(self) -> float:
        return max((a.last_time() for a in self.active_actors()), default=0.0)

    def reference_actor(self) -> Actor | None:
        """The actor whose frames the timeline steps through: a selected one if any."""
        act = self.active_actors()
        for a in act:
            if self.selected.get(a.label):
                return a
        return act[0] if act else None

    def advance(self, dt: float) -> None:
        pb = self.playback
        if not pb.playing:
            return
        end = self.end_time
        pb.time += dt * pb.speed
        if pb.time > end:
            if pb.loop and end > 0:
                pb.time = math.fmod(pb.time, end) if pb.time < 2 * end else 0.0
            else:
                pb.time = end
                pb.playing = False

    def set_frame(self, frame: int, actor: Actor | None = None) -> None:
        actor = actor or self.reference_actor()
        if actor is None:
            self.playback.time = 0.0
            return
        n = actor.motion.n_frames
        self.playback.time = min(max(frame, 0), n - 1) / actor.motion.fps

    def go_to_sequence_frame(self, frame: int) -> None:
        """The playhead to frame `frame` of the rendered sequence, paused (on A's frames when
        A plays the sequence)."""
        self.playback.playing = False
        a = self.actors["A"]
        r = self.edit.rendered
        if a.item is self.sequence_item and a.motion is not None:
            self.set_frame(frame, a)
        elif r is not None and r.clip is not None:
            self.playback.time = max(frame, 0) / r.clip.fps

    def go_to_start(self) -> None:
        self.playback.time = 0.0

    def go_to_end(self) -> None:
        self.playback.playing = False
        self.playback.time = self.end_time

    def step(self, frames: int) -> None:
        ref = self.reference_actor()
        if ref is not None:
            self.playback.playing = False
            self.set_frame(ref.frame_at(self.playback.time) + frames, ref)

    # --- actors and camera ---------------------------------------------------------------

    def move_selected(self, dx: float, dz: float) -> None:
        """Move the selected actors on the ground by (dx, dz) metres in world axes."""
        for label, on in self.selected.items():
            if on:
                self.actors[label].offset += (dx, dz)

    def followed_actors(self) -> list[Actor]:
        """The actors the camera frames: the selected ones with a clip, else every one."""
        act = self.active_actors()
        return [a for a in act if self.selected.get(a.label)] or act

    def pose_points(self, actors: list[Actor] | None = None) -> np.ndarray:
        """(N, 3) world positions of the actors' current poses (the followed ones by default)."""
        actors = self.followed_actors() if actors is None else actors
        pts = [
            a.world_positions(a.frame_at(self.playback.time), self.view.actor_size)[body_of(a.motion)] for a in actors
        ]
        return np.concatenate(pts) if pts else np.zeros((0, 3))

    def match_poses(self, frame: int) -> dict[str, tuple[Clip, np.ndarray]]:
        """While the mouse is over a cell of the Match view (in imgui frame `frame` or the
        one before): the poses A and B show instead, by actor, (clip, world positions), each
        where its actor stands now."""
        cell = self.match.hovered(frame)
        shown = self.match.shown
        if cell is None or shown is None:
            return {}
        out = {}
        for actor, clip, f in ((self.actors["A"], shown.a, cell[0]), (self.actors["B"], shown.b, cell[1])):
            if actor.motion is not None:
                now = actor.world_positions(actor.frame_at(self.playback.time), self.view.actor_size)
                hips = now[body_of(actor.motion)][0]
                at = np.array([hips[0], hips[2]])
            else:
                at = actor.offset
            f = min(max(f, 0), clip.n_frames - 1)
            out[actor.label] = (clip, preview_pose(clip, f, at, clip.meters_per_unit * self.view.actor_size))
        return out

    def frame_camera(self, aspect: float | None = None) -> None:
        """F: frame the followed actors' current pose now, and follow them again."""
        follow.frame(self.view.follow, self.view.camera, self.pose_points(), aspect or self.view.aspect)
        self.frame_camera_pending = False

    # --- joint inspection ----------------------------------------------------------------

    def pick(self, label: str | None, joint: int | None = None) -> None:
        """Inspect `joint` of actor `label`; None lets go."""
        a = self.actors.get(label) if label else None
        if label is None or a is None or a.motion is None or joint is None:
            self.picked = None
            return
        self.picked = Pick(label, int(joint), a.motion)
        self.status = f"Inspecting {joint_names(a.motion)[joint]} ({joint}) of {label}"

    def current_pick(self) -> Pick | None:
        p = self.picked
        if p is not None and self.actors[p.label].motion is not p.motion:
            self.picked = p = None
        return p

    def joint_info(self) -> dict | None:
        """What the Inspector shows of the inspected joint at the current frame."""
        p = self.current_pick()
        if p is None:
            return None
        a = self.actors[p.label]
        m, j = a.motion, p.joint
        f = a.frame_at(self.playback.time)
        names = joint_names(m)
        info = {
            "label": p.label,
            "joint": j,
            "name": names[j],
            "frame": f,
            "world_m": a.world_positions(f, self.view.actor_size)[j].copy(),
            "file": a.local_positions(f)[j].copy(),
            "unit": m.unit,
            "parent": None,
            "rotation": None,
            "order": None,
            "quaternion": None,
            "end_site": False,
        }
        if isinstance(m, Clip):
            sk = m.skeleton
            par = int(sk.parents[j])
            info["parent"] = f"{sk.names[par]} ({par})" if par >= 0 else "none (a root)"
            info["end_site"] = j in set(sk.end_sites.tolist())
            order = sk.rotation_order(j)
            q = m.rotations[f, j]
            info["quaternion"] = q.copy()
            if order is not None:
                info["order"] = order
                info["rotation"] = quat.to_euler(q, order, degrees=True)
        return info

    def joint_trail(self) -> tuple[np.ndarray, int] | None:
        """World positions (n, 3) of the inspected joint from a trail's length before now to
        as long after, and the index of now in them."""
        p = self.current_pick()
        if p is None:
            return None
        a = self.actors[p.label]
        m = a.motion
        if self._path is None or self._path[0]() is not m or self._path[1] != p.joint:
            path = m.positions[:, p.joint] if isinstance(m, Markers) else fk.joint_path(m, p.joint)
            self._path = (weakref.ref(m), p.joint, path)  # weakly: a removed clip goes
        f = a.frame_at(self.playback.time)
        w = max(1, int(round(self.view.trail_seconds * m.fps)))
        lo, hi = max(0, f - w), min(m.n_frames, f + w + 1)
        return a.to_world(self._path[2][lo:hi].copy(), self.view.actor_size), f - lo
