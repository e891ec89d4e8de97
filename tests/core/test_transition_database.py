"""The motion database: grouping by skeleton, the on-disk cache (used, rebuilt when a file
changes or the cache is damaged, never unpickled), and the search finding a known piece."""

import os

import numpy as np
import pytest

from core.transition import database, join
from core.transition.distance import cm
from tests.core.transition_fixtures import CHAIN_BVH, demo_clips, write_demo_folder


@pytest.fixture()
def folder(tmp_path):
    write_demo_folder(tmp_path / "data")
    return tmp_path / "data"


def test_groups_mirrors_and_notes(folder, tmp_path):
    (folder / "chain.bvh").write_text(CHAIN_BVH)
    (folder / "broken.bvh").write_text("HIERARCHY\nROOT a\n{\n")
    (folder / "points.trc").write_text("PathFileType\t4\t(X/Y/Z)\tpoints.trc\n")
    (folder / "readme.txt").write_text("not a capture file")
    db = database.build([folder], cache_dir=tmp_path / "cache")
    assert db.n_files == 3 and len(db.groups) == 2
    demo_sk = demo_clips(folder)[0].skeleton
    g = db.group_for(demo_sk)
    assert g.n_clips == 4 and sum(e.mirrored for e in g.entries) == 2  # each phrase and its mirror
    assert g.n_frames == 2 * sum(c.n_frames for c in demo_clips(folder))
    assert any("broken.bvh:" in n for n in db.notes)
    assert db.others(demo_sk).startswith("1 clip(s) of 1 other skeleton(s) were not searched")
    # the group's arrays give back each clip
    clip = demo_clips(folder)[0]
    np.testing.assert_allclose(np.abs((g.clip(0).rotations * clip.rotations).sum(-1)), 1.0, atol=1e-6)


def test_cache_is_used_then_rebuilt_when_a_file_changes(folder, tmp_path):
    cache = tmp_path / "cache"
    db = database.build([folder], cache_dir=cache)
    assert (db.n_files, db.from_cache) == (2, 0)
    files = sorted(cache.glob("*.npz"))
    assert len(files) == 2
    assert not [p for p in folder.iterdir() if p.suffix == ".npz"]  # nothing beside the data
    db = database.build([folder], cache_dir=cache)
    assert db.from_cache == 2
    # a changed file is read again (its content hash changed), the other still comes from the cache
    p = sorted(folder.glob("*.bvh"))[0]
    text = p.read_text().replace("Frame Time: ", "Frame Time: 0", 1)
    p.write_text(text)
    db = database.build([folder], cache_dir=cache)
    assert db.from_cache == 1 and db.n_files == 2


@pytest.mark.parametrize("damage", ["garbage", "truncated", "pickled", "wrong_shape"])
def test_damaged_cache_is_rebuilt_never_trusted(folder, tmp_path, damage):
    cache = tmp_path / "cache"
    ref = database.build([folder], cache_dir=cache)
    target = sorted(cache.glob("*.npz"))[0]
    if damage == "garbage":
        target.write_bytes(b"\x00" * 100)
    elif damage == "truncated":
        target.write_bytes(target.read_bytes()[:5000])
    else:
        with np.load(target, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        if damage == "pickled":
            arrays["names"] = np.array([object(), "x"], dtype=object)
        else:
            arrays["positions"] = arrays["positions"][:, :3]
        with open(target, "wb") as f:
            np.savez(f, **arrays)
    db = database.build([folder], cache_dir=cache)
    assert db.from_cache == 1 and db.n_files == 2
    g, g0 = next(iter(db.groups.values())), next(iter(ref.groups.values()))
    np.testing.assert_array_equal(g.positions, g0.positions)
    # the damaged file was replaced by a good one
    assert database.build([folder], cache_dir=cache).from_cache == 2


def test_default_cache_is_the_users_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert database.default_cache_dir() == tmp_path / "xdg" / "seam" / "db"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert database.default_cache_dir() == os.path.join(os.path.expanduser("~"), ".cache", "seam", "db") or str(
        database.default_cache_dir()
    ).endswith(os.path.join(".cache", "seam", "db"))


def test_unwritable_cache_folder_keeps_the_database_in_memory(folder, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache folder would go")
    db = database.build([folder], cache_dir=blocker / "db")
    assert db.n_files == 2 and any("cannot be written" in n for n in db.notes)


def test_search_finds_the_piece_that_is_there(folder, tmp_path):
    db = database.build([folder], cache_dir=tmp_path / "cache")
    clip = demo_clips(folder)[0]
    a, b = clip.slice(0, 200), clip.slice(232, clip.n_frames)
    pieces, g, notes, L = join.find(a, 199, b, 0, db, length=31)
    best = pieces[0]
    assert (best.entry.name, best.entry.mirrored) == (clip.name, False)
    assert (best.first, best.last) == (199, 232)
    assert cm(best.cost_a) < 1e-3 and cm(best.cost_b) < 1e-3
    assert L == 31
    # the same with B fixed where it is in the clip (in-betweening): it lands where B is
    pieces, *_ = join.find(a, 199, b, 0, db, length=31, b_fixed=True)
    assert (pieces[0].first, pieces[0].last) == (199, 232) and pieces[0].miss_cm < 1e-3
    # alternatives are distinct pieces, best first
    costs = [p.cost for p in pieces]
    assert costs == sorted(costs) and len({(p.start, p.end) for p in pieces}) == len(pieces)


def test_a_database_of_clips_in_memory_is_cached_by_their_content(tmp_path):
    from core import demo

    clips = [d.clip for d in demo.demos()]
    db = database.build(clips, cache_dir=tmp_path)
    assert (db.n_files, db.from_cache) == (2, 0) and len(db.groups) == 1
    assert database.build(clips, cache_dir=tmp_path).from_cache == 2
    moved = clips[0].with_motion(clips[0].rotations, clips[0].translations + 1.0)
    assert database.build([moved, clips[1]], cache_dir=tmp_path).from_cache == 1


def test_nearest_frames_are_a_kd_trees(folder, tmp_path):
    """Group.nearest (one matrix-vector product) finds what scipy's k-d tree finds, nearest
    first, for queries near and far from the frames (the demo phrases repeat themselves:
    frames at the same distance may come in either order)."""
    from scipy.spatial import cKDTree

    g = next(iter(database.build([folder], cache_dir=tmp_path).groups.values()))
    rng = np.random.default_rng(1)
    for side in ("out", "in", "pose"):
        f = g.feature(side)
        tree = cKDTree(f)
        for scale in (0.01, 1.0, 10.0):
            q = f[rng.integers(0, len(f))] + rng.normal(0, scale, f.shape[1])
            for k in (1, 40, len(f)):
                dist, _ = tree.query(q, k=k)
                got = g.nearest(side, q, k)
                assert len(got) == k
                mine = np.linalg.norm(f[got] - q, axis=1)  # the k nearest distances, nearest first
                assert np.allclose(mine, np.atleast_1d(dist), rtol=1e-9, atol=1e-9), (side, scale, k)
                assert len(set(got.tolist())) == k
