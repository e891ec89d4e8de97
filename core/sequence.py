"""The edit: an ordered list of cuts (clip, in, out) joined by transitions, rendered into
one motion (thesis 5: "users pick any pieces and join them into a new sequence").

Values here are frozen: an edit makes a new Sequence, which is what undo keeps. Rendering
keeps each cut's frames exactly in local rotations, moves each cut after the first by one
yaw and one ground translation onto the end of what precedes it, and inserts each
transition's frames between the cuts. A transition is made from CONTEXT_S seconds of its
two clips around the cut points; it is cached by everything it depends on, so an edit
re-blends only the transitions it touches, and a search's pieces are cached by the cut
points and the length they were searched for, so tuning a length re-blends without
searching again.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import fk
from .clip import Clip
from .resample import resample
from .transition import join, make, match
from .transition.database import Database
from .transition.distance import Alignment, cm, distance, joint_weights
from .transition.ends import Legs, ends_of, ground_levels, window_frames
from .transition.metrics import acceleration, skate_per_frame
from .transition.placement import place_motion
from .transition.seams import SHAPES, Seams
from .transition.warnings import Warning

MODES = make.MODES  # direct, search, graph, learned
CONTEXT_S = 1.0  # seconds of each clip around a cut point a transition is made from
LEVEL_PERCENTILE = 99.0  # a transition frame beyond the cuts' own level at this percentile is flagged


class SequenceError(ValueError):
    """A sequence that cannot be rendered: the message says which cut and why."""


@dataclass(frozen=True)
class Cut:
    """Frames start..end (both kept) of clip number `clip` of the bin."""

    clip: int
    start: int
    end: int

    @property
    def frames(self) -> int:
        return self.end - self.start + 1


@dataclass(frozen=True)
class Transition:
    """How two cuts are joined. `length`: frames, or None (auto: the best piece chooses).
    `searched`: the length the pieces were searched for (None: auto), kept when the length
    is tuned so that the same pieces are re-blended. `pick`: None averages the best pieces;
    k uses the k-th piece found alone."""

    mode: str = "search"
    length: int | None = None
    searched: int | None = None
    pick: int | None = None
    shape: str = "linear"
    foot_alternating: bool = True
    foot_lock: bool = True

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"a transition's mode is one of {', '.join(MODES)}, not {self.mode!r}")
        if self.shape not in SHAPES:
            raise ValueError(f"a transition's seam shape is one of {', '.join(SHAPES)}, not {self.shape!r}")
        if self.length is not None and self.length < 1:
            raise ValueError(f"a transition is at least 1 frame long, not {self.length}")
        if self.pick is not None and self.pick < 0:
            raise ValueError(f"a transition's pick is a rank from 0, not {self.pick}")

    @property
    def seams(self) -> Seams:
        return Seams(shape=self.shape, foot_alternating=self.foot_alternating, foot_lock=self.foot_lock)


@dataclass(frozen=True)
class Sequence:
    """Cuts in order, and one transition between each two."""

    cuts: tuple[Cut, ...] = ()
    transitions: tuple[Transition, ...] = ()

    def __post_init__(self):
        if len(self.transitions) != max(len(self.cuts) - 1, 0):
            raise ValueError(f"{len(self.cuts)} cuts need {max(len(self.cuts) - 1, 0)} transitions")

    # --- edits: each returns a new sequence -------------------------------------------------

    def append(self, cut: Cut, transition: Transition | None = None) -> Sequence:
        trans = self.transitions + ((transition or Transition(),) if self.cuts else ())
        return Sequence(self.cuts + (cut,), trans)

    def insert(self, index: int, cut: Cut, transition: Transition | None = None) -> Sequence:
        """`cut` becomes cut `index`; a new transition joins it to the cut after (or before)."""
        if not self.cuts:
            return self.append(cut, transition)
        index = min(max(index, 0), len(self.cuts))
        cuts = self.cuts[:index] + (cut,) + self.cuts[index:]
        t = min(index, len(self.transitions))
        trans = self.transitions[:t] + (transition or Transition(),) + self.transitions[t:]
        return Sequence(cuts, trans)

    def remove(self, index: int) -> Sequence:
        """Without cut `index` and one of its transitions (the one after it, or before it
        for the last cut)."""
        cuts = self.cuts[:index] + self.cuts[index + 1 :]
        if not cuts:
            return Sequence()
        t = min(index, len(self.transitions) - 1)
        return Sequence(cuts, self.transitions[:t] + self.transitions[t + 1 :])

    def move(self, index: int, to: int) -> Sequence:
        """Cut `index` moved to position `to`; the transitions stay where they are."""
        to = min(max(to, 0), len(self.cuts) - 1)
        cuts = list(self.cuts)
        cuts.insert(to, cuts.pop(index))
        return Sequence(tuple(cuts), self.transitions)

    def with_cut(self, index: int, **changes) -> Sequence:
        cuts = list(self.cuts)
        cuts[index] = replace(cuts[index], **changes)
        return Sequence(tuple(cuts), self.transitions)

    def with_transition(self, index: int, **changes) -> Sequence:
        trans = list(self.transitions)
        trans[index] = replace(trans[index], **changes)
        return Sequence(self.cuts, tuple(trans))

    def without_clip(self, clip: int) -> Sequence:
        """The sequence once clip `clip` left the bin: its cuts gone, later clips renumbered."""
        seq = self
        for i in reversed(range(len(self.cuts))):
            if self.cuts[i].clip == clip:
                seq = seq.remove(i)
        cuts = tuple(replace(c, clip=c.clip - 1) if c.clip > clip else c for c in seq.cuts)
        return Sequence(cuts, seq.transitions)


# --- what rendering gives ---------------------------------------------------------------------


@dataclass(frozen=True)
class Snapped:
    """What snap_cuts did at the cut between cuts `index` and `index + 1`: A's out-point and
    B's in-point before and after, and the distance there (None: no match within reach)."""

    index: int
    a_out: tuple[int, int]
    b_in: tuple[int, int]
    distance_cm: float | None
    pop: float | None = None  # the direct join's largest pop ratio there
    note: str = ""  # why the cut was kept

    def as_dict(self) -> dict:
        return {
            "transition": self.index,
            "a_out": list(self.a_out),
            "b_in": list(self.b_in),
            "distance_cm": None if self.distance_cm is None else round(self.distance_cm, 4),
            "pop": None if self.pop is None else round(self.pop, 3),
            **({"note": self.note} if self.note else {}),
        }


