"""The motion database a transition is searched in: clips grouped by skeleton, each
group's frames in flat arrays (local motion, world positions in cm, contacts, headings and
the features of the nearest-neighbour prefilter), with the left/right mirror of every clip when the
skeleton is symmetric. A query on one skeleton also searches the other humanoid rigs'
clips, retargeted onto it (group_for, joined_group).

What reading a file costs (parsing, FK, contacts) is cached on disk, one plain .npz per
file (never pickled), in the user's cache folder: $XDG_CACHE_HOME/seam/db (else
~/.cache/seam/db), never beside the data. A cache file is named by the file's content hash
and the settings it was made with, so a changed file is read again, and one that does not
hold exactly what it should is rebuilt, never trusted.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from .. import contact, fk, parts, retarget
from ..clip import Clip, Markers
from ..io import FormatError, capture_files, loads, read_bytes
from ..io.atomic import atomic_open
from ..resample import resample
from ..skeleton import Skeleton, channel_layout_problem
from . import features, mirror
from .distance import joint_weights

T = TypeVar("T")

FILE_VERSION = 3  # 3: features and weights on the body joint, windows in seconds
EXTENSIONS = (".bvh", ".ase")
CONTACT_PARTS = contact.PARTS


@dataclass(frozen=True)
class Settings:
    """What a database is made with. `file_key` names what the per-file cache depends on."""

    mirror: bool = True
    contact_parts: tuple[str, ...] = CONTACT_PARTS

    @property
    def file_key(self) -> str:
        text = json.dumps(
            {
                "version": FILE_VERSION,
                "parts": list(self.contact_parts),
                "thresholds": [
                    contact.HEIGHT_ON,
                    contact.HEIGHT_OFF,
                    contact.SPEED_ON,
                    contact.SPEED_OFF,
                    contact.HAND_CLEARANCE,
                ],
            }
        )
        return hashlib.sha256(text.encode()).hexdigest()[:10]


def default_cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "seam" / "db"


def skeleton_key(skeleton: Skeleton) -> tuple:
    """Clips of one key can share pieces: same joint count and parents (names may differ)."""
    return (skeleton.n_joints, tuple(int(p) for p in skeleton.parents))


# --- one file: what is cached ------------------------------------------------------------------


@dataclass
class Record:
    """One clip as the database keeps it: local motion and world positions in float32."""

    name: str
    source: str
    digest: str
    skeleton: Skeleton
    frame_time: float
    cm_per_unit: float
    rotations: np.ndarray  # (F, J, 4)
    translations: np.ndarray  # (F, T, 3) of skeleton.translated_joints, file units
    positions: np.ndarray  # (F, J, 3) world, cm
    contacts: contact.Contacts
    # the clip's headings and unscaled "out" features, and its mirror's (None: not symmetric)
    heading: np.ndarray | None = None
    features: np.ndarray | None = None
    heading_m: np.ndarray | None = None
    features_m: np.ndarray | None = None
    feature_joints: np.ndarray | None = None  # the joints the features were read from

    @property
    def n_frames(self) -> int:
        return self.rotations.shape[0]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    def clip(self) -> Clip:
        sk = self.skeleton
        tr = np.tile(sk.offsets, (self.n_frames, 1, 1))
        tr[:, sk.translated_joints] = self.translations
        return Clip(
            sk,
            self.rotations.astype(float),
            tr,
            self.frame_time,
            name=self.name,
            source=self.source,
            meters_per_unit=self.cm_per_unit / 100.0,
        )


def _content_digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:32]


def _clip_digest(clip: Clip) -> str:
    h = hashlib.sha256()
    sk = clip.skeleton
    h.update(json.dumps([sk.names, [list(c) for c in sk.channels]]).encode())
    for a in (
        sk.parents,
        sk.offsets,
        sk.rest_rotations,
        clip.rotations,
        clip.translations,
        np.array([clip.frame_time, clip.meters_per_unit]),
    ):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:32]


def _record_of(clip: Clip, name: str, source: str, digest: str, settings: Settings) -> Record:
    pos = fk.positions(clip)
    c = contact.detect(clip, settings.contact_parts, positions=pos)
    sk = clip.skeleton
    r = Record(
        name,
        source,
        digest,
        sk,
        clip.frame_time,
        clip.cm_per_unit,
        clip.rotations.astype(np.float32),
        clip.translations[:, sk.translated_joints].astype(np.float32),
        (pos * clip.cm_per_unit).astype(np.float32),
        c,
    )
    _add_features(r)
    return r


def _body_joints(body: features.Body) -> np.ndarray:
    return np.array([body.root, *(body.hips or (-1, -1)), len(body.feet), *body.feet, *body.points], np.int64)


def _add_features(r: Record) -> None:
    """The record's headings and features, and its mirror's: what assembling a group would
    otherwise compute on every opening."""
    _add_features_for(r, features.Body.of(r.skeleton))


def _add_features_for(r: Record, body: features.Body) -> None:
    r.feature_joints = _body_joints(body)
    r.heading = features.heading(r.positions, body, r.rotations[:, body.root])
    r.features = features.raw(r.positions, r.heading, body, r.fps, "out").astype(np.float32)
    sym = mirror.symmetry(r.skeleton)
    if sym is not None:
        pm = mirror.vectors(r.positions, sym)
        r.heading_m = features.heading(pm, body, mirror.rotations(r.rotations, sym)[:, body.root])
        r.features_m = features.raw(pm, r.heading_m, body, r.fps, "out").astype(np.float32)


def _save_record(path: Path, r: Record) -> None:
    sk = r.skeleton
    arrays: dict[str, np.ndarray] = {
        "version": np.array(FILE_VERSION),
        "digest": np.array(r.digest),
        "name": np.array(r.name),
        "frame_time": np.array(r.frame_time),
        "cm_per_unit": np.array(r.cm_per_unit),
        "names": np.array(sk.names, dtype=str),
        "parents": sk.parents,
        "offsets": sk.offsets,
        "channels": np.array([" ".join(ch) for ch in sk.channels], dtype=str),
        "rest_rotations": np.asarray(sk.rest_rotations),
        "rotations": r.rotations,
        "translations": r.translations,
        "positions": r.positions,
        "contact_joints": r.contacts.joints.astype(np.int64),
        "contact_parts": np.array(r.contacts.parts, dtype=str),
        "contact_sides": np.array(r.contacts.sides, dtype=str),
        "contact_mask": r.contacts.mask,
        "contact_ground": r.contacts.ground,
        "contact_floor": np.array(r.contacts.floor),
    }
    for key in ("heading", "features", "feature_joints", "heading_m", "features_m"):
        v = getattr(r, key)
        if v is not None:
            arrays[key] = v
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_open(path, "wb") as f:
        np.savez(f, allow_pickle=False, **arrays)


def _finite(a: np.ndarray) -> bool:
    """Every value finite: a NaN or an infinity makes the sum so (and so does an overflow,
    which only costs a rebuild). One pass, no temporary the array's size."""
    return bool(np.isfinite(np.sum(a, dtype=np.float64)))


