"""One database for every rig: the clips of other skeletons retargeted onto the query's.

A query on skeleton S (a join of two clips of S) searches S's own clips and every other
humanoid rig's, each retargeted onto S by body-part directions (core.retarget, the feet
held). A retargeted clip is a record like a file's: it is made once per (clip, S) and
cached on disk under a name made of the clip's digest, S's and the retarget's version,
so the next session reads it back. Rigs without a body-part map (not humanoid, or names
and structure that do not decide) are left out, with a note saying so.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from .. import parts, retarget
from ..clip import Clip
from ..skeleton import Skeleton
from .database import Database, Group, Record, _load_record, _record_of, _save_record

VERSION = 1  # of what a retargeted record holds: change it when core.retarget changes


def _skeleton_digest(sk: Skeleton, cm_per_unit: float) -> str:
    h = hashlib.sha256(json.dumps([sk.names, [list(c) for c in sk.channels], cm_per_unit]).encode())
    for a in (sk.parents, sk.offsets, sk.rest_rotations):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _rig_clip(db: Database, skeleton: Skeleton, like: Clip | None, key: tuple) -> Clip:
    """A clip of the query's skeleton to read its map from."""
    if like is not None and like.skeleton.n_joints == skeleton.n_joints:
        return like
    own = db.records.get(key)
    if own:
        return own[0].clip()
    rest = np.tile(skeleton.rest_rotations, (1, 1, 1))
    return Clip(skeleton, rest, np.tile(skeleton.offsets, (1, 1, 1)), 1 / 30.0, name="rig")


def joined_group(db: Database, skeleton: Skeleton, like: Clip | None, key: tuple) -> tuple[Group | None, list[str]]:
    """The group of `skeleton`'s own clips and the other rigs' retargeted onto it, and the
    notes on what was left out."""
    own = db.records.get(key, [])
    rig = _rig_clip(db, skeleton, like, key)
    notes: list[str] = []
    try:
        tparts = parts.of_clip(rig)
    except parts.PartsError as e:
        n = sum(len(r) for k, r in db.records.items() if k != key)
        notes.append(
            f"{n} clip(s) of {len(db.records) - (key in db.records)} other skeleton(s) were not searched: "
            f"this rig has no body-part map ({e})"
        )
        return db.groups.get(key), notes
    target_id = _skeleton_digest(rig.skeleton, rig.cm_per_unit)
    cache = Path(db.cache_dir) if db.cache_dir is not None else None
    moved: list[Record] = []
    by_family: dict[str, int] = {}
    for k, recs in db.records.items():
        if k == key or not recs:
            continue
        first = recs[0].clip()
        try:
            sparts = parts.of_clip(first)
        except parts.PartsError as e:
            notes.append(
                f"{len(recs)} clip(s) of 1 other skeleton(s) were not searched: the rig of {first.name} "
                f"has no body-part map ({e})"
            )
            continue
        family = parts.family(first.skeleton)
        for r in recs:
            rec = _retargeted(r, rig, sparts, tparts, target_id, family, db, cache)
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
        return db.groups.get(key), notes
    records = list(own) + moved
    g = Group(records, db.settings)
    db.notes.extend(n for n in g.notes if n not in db.notes)
    return g, notes


def _retargeted(
    r: Record,
    rig: Clip,
    sparts: parts.Parts,
    tparts: parts.Parts,
    target_id: str,
    family: str,
    db: Database,
    cache: Path | None,
) -> Record | str:
    digest = hashlib.sha256(f"{r.digest}:{target_id}:{VERSION}".encode()).hexdigest()[:32]
    path = cache / f"{digest}-{db.settings.file_key}.npz" if cache is not None else None
    name = f"{r.name} (from {family})"
    if path is not None and db.use_cache:
        hit = _load_record(path, digest)
        if hit is not None:
            hit.name, hit.source = name, r.source
            return hit
    src = r.clip()
    try:
        clip, _ = retarget.retarget(src, rig, sparts, tparts)
    except (ValueError, parts.PartsError) as e:
        return f"{r.name}: cannot be retargeted onto this rig ({e})"
    clip.name = name
    rec = _record_of(clip, name, r.source, digest, db.settings)
    if path is not None and db.use_cache:
        try:
            _save_record(path, rec)
        except OSError:
            pass  # the database's own build says when its cache cannot be written
    return rec