def snap_cuts(sequence: Sequence, clips: list, within_s: float) -> tuple[Sequence, list[Snapped]]:
    """Every cut moved to the best match (match.snap) within `within_s` seconds of its out-
    and in-point, left to right, each piece kept whole (an out-point never before its
    piece's first frame, an in-point never past its piece's last)."""
    seq, done = sequence, []
    for i in range(len(seq.cuts) - 1):
        ca, cb = seq.cuts[i], seq.cuts[i + 1]
        s = match.snap(clips[ca.clip], ca.end, clips[cb.clip], cb.start, within_s, a_first=ca.start, b_last=cb.end)
        m = s.match
        if m is None:
            done.append(Snapped(i, (ca.end, ca.end), (cb.start, cb.start), None, note=s.note))
            continue
        seq = seq.with_cut(i, end=m.a_out).with_cut(i + 1, start=m.b_in)
        done.append(Snapped(i, (ca.end, m.a_out), (cb.start, m.b_in), m.distance_cm, m.pop))
    return seq, done


@dataclass
class CutSpan:
    cut: int  # index into the sequence's cuts
    start: int  # first output frame
    frames: int


@dataclass
class TransitionSpan:
    index: int  # index into the sequence's transitions
    start: int
    frames: int
    mode: str  # the mode used (search and graph fall back to direct and say why)
    asked: str  # the mode asked for
    notes: list[str]
    pieces: list  # search.Piece / graph.Path, best first (search and graph)
    seam_cm: tuple[float, float] | None  # the chosen piece's distance to A and to B
    searched: int | None  # the length the pieces were searched for (None: auto)
    between: tuple[int, int]  # the cuts it joins
    warnings: list[Warning] = field(default_factory=list)  # frames in the output's numbering

    @property
    def chosen(self):
        return self.pieces[0] if self.pieces else None