def _load_record(path: Path, digest: str) -> Record | None:
    """The cached record, or None when the file is missing or not exactly what it should be."""
    try:
        with np.load(path, allow_pickle=False) as z:
            a = {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    try:
        if int(a["version"]) != FILE_VERSION or str(a["digest"]) != digest:
            return None
        names = [str(n) for n in a["names"]]
        channels = [tuple(str(ch).split()) for ch in a["channels"]]
        if any(channel_layout_problem(ch) for ch in channels):
            return None
        sk = Skeleton(names, a["parents"], a["offsets"], channels, a["rest_rotations"])
        J = sk.n_joints
        rot, tr, pos = a["rotations"], a["translations"], a["positions"]
        F = rot.shape[0] if rot.ndim == 3 else 0
        if (
            F < 2
            or rot.shape != (F, J, 4)
            or tr.shape != (F, len(sk.translated_joints), 3)
            or pos.shape != (F, J, 3)
            or {rot.dtype, tr.dtype, pos.dtype} != {np.dtype(np.float32)}
        ):
            return None
        frame_time, cm = float(a["frame_time"]), float(a["cm_per_unit"])
        if not (frame_time > 0 and cm > 0 and np.isfinite([frame_time, cm]).all()):
            return None
        if not all(_finite(x) for x in (rot, tr, pos, sk.offsets)):
            return None
        mask, cj = a["contact_mask"], a["contact_joints"]
        K = len(cj)
        if (
            mask.shape != (F, K)
            or mask.dtype != bool
            or len(a["contact_parts"]) != K
            or len(a["contact_sides"]) != K
            or a["contact_ground"].shape != (K,)
            or (K and (cj.min() < 0 or cj.max() >= J))
        ):
            return None
        c = contact.Contacts(
            cj.astype(int),
            [str(p) for p in a["contact_parts"]],
            [str(s) for s in a["contact_sides"]],
            mask,
            a["contact_ground"].astype(float),
            float(a["contact_floor"]),
        )
        if any(p not in contact.PARTS for p in c.parts):
            return None
        rec = Record(str(a["name"]), "", digest, sk, frame_time, cm, rot, tr, pos, c)
        body = features.Body.of(sk)
        fj = a["feature_joints"]
        d = 1 + 3 * len(body.points) + 3 * (1 + len(body.feet))
        if not np.array_equal(fj, _body_joints(body)):
            return None
        mirrored = mirror.symmetry(sk) is not None
        for key in ("heading", "features") + (("heading_m", "features_m") if mirrored else ()):
            v = a[key]
            want = (F,) if key.startswith("heading") else (F, d)
            if v.shape != want or not _finite(v):
                return None
        rec.feature_joints = fj
        rec.heading, rec.features = a["heading"].astype(float), a["features"].astype(np.float32)
        if mirrored:
            rec.heading_m, rec.features_m = a["heading_m"].astype(float), a["features_m"].astype(np.float32)
    except (KeyError, ValueError, TypeError, IndexError):
        return None
    return rec


# --- a group: clips of one skeleton, frames in flat arrays -------------------------------------


@dataclass
class Entry:
    """One clip of a group: frames [start, start + n) of the group's arrays."""

    name: str
    source: str
    start: int
    n: int
    mirrored: bool = False
    digest: str = ""  # the clip's record's (its file's content hash, or its Clip's)


class Group:
    """The frames of every clip of one skeleton, at one frame rate. Local rotations
    (N, J, 4), the translations of `trans_joints` (N, T, 3) in the first clip's unit, world
    positions (N, J, 3) in cm and contact masks (N, K), all float32 / bool."""

    def __init__(self, records: list[Record], settings: Settings):
        first = records[0]
        self.skeleton = first.skeleton
        self.cm_per_unit = first.cm_per_unit
        rates: Counter = Counter()
        for r in records:
            rates[round(r.fps, 3)] += r.n_frames
        self.fps = float(rates.most_common(1)[0][0])
        self.notes: list[str] = []
        self.trans_joints = np.array(
            sorted(set().union(*(r.skeleton.translated_joints.tolist() for r in records))), np.int64
        )
        self.contact_parts = list(first.contacts.parts)
        self.contact_sides = list(first.contacts.sides)
        self.contact_joints = first.contacts.joints
        # each contact joint's height when down, cm: the median over the clips
        self.ground_cm = np.median(
            [r.contacts.ground * r.cm_per_unit for r in records if len(r.contacts.ground) == len(self.contact_joints)],
            axis=0,
        )
        self.body = features.Body.of(self.skeleton)
        want = _body_joints(self.body)
        rot, trn, pos, masks, entries = [], [], [], [], []
        heads, feats, mirrored_hf = [], [], []
        n = 0
        for r in records:
            r = self._at_rate(r)
            if r.features is None or r.feature_joints is None or not np.array_equal(r.feature_joints, want):
                r.feature_joints = None
                _add_features_for(r, self.body)
            assert r.heading is not None and r.features is not None
            heads.append(r.heading)
            feats.append(r.features)
            mirrored_hf.append((r.heading_m, r.features_m))
            scale = r.cm_per_unit / self.cm_per_unit  # into the group's unit
            t = np.empty((r.n_frames, len(self.trans_joints), 3), np.float32)
            own = list(r.skeleton.translated_joints)
            for i, j in enumerate(self.trans_joints):
                t[:, i] = r.translations[:, own.index(j)] if j in own else r.skeleton.offsets[j]
            trn.append(t * np.float32(scale) if scale != 1.0 else t)
            m = r.contacts.mask
            if (
                r.contacts.parts != self.contact_parts
                or r.contacts.sides != self.contact_sides
                or not np.array_equal(r.contacts.joints, self.contact_joints)
            ):
                m = np.zeros((r.n_frames, len(self.contact_parts)), bool)
                self.notes.append(f"{r.name}: its contacts are on other joints; not used")
            rot.append(r.rotations)
            pos.append(r.positions)
            masks.append(m)
            entries.append(Entry(r.name, r.source, n, r.n_frames, digest=r.digest))
            n += r.n_frames
        self.symmetry = mirror.symmetry(self.skeleton) if settings.mirror else None
        if settings.mirror and self.symmetry is None:
            self.notes.append(
                f"{len(records)} clip(s) on the skeleton of {first.name}: not left/right symmetric, not mirrored"
            )
        if self.symmetry is not None:
            sym = self.symmetry
            twin_contact = self._contact_twins(sym)
            trans_twin = np.array(
                [
                    list(self.trans_joints).index(sym.twin[j]) if sym.twin[j] in self.trans_joints else i
                    for i, j in enumerate(self.trans_joints)
                ],
                int,
            )
            for e, r_, t_, p_, m_, (hm, fm) in list(zip(entries, rot, trn, pos, masks, mirrored_hf)):
                rot.append(mirror.rotations(r_, sym))
                trn.append(np.take(t_, trans_twin, axis=1) * sym.sign.astype(np.float32))
                pos.append(mirror.vectors(p_, sym))
                masks.append(np.take(m_, twin_contact, axis=1))
                entries.append(Entry(f"{e.name} (mirrored)", e.source, n, e.n, True))
                if fm is None:
                    hm = features.heading(pos[-1], self.body, rot[-1][:, self.body.root])
                    fm = features.raw(pos[-1], hm, self.body, self.fps, "out").astype(np.float32)
                heads.append(hm)
                feats.append(fm)
                n += e.n
        self.entries = entries
        self.rotations = np.concatenate(rot)
        self.translations = np.concatenate(trn)
        self.positions = np.concatenate(pos)
        self.contacts = np.concatenate(masks)
        self.n_frames = n
        lengths = [e.n for e in entries]
        self.clip_of = np.repeat(np.arange(len(entries)), lengths).astype(np.int32)
        self.frame_of = (np.arange(n) - np.repeat([e.start for e in entries], lengths)).astype(np.int32)
        self.clip_len = np.array(lengths, np.int64)
        self.weights = joint_weights(self.skeleton)
        self.heading = np.concatenate(heads)
        self._starts = self.frame_of == 0
        out = np.concatenate(feats)
        self.scaling = features.Scaling.fit(out[::4], self.body)
        self.features = {"out": self.scaling(out)}
        self._tables: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._frames = None
        self._derived: dict[Callable[[Group], Any], Any] = {}

    def derived(self, make: Callable[[Group], T]) -> T:
        """make(self), made the first time it is asked for and kept with the group: the
        search.Searcher (on the first query), the graph.Graph (when a path is first asked
        for). The group does not know what is made of it."""
        if make not in self._derived:
            self._derived[make] = make(self)
        return self._derived[make]

    def _at_rate(self, r: Record) -> Record:
        if abs(r.fps - self.fps) <= 1e-3 * self.fps:
            return r
        self.notes.append(f"{r.name}: {r.fps:g} fps, resampled to {self.fps:g}")
        clip = resample(r.clip(), self.fps)
        pos = (fk.positions(clip) * clip.cm_per_unit).astype(np.float32)
        idx = np.minimum(np.round(np.arange(clip.n_frames) * r.fps / self.fps).astype(int), r.n_frames - 1)
        c = r.contacts
        contacts = contact.Contacts(c.joints, c.parts, c.sides, c.mask[idx], c.ground, c.floor)
        sk = clip.skeleton
        return Record(
            r.name,
            r.source,
            r.digest,
            sk,
            clip.frame_time,
            r.cm_per_unit,
            clip.rotations.astype(np.float32),
            clip.translations[:, sk.translated_joints].astype(np.float32),
            pos,
            contacts,
        )

    def _contact_twins(self, sym) -> np.ndarray:
        joints = list(self.contact_joints)
        return np.array([joints.index(sym.twin[j]) if sym.twin[j] in joints else k for k, j in enumerate(joints)], int)

    @property
    def n_clips(self) -> int:
        return len(self.entries)

    def feature(self, side: str) -> np.ndarray:
        """Feature vectors of every frame: 'out', 'in' (velocities from the frame before or
        after) or 'pose' (no velocities: for a single target frame)."""
        if side not in self.features:
            if side == "pose":
                self.features[side] = np.ascontiguousarray(self.feature("out")[:, : self.body.n_pose])
            else:
                raw = features.raw(self.positions, self.heading, self.body, self.fps, side, self._starts)
                self.features[side] = self.scaling(raw)
        return self.features[side]

    def frames(self):
        """Every frame prepared for window distances with the group's weights (distance.Frames)."""
        if self._frames is None:
            from .distance import Frames

            self._frames = Frames(self.positions, self.weights)
        return self._frames

    def table(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """The features of `side` as one float64 matrix and their squared norms, made once."""
        if side not in self._tables:
            f = np.ascontiguousarray(self.feature(side), dtype=np.float64)
            self._tables[side] = (f, np.einsum("ij,ij->i", f, f))
        return self._tables[side]

    def nearest(self, side: str, feature: np.ndarray, k: int) -> np.ndarray:
        """The k frames whose `side` features are nearest `feature`, nearest first. One
        matrix-vector product over every frame: on 200k frames of 25 features it answers in
        a third of the time a k-d tree takes for k in the hundreds (exact either way)."""
        f, norms = self.table(side)
        q = np.asarray(feature, np.float64)
        d = norms - 2.0 * (f @ q) + q @ q
        k = min(k, len(d))
        idx = np.argpartition(d, k - 1)[:k] if k < len(d) else np.arange(len(d))
        return idx[np.argsort(d[idx], kind="stable")]

    def query_features(self, positions_cm: np.ndarray, fps: float, side: str) -> np.ndarray:
        """Scaled features of frames (n, J, 3) of a query clip, velocities from neighbours
        as `side` says."""
        psi = features.heading(positions_cm, self.body)
        f = self.scaling(features.raw(positions_cm, psi, self.body, fps, "out" if side == "pose" else side))
        return f[:, : self.body.n_pose] if side == "pose" else f

    def motion(self, frames) -> tuple[np.ndarray, np.ndarray]:
        """Local rotations (n, J, 4) and translations (n, J, 3) of group frames, float64, in
        the group's unit (joints without translations at the skeleton's offsets)."""
        frames = np.asarray(frames)
        tr = np.tile(self.skeleton.offsets, frames.shape + (1, 1))
        tr[..., self.trans_joints, :] = self.translations[frames]
        return self.rotations[frames].astype(float), tr

    def clip(self, i: int) -> Clip:
        e = self.entries[i]
        r, t = self.motion(np.arange(e.start, e.start + e.n))
        return Clip(
            self.skeleton, r, t, 1.0 / self.fps, name=e.name, source=e.source, meters_per_unit=self.cm_per_unit / 100.0
        )

    def where(self, frame: int) -> tuple[Entry, int]:
        i = int(self.clip_of[frame])
        return self.entries[i], int(self.frame_of[frame])


# --- the database -------------------------------------------------------------------------------


@dataclass
class Database:
    """Groups of clips by skeleton. A query on one skeleton searches its own group and,
    unless `across_rigs` is off, every other humanoid rig's clips retargeted onto it (core.
    retarget, by body-part directions; made once per skeleton and cached on disk like the
    files' records): clips of every rig serve every join."""

    groups: dict[tuple, Group]
    notes: list[str] = field(default_factory=list)
    n_files: int = 0
    from_cache: int = 0
    settings: Settings = field(default_factory=Settings)
    cache_dir: Path | None = None
    use_cache: bool = True
    across_rigs: bool = True
    _joined: dict[tuple, tuple[Group | None, list[str]]] = field(default_factory=dict, repr=False)

    @property
    def n_frames(self) -> int:
        return sum(g.n_frames for g in self.groups.values())

    def group_for(self, skeleton: Skeleton, like: Clip | None = None) -> Group | None:
        """The group a query on `skeleton` searches: its own clips, and (across_rigs) the
        other rigs' retargeted onto it. `like`: a clip of that skeleton, whose most upright
        frame checks its body-part map (else its own group's first clip, else its rest pose)."""
        key = skeleton_key(skeleton)
        own = self.groups.get(key)
        others = [k for k in self.groups if k != key]
        if not self.across_rigs or not others:
            return own
        if key not in self._joined:
            self._joined[key] = joined_group(self, skeleton, like, key)
        return self._joined[key][0]

    def others(self, skeleton: Skeleton) -> str | None:
        """One line saying which clips a query on `skeleton` does not search (or searches
        retargeted), or None."""
        key = skeleton_key(skeleton)
        other = [g for k, g in self.groups.items() if k != key]
        if not other:
            return None
        if self.across_rigs and key in self._joined:
            return "; ".join(self._joined[key][1]) or None
        n = sum(sum(not e.mirrored for e in g.entries) for g in other)
        return (
            f"{n} clip(s) of {len(other)} other skeleton(s) were not searched "
            f"(a transition takes pieces of clips with the same joints and parents)"
        )


# --- other rigs' clips, retargeted onto a query's -------------------------------------------------
# A query on skeleton S searches S's own clips and every other humanoid rig's, each
# retargeted onto S by body-part directions (core.retarget, the feet held). A retargeted
# clip is a record like a file's: made once per (clip, S) and cached on disk under a name
# made of the clip's digest, S's and the retarget's version, so the next session reads it
# back. Rigs without a body-part map are left out, with a note saying so.

RETARGET_VERSION = 3  # of what a retargeted record holds: change it when core.retarget changes


def _skeleton_digest(sk: Skeleton, cm_per_unit: float) -> str:
    h = hashlib.sha256(json.dumps([sk.names, [list(c) for c in sk.channels], cm_per_unit]).encode())
    for a in (sk.parents, sk.offsets, sk.rest_rotations):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _rig_clip(db: Database, skeleton: Skeleton, like: Clip | None, key: tuple) -> Clip:
    """A clip of the query's skeleton to read its map from."""
    if like is not None and like.skeleton.n_joints == skeleton.n_joints:
        return like
    own = db.groups.get(key)
    if own is not None:
        return own.clip(0)
    rest = np.tile(skeleton.rest_rotations, (1, 1, 1))
    return Clip(skeleton, rest, np.tile(skeleton.offsets, (1, 1, 1)), 1 / 30.0, name="rig")


def _clips_of(g: Group) -> list[int]:
    """The group's own clips (not their mirrors, which a group makes itself)."""
    return [i for i, e in enumerate(g.entries) if not e.mirrored]


def _cache_path(db: Database, digest: str) -> Path | None:
    return Path(db.cache_dir) / f"{digest}-{db.settings.file_key}.npz" if db.cache_dir is not None else None


def _record_again(db: Database, g: Group, i: int) -> Record:
    """Clip i of a group as a record again: its file's, read back from the cache, else
    made anew from the group's frames (the groups keep no records: they would double
    the database's memory)."""
    e = g.entries[i]
    path = _cache_path(db, e.digest)
    hit = _load_record(path, e.digest) if path is not None and db.use_cache and e.digest else None
    if hit is not None and hit.n_frames == e.n and abs(hit.fps - g.fps) <= 1e-3 * g.fps:
        hit.name, hit.source = e.name, e.source
        return hit
    return _record_of(g.clip(i), e.name, e.source, e.digest, db.settings)


def joined_group(db: Database, skeleton: Skeleton, like: Clip | None, key: tuple) -> tuple[Group | None, list[str]]:
    """The group of `skeleton`'s own clips and the other rigs' retargeted onto it, and the
    notes on what was left out."""
    own = db.groups.get(key)
    others = {k: g for k, g in db.groups.items() if k != key}
    rig = _rig_clip(db, skeleton, like, key)
    notes: list[str] = []
    try:
        tparts = parts.of_clip(rig)
    except parts.PartsError as e:
        n = sum(len(_clips_of(g)) for g in others.values())
        notes.append(
            f"{n} clip(s) of {len(others)} other skeleton(s) were not searched: this rig has no body-part map ({e})"
        )
        return own, notes
    target_id = _skeleton_digest(rig.skeleton, rig.cm_per_unit)
    moved: list[Record] = []
    by_family: dict[str, int] = {}
    for g in others.values():
        mine = _clips_of(g)
        first = g.clip(mine[0])
        try:
            sparts = parts.of_clip(first)
        except parts.PartsError as e:
            notes.append(
                f"{len(mine)} clip(s) of 1 other skeleton(s) were not searched: the rig of {first.name} "
                f"has no body-part map ({e})"
            )
            continue
        family = parts.family(first.skeleton)
        for i in mine:
            rec = _retargeted(g, i, rig, sparts, tparts, target_id, family, db)
            if isinstance(rec, str):
                notes.append(rec)
                continue
            moved.append(rec)
            by_family[family] = by_family.get(family, 0) + rec.n_frames
    if by_family:
        notes.append(
            "searched retargeted onto this rig: "
            + ", ".join(f"{n:,} frames of {f}" for f, n in sorted(by_family.items(), key=lambda x: -x[1]))
        )
    if not moved:  # nothing to add: the group is the rig's own, the very same
        return own, notes
    records = ([_record_again(db, own, i) for i in _clips_of(own)] if own is not None else []) + moved
    joined = Group(records, db.settings)
    db.notes.extend(n for n in joined.notes if n not in db.notes)
    return joined, notes


def _retargeted(
    g: Group,
    i: int,
    rig: Clip,
    sparts: parts.Parts,
    tparts: parts.Parts,
    target_id: str,
    family: str,
    db: Database,
) -> Record | str:
    """Clip i of group g on the rig of `rig`: read back from the cache, or retargeted now
    (and cached)."""
    e = g.entries[i]
    digest = hashlib.sha256(f"{e.digest}:{g.fps:.6f}:{target_id}:{RETARGET_VERSION}".encode()).hexdigest()[:32]
    path = _cache_path(db, digest)
    name = f"{e.name} (from {family})"
    if path is not None and db.use_cache:
        hit = _load_record(path, digest)
        if hit is not None:
            hit.name, hit.source = name, e.source
            return hit
    try:
        clip, _ = retarget.retarget(g.clip(i), rig, sparts, tparts)
    except (ValueError, parts.PartsError) as err:
        return f"{e.name}: cannot be retargeted onto this rig ({err})"
    if not (_finite(clip.rotations) and _finite(clip.translations)):
        return f"{e.name}: its retarget onto this rig is not finite: left out"
    clip.name = name
    rec = _record_of(clip, name, e.source, digest, db.settings)
    if path is not None and db.use_cache:
        try:
            _save_record(path, rec)
        except OSError:
            pass  # the database's own build says when its cache cannot be written
    return rec


def scan(folder) -> list[Path]:
    """The clips' files under a folder (recursively), in a stable order."""
    return capture_files(folder, EXTENSIONS)


def file_record(data: bytes, path: str, digest: str, settings: Settings) -> Record | str:
    """The record of one capture file's bytes, or a note saying why it has none (markers,
    too short): the per-file work of `build`, the same wherever it runs. A file that cannot
    be read is a FormatError."""
    clip = loads(data, path)
    if isinstance(clip, Markers):
        return f"{path}: markers, not a skeleton: not in the database"
    if clip.n_frames < 2:
        return f"{path}: {clip.n_frames} frame(s): too short to take pieces from"
    return _record_of(clip, clip.name or Path(path).stem, path, digest, settings)


def build(
    sources: Iterable,
    settings: Settings = Settings(),
    cache_dir=None,
    progress: Callable[[int, int, str], None] | None = None,
    use_cache: bool = True,
    workers: int = 1,
    dask: str | None = None,
) -> Database:
    """A database over `sources`: files, folders (their capture files) or Clip objects.
    `progress(done, total, name)` is called as each one is read. Files that cannot be read
    are skipped with a note; nothing here raises for a bad file.

    Files not in the cache are read by `workers` processes, or on the Dask cluster at
    `dask` (core.batch); they get the file's bytes and give back its record, and the
    cache is written here, so the database and its cache are the same whatever read them."""
    from .. import batch

    items: list = []
    for s in sources:
        if isinstance(s, Clip):
            items.append(s)
        elif Path(s).is_dir():
            items.extend(scan(s))
        else:
            items.append(Path(s))
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    n = len(items)
    found: list[Record | str | None] = [None] * n  # a record, or the note saying why there is none
    hits = 0
    done = 0

    def tick(name: str) -> None:
        nonlocal done
        done += 1
        if progress:
            progress(done, n, name)

    def cache_path(digest: str) -> Path:
        return cache / f"{digest}-{settings.file_key}.npz"

    # here: what the cache holds, and the clips given as objects; the rest is read below
    todo: list[int] = []
    fresh: set[int] = set()  # records made now, not read from the cache: they are cached below
    if progress:
        progress(0, n, "")
    for i, item in enumerate(items):
        try:
            if isinstance(item, Clip):
                digest, source = _clip_digest(item), item.source or item.name
            else:
                digest, source = _content_digest(read_bytes(item)), str(item)
        except FormatError as e:
            found[i] = str(e)
            tick(item.name)
            continue
        rec = _load_record(cache_path(digest), digest) if use_cache else None
        if rec is not None:
            hits += 1
            rec.source = source
            if not isinstance(item, Clip):
                rec.name = item.stem
            found[i] = rec
            tick(item.name)
        elif isinstance(item, Clip):
            if item.n_frames < 2:
                found[i] = f"{source}: {item.n_frames} frame(s): too short to take pieces from"
            else:
                found[i] = _record_of(item, item.name or Path(source).stem, source, digest, settings)
                fresh.add(i)
            tick(item.name)
        else:
            todo.append(i)

    def job(k: int) -> tuple:
        path = items[todo[k]]
        data = read_bytes(path)
        return data, str(path), _content_digest(data), settings

    # the largest files first: no worker is left with a long one at the end
    order = sorted(range(len(todo)), key=lambda k: -_file_size(items[todo[k]]))
    for o in batch.run(file_record, job, len(todo), workers, dask, order=order):
        i = todo[o.index]
        if o.error is None:
            found[i] = o.value
            fresh.add(i)
        elif isinstance(o.error, (FormatError, batch.WorkerDied)):
            found[i] = str(o.error) if isinstance(o.error, FormatError) else f"{items[i]}: {o.error}"
        else:
            raise o.error  # a bug in reading a file: it surfaces, it is not the file's fault
        tick(items[i].name)

    notes: list[str] = []
    records: list[Record] = []
    can_write = use_cache
    for i, got in enumerate(found):
        if isinstance(got, str):
            notes.append(got)
            continue
        assert got is not None
        if i in fresh and isinstance(got, Record) and can_write:
            try:
                _save_record(cache_path(got.digest), got)
            except OSError as e:
                can_write = False
                notes.append(
                    f"cache folder {cache} cannot be written ({e.strerror or e}): the database is kept in memory only"
                )
        records.append(got)
    if progress:
        progress(n, n, "")
    by_key: dict[tuple, list[Record]] = {}
    for r in records:
        by_key.setdefault(skeleton_key(r.skeleton), []).append(r)
    groups = {}
    for key, recs in by_key.items():
        g = Group(recs, settings)
        notes.extend(g.notes)
        groups[key] = g
    return Database(groups, notes, len(records), hits, settings, cache, use_cache)


def _file_size(path) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0
