"""AppState: everything the editor knows, as plain data (no GL, no imgui).

Panels read it and change it through its methods; the frame loop's phases advance it.
Every default sits here.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from core import fk
from core.clip import Clip, Markers
from core.io import FormatError, load

from .compression import CompressionPreview
from .edit import Edit, clips_of
from .footslide_view import FootSlideView
from .jobs import Jobs
from .render.camera import Camera

ACTOR_COLORS = {"A": (1.00, 0.52, 0.12), "B": (0.15, 0.70, 1.00)}
SPEED_RANGE = (0.1, 4.0)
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

    @property
    def ok(self) -> bool:
        return self.motion is not None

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
    color: tuple
    item: BinItem | None = None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))  # file units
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
        return self.to_world(self.local_positions(f), size)

    def to_world(self, pos: np.ndarray, size: float) -> np.ndarray:
        """File-unit positions (..., 3) of this actor's clip to world metres."""
        p = (pos - self.origin) * (self.motion.meters_per_unit * size)
        p[..., 0] += self.offset[0]
        p[..., 2] += self.offset[1]
        return p


def read_file(path) -> BinItem:
    """A bin entry for a file: its motion, or the error that stopped it from loading."""
    path = os.fspath(path)
    name = os.path.basename(path)
    try:
        return BinItem(name, path, motion=load(path))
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


def placement(motion) -> np.ndarray:
    """File-unit origin of a motion: its start on the ground (x, z of the first frame's
    root or centroid) and its floor height (the lowest point over the clip, sampled)."""
    n = motion.n_frames
    idx = np.unique(np.linspace(0, n - 1, min(n, 120)).astype(int))
    if isinstance(motion, Markers):
        pos = motion.positions[idx]
    else:
        pos = fk.forward(motion.skeleton, motion.rotations[idx], motion.translations[idx])[1]
    with np.errstate(all="ignore"):
        start = np.nanmean(pos[0], axis=0)
        floor = np.nanpercentile(np.nanmin(pos[..., 1], axis=1), 2)
    origin = np.array([start[0], floor, start[2]])
    return np.nan_to_num(origin)