@dataclass
class Rendered:
    clip: Clip | None  # None when no cut can be rendered
    cuts: list[CutSpan] = field(default_factory=list)
    transitions: list[TransitionSpan] = field(default_factory=list)
    missing: list[int] = field(default_factory=list)  # cuts left out: their clip is not there
    notes: list[str] = field(default_factory=list)

    @property
    def n_frames(self) -> int:
        return 0 if self.clip is None else self.clip.n_frames

    def report(self, clip_paths: list[str | None] | None = None) -> dict:
        """What `seam sequence --json` and `seam render-sequence --json` print."""

        def source(t: TransitionSpan):
            c = t.chosen
            if c is None:
                return None
            e = c.entry
            return {"path": e.source, "clip": e.name, "mirrored": e.mirrored, "start": c.first, "end": c.last}

        return {
            "frames": self.n_frames,
            "fps": None if self.clip is None else self.clip.fps,
            "cuts": [{"start": c.start, "frames": c.frames} for c in self.cuts],
            "transitions": [
                {
                    "start": t.start,
                    "frames": t.frames,
                    "mode": t.mode,
                    "source": source(t),
                    "distance_cm": list(t.seam_cm) if t.seam_cm is not None else None,
                    "notes": t.notes,
                    "warnings": [w.as_json() for w in t.warnings],
                }
                for t in self.transitions
            ],
            "missing": self.missing,
            "notes": self.notes,
        }


@dataclass
class _Blend:
    """One transition's frames, in the coordinates of the cut before it, and where the cut
    after it goes (cm)."""

    rotations: np.ndarray
    translations: np.ndarray
    b_move: Alignment
    mode: str
    notes: list[str]
    pieces: list
    seam_cm: tuple[float, float] | None
    warnings: list[Warning]  # frames counted from the transition's first


def same_skeleton(a: Clip, b: Clip) -> bool:
    """Clips a sequence joins as they are (the same joints, parented alike); a cut of
    another skeleton is retargeted onto the first cut's."""
    return a.skeleton.n_joints == b.skeleton.n_joints and np.array_equal(a.skeleton.parents, b.skeleton.parents)


