"""One database for every rig (core.transition.rigs): a join of two clips of a rig the
database has no clip of searches the other rigs' clips retargeted onto it, finds the
piece that is there, and caches what it retargeted; a rig's own group is untouched."""

from __future__ import annotations

import numpy as np

from core import demo, fk
from core.clip import Clip
from core.retarget import retarget
from core.skeleton import Skeleton
from core.transition import database, join, make
from core.transition import warnings as W
from tests.core.test_retarget import _BANDAI_NAMES, _a_pose, _rig
from tests.core.transition_fixtures import CHAIN_BVH, demo_clips, write_demo_folder

_DROP = ("LHipJoint", "RHipJoint", "Neck1", "LeftFingerBase", "LeftHandIndex1", "LeftHandIndex1_End", "LThumb",
         "LThumb_End", "RightFingerBase", "RightHandIndex1", "RightHandIndex1_End", "RThumb", "RThumb_End")  # fmt: skip


def _bandai_like(clip):
    """The clip on another rig: other names, no hip joints, one neck joint, no fingers, an
    A-pose rest and 1.1 times the size."""
    full = _rig(names=_BANDAI_NAMES, offsets=_a_pose(demo.skeleton(), 40.0), scale=1.1)
    sk = full.skeleton
    keep = [j for j, n in enumerate(demo.skeleton().names) if n not in _DROP]
    pos = fk.rest_positions(sk)
    parents = []
    for j in keep:
        p = int(sk.parents[j])
        while p >= 0 and p not in keep:
            p = int(sk.parents[p])
        parents.append(-1 if p < 0 else keep.index(p))
    offsets = np.array([pos[j] - (pos[keep[p]] if p >= 0 else 0.0) for j, p in zip(keep, parents)])
    offsets[0] = sk.offsets[0]
    rig_sk = Skeleton([sk.names[j] for j in keep], parents, offsets, [sk.channels[j] for j in keep])
    hand = [j for j, n in enumerate(rig_sk.names) if n.startswith("Hand_")]
    for j in hand:  # the hands lost their fingers: an End Site each
        rig_sk = _with_end(rig_sk, j)
    rig = Clip(rig_sk, np.tile([1.0, 0, 0, 0], (1, rig_sk.n_joints, 1)), rig_sk.offsets[None].copy(), 1 / 60)
    rig.translations[0, 0] = (0.0, 93.0 * 1.1, 0.0)
    out, _ = retarget(clip, rig)
    out.name = clip.name + "_bandai"
    return out


def _with_end(sk: Skeleton, j: int) -> Skeleton:
    names = [*sk.names, sk.names[j] + "_End"]
    return Skeleton(names, [*sk.parents, j], np.vstack([sk.offsets, sk.offsets[j] * 0.3]), [*sk.channels, ()])


def test_a_rig_with_no_clip_of_its_own_is_joined_through_a_piece_of_another_rig(tmp_path):
    folder = tmp_path / "data"
    write_demo_folder(folder)
    (folder / "chain.bvh").write_text(CHAIN_BVH)
    cache = tmp_path / "cache"
    db = database.build([folder], cache_dir=cache)
    clip = _bandai_like(demo_clips(folder)[0])
    a, b = clip.slice(0, 200), clip.slice(232, clip.n_frames)
    pieces, g, notes, L = join.find(a, 199, b, 0, db, length=31)
    assert g is not None and g.skeleton.names == clip.skeleton.names
    best = pieces[0]
    assert best.entry.name.startswith("demo_") and "(from " in best.entry.name
    assert (best.first, best.last) == (199, 232)  # where the retargeted phrase has it
    assert any("searched retargeted onto this rig" in n for n in notes)
    assert any("chain" in n and "no body-part map" in n for n in notes)
    j, ws = make.transition(a, 199, b, 0, "search", 31, database=db)
    assert j.mode == "search"
    rep: dict = {}
    W.check(j.clip, j.first, j.length, a, 199, b, 0, report=rep)
    assert float(rep["pop"].max()) <= 1.5
    # the retargeted clips were cached: a new session reads them back, retargets nothing
    n_cached = len(list(cache.glob("*.npz")))
    db2 = database.build([folder], cache_dir=cache)
    g2 = db2.group_for(clip.skeleton, clip)
    assert g2 is not None and g2.n_frames == g.n_frames
    assert len(list(cache.glob("*.npz"))) == n_cached
    np.testing.assert_array_equal(g2.rotations, g.rotations)


def test_a_rigs_own_group_is_the_same_when_no_other_rig_can_serve(tmp_path):
    folder = tmp_path / "data"
    write_demo_folder(folder)
    (folder / "chain.bvh").write_text(CHAIN_BVH)
    db = database.build([folder], cache_dir=tmp_path / "cache")
    sk = demo_clips(folder)[0].skeleton
    assert db.group_for(sk) is db.groups[database.skeleton_key(sk)]
    db.across_rigs = False
    assert db.group_for(sk) is db.groups[database.skeleton_key(sk)]


def test_across_rigs_off_searches_the_rig_alone(tmp_path):
    folder = tmp_path / "data"
    write_demo_folder(folder)
    db = database.build([folder], cache_dir=tmp_path / "cache")
    clip = _bandai_like(demo_clips(folder)[0])
    db.across_rigs = False
    assert db.group_for(clip.skeleton, clip) is None
    db.across_rigs = True
    g = db.group_for(clip.skeleton, clip)
    assert g is not None and g.skeleton is not None and g.n_clips == 4  # two phrases and their mirrors
    assert all("(from " in e.name for e in g.entries)