@dataclass
class TimelineView:
    """What part of the timeline is shown: seconds from `start`, `span` seconds wide
    (None: all of it)."""

    start: float = 0.0
    span: float | None = None
    drag: tuple | None = None  # a handle being dragged: (mouse x, sequence, frames) at its start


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
    camera: Camera = field(default_factory=Camera)
    aspect: float = 16 / 9  # of the viewport, as last drawn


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
        self.status = "Ready"
        self.pending_files: list[str] = []
        self.frame_camera_pending = True
        self.perf = {"python": 0.0, "gl": 0.0}
        self.compression = CompressionPreview()
        self._shown_result = None
        self.footslide = FootSlideView()
        self.jobs = Jobs()
        self.edit = Edit(config_dir, analyse=lambda clip: self.footslide.analysis(clip))
        self.timeline = TimelineView()
        # the rendered sequence (played on A) and its directly joined twin (on B): not bin clips
        self.sequence_item = BinItem("Sequence", None, derived=True)
        self.direct_item = BinItem("Sequence, joined directly", None, derived=True)
        self.sequence_on_actors = True  # A (and B, comparing) show the sequence once it has cuts
        self._sequence_start = None  # the first cut A was placed for

    # --- the bin -------------------------------------------------------------------------

    def open_files(self, paths) -> list[BinItem]:
        """Load files into the bin now; a file that fails becomes an entry with its error."""
        return self.add_items(read_files(paths))

    def add_items(self, items: list[BinItem]) -> list[BinItem]:
        for item in items:
            self.bin.append(item)
            self.status = f"Opened {item.name}" if item.ok else f"Could not open {item.name}: {item.error}"
        return items

    def add_motion(self, motion, name: str | None = None) -> BinItem:
        item = BinItem(name or motion.name, motion.source, motion=motion)
        self.bin.append(item)
        return item

    def assign(self, item: BinItem, label: str) -> None:
        if label == "A" and item is not self.sequence_item:
            self.sequence_on_actors = False  # A shows this clip until the sequence is asked back
        if not item.ok:
            self.status = f"{item.name} did not load: it cannot be shown"
            return
        actor = self.actors[label]
        actor.item = item
        actor.origin = placement(item.motion)
        actor._cached = None
        self.frame_camera_pending = True
        self.status = f"{item.name} on {label}"

    def remove(self, item: BinItem) -> None:
        index = next((k for k, i in enumerate(self.bin) if i is item), None)
        if index is None:
            return
        used = [k + 1 for k, c in enumerate(self.edit.sequence.cuts) if c.clip == index]
        if used:
            self.status = f"{item.name} is in the sequence (cut {', '.join(map(str, used))}): delete those cuts first"
            return
        for actor in self.actors.values():
            if actor.item is item:
                actor.item = None
                actor._cached = None
        self.bin = [i for i in self.bin if i is not item]
        self.edit.renumber(index)
        self.edit.marks.pop(id(item), None)
        self.bin_selection = None
        self.status = f"Removed {item.name}"

    # --- the sequence --------------------------------------------------------------------

    def bin_paths(self) -> list:
        return [i.path if i.path and not i.derived else None for i in self.bin]

    def edit_sequence(self, sequence, label: str) -> None:
        """An edit of the sequence: one undo step, and the sequence rendered anew."""
        self.edit.apply(sequence, label)
        self.render_sequence()

    def render_sequence(self) -> None:
        self.edit.request_render(clips_of(self.bin))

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
        self.edit_sequence(seq.insert(at, Cut(index, a, b)), f"add {item.name}")
        self.edit.selection = ("cut", min(at, len(self.edit.sequence.cuts) - 1))
        self.sequence_on_actors = True
        self.status = f"Cut {at + 1}: {item.name} frames {a}-{b}"
        return True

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
        if r.direct is not None and r.direct.clip is not None and self.edit.worker.compare:
            self.direct_item.motion = r.direct.clip
            if b.item is not self.direct_item:
                b.item = self.direct_item
            b.origin = a.origin.copy()
            b._cached = None
        elif b.item is self.direct_item:
            b.item, b._cached = None, None

    def poll_jobs(self) -> None:
        """Finished work handed back: jobs, the sequence's latest render, and a finished
        compression (its decoded clip goes into the bin and onto actor B, the original onto
        A, B overlaid on A or beside it)."""
        self.jobs.poll()
        if self.edit.poll() is not None:
            self._show_sequence()
        cp = self.compression
        r = cp.result
        if r is not None and r is not self._shown_result and not cp.running:
            self._show_result(r)
        self._sync_ik()

    def _show_result(self, r) -> None:
        cp = self.compression
        self._shown_result = r
        self.bin = [i for i in self.bin if not i.derived]  # the previous preview's clips
        item = BinItem(r.decoded.name, None, motion=r.decoded, derived=True)
        self.bin.append(item)
        if self.actors["A"].motion is not r.source:
            self.assign(cp.item, "A")
        self.assign(item, "B")
        a, b = self.actors["A"], self.actors["B"]
        b.origin = a.origin.copy()
        if cp.overlay:
            b.offset = a.offset.copy()
        self.status = (
            f"{r.codec}: {r.size.ratio:.2f}:1, {r.size.bits_per_joint_sample:.2f} bits per "
            f"joint-sample, max error {r.error.max:.4f} cm"
        )

        self._sync_ik()

    def _sync_ik(self) -> None:
        """Actor B shows the decoded preview, or its IK-corrected version when asked for."""
        r, fs = self.compression.result, self.footslide
        b = self.actors["B"]
        if r is None or b.motion is None or not any(b.motion is m for m in (r.decoded, fs.repaired(r.decoded))):
            return
        want = fs.repaired(r.decoded) if fs.ik_on_b else r.decoded
        if fs.ik_on_b and want is None:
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
        r = self.compression.result
        if (
            r is not None
            and actor.motion is not None
            and any(actor.motion is m for m in (r.decoded, self.footslide.repaired(r.decoded)))
        ):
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

    def preview_errors(self, actor) -> np.ndarray | None:
        """Per-joint errors (cm) to colour `actor` by, if it shows the decoded preview."""
        r = self.compression.result
        if r is None or actor.motion is not r.decoded:
            return None
        return self.compression.joint_errors(actor.frame_at(self.playback.time))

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

    def scene_bounds(self, samples: int = 24):
        """World-space box around every active actor over its clip (a few frames)."""
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for a in self.active_actors():
            n = a.motion.n_frames
            for f in np.unique(np.linspace(0, n - 1, min(n, samples)).astype(int)):
                p = a.world_positions(int(f), self.view.actor_size)
                p = p[np.isfinite(p).all(axis=1)]
                if len(p):
                    lo = np.minimum(lo, p.min(0))
                    hi = np.maximum(hi, p.max(0))
        if not np.isfinite(lo).all():
            return np.array([-1.0, 0.0, -1.0]), np.array([1.0, 1.8, 1.0])
        return lo, hi

    def frame_camera(self, aspect: float | None = None) -> None:
        lo, hi = self.scene_bounds()
        self.view.camera.frame_box(lo, hi, aspect or self.view.aspect)
        self.frame_camera_pending = False