class Renderer:
    """Renders sequences over a bin of clips, remembering transitions between renders.
    `clips[i]` is the bin's clip i (None: missing, its cuts are left out); `database` is
    where search and graph take pieces from, `model` the in-betweening model learned
    transitions are made with (None: they join directly, and say so)."""

    def __init__(
        self, database: Database | None = None, top_k: int = join.TOP_K, average: int = join.AVERAGE, model=None
    ):
        self.database = database
        self.model = model
        self.top_k = top_k
        self.average = average
        self._blends: dict = {}
        self._pieces: dict = {}
        self._conformed: dict = {}
        self._retargeted: dict = {}  # (id(clip), id(ref)) -> (clip, ref, clip on ref's rig)
        self._families: dict = {}  # (id(clip), id(ref)) -> (clip, ref, their rig families)
        self._context: dict = {}
        self.blends_made = 0  # how many transitions were blended (tests count re-blends)
        self.searches_made = 0

    def set_database(self, database: Database | None) -> None:
        if database is not self.database:
            self.database = database
            self._blends.clear()
            self._pieces.clear()
            self._context.clear()

    def set_model(self, model) -> None:
        """The in-betweening model (core.learn.model.Model) learned transitions use."""
        if model is not self.model:
            self.model = model
            self._blends.clear()

    def forget(self) -> None:
        self._blends.clear()
        self._pieces.clear()
        self._conformed.clear()
        self._retargeted.clear()
        self._families.clear()
        self._context.clear()

    # --- the parts ----------------------------------------------------------------------------

    def _retarget_note(self, i: int, first: int, src: Clip, ref: Clip) -> str:
        """What a render says of cut i, of another rig than cut `first`'s (the families
        found once per pair of clips: a drag renders again and again)."""
        from core import parts as body_parts

        key = (id(src), id(ref))
        hit = self._families.get(key)
        if hit is None or hit[0] is not src or hit[1] is not ref:
            hit = (src, ref, body_parts.family(src.skeleton), body_parts.family(ref.skeleton))
            self._families[key] = hit
        return (
            f"cut {i + 1}: {src.name or 'its clip'} is of another rig ({hit[2]}, {src.n_joints} joints): "
            f"retargeted onto cut {first + 1}'s ({hit[3]}, {ref.n_joints} joints)"
        )

    def retargeted(self, clip: Clip, ref: Clip, make: bool = False) -> Clip | str | None:
        """`clip` retargeted onto `ref`'s rig (core.retarget; its own frames and rate), made
        once: by a render (make=True), and read by the editor's Match view (None until
        then). A rig that cannot be retargeted is a SequenceError when made, and the reason
        (a str) when read."""
        key = (id(clip), id(ref))
        hit = self._retargeted.get(key)
        if hit is not None and hit[0] is clip and hit[1] is ref:
            if isinstance(hit[2], str) and make:
                raise SequenceError(hit[2])
            return hit[2]
        if not make:
            return None
        from core import parts as body_parts
        from core.retarget import retarget

        try:
            c, _ = retarget(clip, ref)
        except body_parts.PartsError as e:
            why = (
                f"{clip.name or 'a clip'} has another skeleton ({clip.n_joints} joints) than "
                f"{ref.name or 'the first cut'}'s ({ref.n_joints} joints) and cannot be retargeted onto it: {e}"
            )
            self._retargeted[key] = (clip, ref, why)
            raise SequenceError(why) from None
        c.name = clip.name
        c.source = clip.source
        self._retargeted[key] = (clip, ref, c)
        return c

    def _conform(self, clip: Clip, ref: Clip) -> Clip:
        """`clip` on the sequence's frame rate and units (its own skeleton's offsets kept);
        a clip of another rig first retargeted onto `ref`'s (core.retarget)."""
        key = (id(clip), id(ref))
        hit = self._conformed.get(key)
        if hit is not None and hit[0] is clip and hit[1] is ref:
            return hit[2]
        made = clip if same_skeleton(clip, ref) else self.retargeted(clip, ref, make=True)
        assert isinstance(made, Clip)
        c = made
        if abs(c.fps - ref.fps) > 1e-6 * ref.fps:
            c = resample(c, ref.fps)
        if abs(c.cm_per_unit - ref.cm_per_unit) > 1e-12 * ref.cm_per_unit:
            k = c.cm_per_unit / ref.cm_per_unit
            c = c.with_motion(
                c.rotations,
                c.translations * k,
                meters_per_unit=ref.meters_per_unit,
                unit=ref.unit,
                skeleton=replace(c.skeleton, offsets=c.skeleton.offsets * k),
            )
        self._conformed[key] = (clip, ref, c)
        return c

    @staticmethod
    def _frame(clip: Clip, source: Clip, f: int) -> int:
        """Frame f of `source` in `clip`, its conformed copy (another frame rate)."""
        if clip is source:
            return f
        return min(int(round(f * clip.fps / source.fps)), clip.n_frames - 1)

    def _ends(self, a: Clip, a_out: int, b: Clip, b_in: int):
        """The context around a cut point, made once: A up to its out-point, B from its
        in-point, and what the join needs of them whatever the transition (ends.ends_of)."""
        key = (id(a), a_out, id(b), b_in, id(self.database))
        hit = self._context.get(key)
        if hit is not None and hit[0] is a and hit[1] is b:
            return hit[2]
        n = max(int(round(CONTEXT_S * a.fps)), window_frames(a.fps))
        A = a.slice(max(0, a_out - n), a_out + 1)
        B = b.slice(b_in, min(b.n_frames, b_in + n + 1))
        group = self.database.group_for(A.skeleton, A) if self.database is not None else None
        out = (A, B, ends_of(A, A.n_frames - 1, B, 0, group, short=False))
        self._context[key] = (a, b, out)
        return out

    def _find(self, t: Transition, A: Clip, B: Clip, ends_key) -> make.Found:
        """The pieces of a transition, searched once per cut point, mode and length searched
        for (tuning the length re-blends the same pieces)."""
        key = (ends_key, t.mode, t.searched, id(self.database))
        hit = self._pieces.get(key)
        if hit is not None:
            return hit
        assert self.database is not None
        found = make.find_pieces(A, A.n_frames - 1, B, 0, t.mode, self.database, t.searched, self.top_k)
        self.searches_made += 1
        self._pieces[key] = found
        return found

    def _blend(self, t: Transition, a: Clip, a_out: int, b: Clip, b_in: int) -> _Blend:
        ends_key = (id(a), a_out, id(b), b_in)
        key = (ends_key, t, id(self.database), id(self.model), self.average)
        hit = self._blends.get(key)
        if hit is not None and hit[0] is a and hit[1] is b:
            return hit[2]
        A, B, ends = self._ends(a, a_out, b, b_in)
        result, found = make.transition(
            A,
            A.n_frames - 1,
            B,
            0,
            t.mode,
            t.length,
            t.seams,
            self.database,
            find=lambda: self._find(t, A, B, ends_key),
            pick=t.pick,
            average_k=self.average,
            ends=ends,
            held_to=(a, a_out, b, b_in),  # as the warnings are: the clips either side of the cut
            model=self.model,
        )
        span = result.transition
        chosen = result.pieces[0] if result.pieces else None
        out = _Blend(
            result.clip.rotations[span].copy(),
            result.clip.translations[span].copy(),
            result.b_move,
            result.mode,
            result.notes,
            result.pieces,
            (float(cm(chosen.cost_a)), float(cm(chosen.cost_b))) if chosen is not None else None,
            [w.shifted(-result.first) for w in found],
        )
        self.blends_made += 1
        self._blends[key] = (a, b, out)
        return out

    # --- rendering ----------------------------------------------------------------------------

    def render(self, sequence: Sequence, clips: list, progress=None) -> Rendered:
        """One clip of every cut whose clip is there, joined by their transitions.
        `progress(done, total)` is called after each transition (for a progress bar)."""
        valid = [i for i, c in enumerate(sequence.cuts) if 0 <= c.clip < len(clips) and clips[c.clip] is not None]
        missing = [i for i in range(len(sequence.cuts)) if i not in valid]
        if not valid:
            return Rendered(None, missing=missing)
        ref = clips[sequence.cuts[valid[0]].clip]
        if not isinstance(ref, Clip):
            raise SequenceError(f"cut {valid[0] + 1}: {ref.name or 'its clip'} has markers, not a skeleton")
        parts = []
        notes: list[str] = []
        for i in valid:
            cut = sequence.cuts[i]
            src = clips[cut.clip]
            if not isinstance(src, Clip):
                raise SequenceError(f"cut {i + 1}: {src.name or 'its clip'} has markers, not a skeleton")
            if not (0 <= cut.start <= cut.end < src.n_frames):
                raise SequenceError(
                    f"cut {i + 1}: frames {cut.start}-{cut.end} are outside {src.name or 'its clip'} "
                    f"(frames 0-{src.n_frames - 1})"
                )
            if not same_skeleton(src, ref):
                notes.append(self._retarget_note(i, valid[0], src, ref))
            try:
                c = self._conform(src, ref)
            except SequenceError as err:
                raise SequenceError(f"cut {i + 1}: {err}") from None
            parts.append((i, c, self._frame(c, src, cut.start), self._frame(c, src, cut.end)))
        rots, trs = [], []
        cuts, spans = [], []
        move = Alignment.identity()
        frame = 0
        total = len(parts) - 1
        for k, (i, c, s, e) in enumerate(parts):
            r, t = c.rotations[s : e + 1], c.translations[s : e + 1]
            if k:
                r, t = place_motion(r, t, ref.skeleton, move, ref.cm_per_unit)
            rots.append(r)
            trs.append(t)
            cuts.append(CutSpan(i, frame, e - s + 1))
            frame += e - s + 1
            if k == total:
                break
            j, c2, s2, _ = parts[k + 1]
            ti = i if i < len(sequence.transitions) else len(sequence.transitions) - 1
            tr_ = sequence.transitions[ti]
            b = self._blend(tr_, c, e, c2, s2)
            r, t = place_motion(b.rotations, b.translations, ref.skeleton, move, ref.cm_per_unit)
            rots.append(r)
            trs.append(t)
            spans.append(
                TransitionSpan(
                    ti,
                    frame,
                    len(r),
                    b.mode,
                    tr_.mode,
                    b.notes,
                    b.pieces,
                    b.seam_cm,
                    tr_.searched,
                    (i, j),
                    [w.shifted(frame) for w in b.warnings],
                )
            )
            frame += len(r)
            move = b.b_move.then(move)
            if progress is not None:
                progress(k + 1, total)
        out = ref.with_motion(np.concatenate(rots), np.concatenate(trs), name="sequence", source=None)
        return Rendered(out, cuts, spans, missing, notes)


# --- how good the joins are ---------------------------------------------------------------------


@dataclass
class Curves:
    """Per output frame: foot skate (cm/frame) and the largest joint-velocity jump
    (cm/frame^2); the cuts' own levels of each (their LEVEL_PERCENTILE); and, per
    transition, the frames beyond those levels and each frame's distance (cm) to the pose
    it leaves and the pose it reaches."""

    skate_cm: np.ndarray
    jump_cm: np.ndarray
    skate_level: float
    jump_level: float
    flagged: list[np.ndarray]  # per transition: output frames beyond a level
    seam_cm: list[tuple[np.ndarray, np.ndarray]]  # per transition: (to A's last pose, to B's first)


def curves(rendered: Rendered) -> Curves | None:
    clip = rendered.clip
    if clip is None:
        return None
    pos = fk.positions(clip) * clip.cm_per_unit
    legs = Legs.of(clip.skeleton)
    feet = [f for s in legs.foot for f in legs.effectors(s)]
    F = clip.n_frames
    if feet:
        g = ground_levels(clip, legs)
        skate = skate_per_frame(pos, feet, np.array([g[f] * clip.cm_per_unit for f in feet]))
    else:
        skate = np.zeros(F)
    jump = acceleration(pos)
    own = np.zeros(F, bool)
    for c in rendered.cuts:
        own[c.start + 2 : c.start + c.frames] = True  # a cut's own frames, its first steps excluded
    if not own.any():
        own[:] = True
    skate_level = float(np.percentile(skate[own], LEVEL_PERCENTILE))
    jump_level = float(np.percentile(jump[own], LEVEL_PERCENTILE))
    flagged, seam = [], []
    w = joint_weights(clip.skeleton)
    for t in rendered.transitions:
        lo, hi = t.start, t.start + t.frames  # the transition, and the seams' next frames
        f = np.arange(lo, min(hi + 2, F))
        bad = f[(skate[f] > max(skate_level, 0.05)) | (jump[f] > max(jump_level, 0.05))]
        flagged.append(bad)
        frames = pos[lo:hi]
        before, after = pos[lo - 1], pos[min(hi, F - 1)]
        seam.append((_pose_distance(frames, before, w), _pose_distance(frames, after, w)))
    return Curves(skate, jump, skate_level, jump_level, flagged, seam)


def _pose_distance(frames: np.ndarray, pose: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The Kovar-Gleicher distance (cm) of each frame (T, J, 3) to one pose (J, 3)."""
    cost, _ = distance(frames[:, None], np.broadcast_to(pose, frames.shape)[:, None], weights)
    return cm(cost)
