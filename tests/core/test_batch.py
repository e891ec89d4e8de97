"""Batch work: the same results whatever runs them (this process, worker processes, a Dask
LocalCluster), a failing file reported by name while the others go on, and nothing of Dask
imported unless asked for."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from core import batch
from core.transition import database
from tests.conftest import FIXTURES, ROOT, data_file, seam

# --- core.batch.run ---------------------------------------------------------------------


def square_or_fail(x: int) -> int:
    """A job for the workers (importable by them): fails on 3, kills its process on 5."""
    if x == 3:
        raise ValueError("three is refused")
    if x == 5:
        os._exit(1)  # a worker dying, as the kernel's out-of-memory killer would have it
    return x * x


def outcomes(**how) -> dict:
    out = {}
    for o in batch.run(square_or_fail, lambda i: (i,), 8, **how):
        out[o.index] = o.value if o.ok else type(o.error).__name__
    return out


def test_a_failing_job_is_its_outcome_and_a_dying_worker_only_takes_its_own_job():
    want = {i: i * i for i in range(8)} | {3: "ValueError", 5: "WorkerDied"}
    assert outcomes(workers=2) == want
    assert outcomes(workers=3, order=[7, 6, 5, 4, 3, 2, 1, 0]) == want


def test_a_dying_worker_is_survived_where_sigpipe_is_not_ignored():
    """A process in which a library took SIGPIPE back from Python's ignore (the ImGui Test
    Engine does, for its crash handler) was killed by the broken pipe a dying worker leaves
    the pool's threads, in about 3 of 4 runs of five pools; never since the pool's threads
    block it."""
    code = (
        "import signal\n"
        "signal.signal(signal.SIGPIPE, signal.SIG_DFL)\n"
        "from tests.core.test_batch import outcomes\n"
        "for _ in range(5):\n"
        "    assert outcomes(workers=2)[5] == 'WorkerDied'\n"
        "print('survived')\n"
    )
    try:
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("five pools with a dying worker did not end in 2 minutes")
    assert (r.returncode, r.stdout.strip()) == (0, "survived"), r.stderr[-2000:]


def test_order_must_name_every_job_once():
    with pytest.raises(ValueError):
        list(batch.run(square_or_fail, lambda i: (i,), 3, order=[0, 0, 1]))


def test_arguments_that_fail_are_that_jobs_outcome():
    def args(i):
        if i == 1:
            raise OSError("gone")
        return (i,)

    got = {o.index: (o.value, type(o.error).__name__ if o.error else None) for o in batch.run(square_or_fail, args, 3)}
    assert got == {0: (0, None), 1: (None, "OSError"), 2: (4, None)}


# --- seam compress DIR ------------------------------------------------------------------


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """The BVH and ASE fixtures in a folder (one in a subfolder), a TRC the folder's scan
    leaves out, and one BVH cut off in the middle: what a person's archive looks like."""
    d = tmp_path_factory.mktemp("archive")
    for p in sorted((FIXTURES / "bvh").glob("*.bvh")):
        shutil.copy(p, d / p.name)
    (d / "sub").mkdir()
    shutil.copy(FIXTURES / "ase" / "biped.ase", d / "sub" / "biped.ase")
    shutil.copy(FIXTURES / "trc" / "walk_mm.trc", d / "walk_mm.trc")
    (d / "cut.bvh").write_bytes((FIXTURES / "bvh" / "sine.bvh").read_bytes()[:3000])
    return d


def written(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*.seamz"))}


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        yield c.scheduler_address


def compressed(folder: Path, out: Path, *how) -> tuple[dict[str, bytes], subprocess.CompletedProcess]:
    r = seam("compress", folder, "-o", out, *how)
    return written(out), r


def test_compress_a_folder_the_same_whatever_runs_it(folder, tmp_path, cluster):
    one, r1 = compressed(folder, tmp_path / "w1", "--workers", "1")
    two, r2 = compressed(folder, tmp_path / "w2", "--workers", "2")
    dask, r3 = compressed(folder, tmp_path / "dask", "--dask", cluster)
    names = sorted(p.name.replace(".bvh", ".seamz") for p in (FIXTURES / "bvh").glob("*.bvh")) + ["sub/biped.seamz"]
    assert sorted(one) == sorted(names)  # every good file written, under its relative path
    assert one == two == dask  # byte for byte
    for r, how in ((r1, "this process"), (r2, "2 worker processes"), (r3, f"the Dask cluster at {cluster}")):
        assert r.returncode == 1  # one file failed
        (err,) = r.stderr.strip().splitlines()  # one line, naming the broken file and its line
        assert err.startswith(f"seam: {folder / 'cut.bvh'}:") and "truncated" in err
        assert (
            f"{len(names)} of {len(names) + 1} files compressed in " in r.stdout
            and f" s by {how}; 1 failed" in r.stdout
        )


def test_compress_without_dask_imports_none_of_it(folder, tmp_path):
    code = (
        "import sys; from app.cli import main; "
        f"main(['compress', {str(folder / 'sine.bvh')!r}, {str(folder / 'orders.bvh')!r}, '-o', "
        f"{str(tmp_path / 'o')!r}, '--workers', '2']); "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))"
    )
    try:
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("five pools with a dying worker did not end in 2 minutes")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "[]"
    assert len(written(tmp_path / "o")) == 2


def test_bad_batch_options_are_one_line(folder, tmp_path):
    r = seam("compress", folder, "-o", tmp_path / "o", "--workers", "0")
    assert r.returncode == 2 and r.stderr.strip() == "seam: --workers must be 1 or more, got 0"
    r = seam("compress", folder, "-o", tmp_path / "o", "--workers", "2", "--dask", "tcp://x:1")
    assert r.returncode == 2 and "not allowed with argument" in r.stderr
    empty = tmp_path / "empty"
    empty.mkdir()
    r = seam("compress", empty, "-o", tmp_path / "o")
    assert r.returncode == 1 and r.stderr.strip() == f"seam: {empty}: no BVH or ASE file in this folder"


def test_an_unreachable_cluster_is_one_line(folder, tmp_path, capsys, monkeypatch):
    from app import cli

    monkeypatch.setattr(batch, "CONNECT_TIMEOUT", "1s")
    assert cli.main(["compress", str(folder), "-o", str(tmp_path / "o"), "--dask", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seam: cannot reach the Dask scheduler at tcp://127.0.0.1:9")


def test_without_the_dask_package_dask_is_one_line(folder, tmp_path, capsys, monkeypatch):
    from app import cli

    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    assert cli.main(["compress", str(folder), "-o", str(tmp_path / "o"), "--dask", "tcp://127.0.0.1:9"]) == 2
    assert capsys.readouterr().err.strip() == "seam: --dask needs dask.distributed: pip install 'seam[dask]'"


# --- seam index DIR ---------------------------------------------------------------------


def same_database(a: database.Database, b: database.Database) -> None:
    assert a.groups.keys() == b.groups.keys() and a.notes == b.notes and a.n_files == b.n_files
    for k, g in a.groups.items():
        h = b.groups[k]
        assert [(e.name, e.source, e.start, e.n) for e in g.entries] == [
            (e.name, e.source, e.start, e.n) for e in h.entries
        ]
        for attr in ("rotations", "translations", "positions", "contacts", "heading"):
            np.testing.assert_array_equal(getattr(g, attr), getattr(h, attr))
        np.testing.assert_array_equal(g.features["out"], h.features["out"])


def cache_contents(cache: Path) -> dict[str, dict[str, np.ndarray]]:
    out = {}
    for p in sorted(cache.glob("*.npz")):
        with np.load(p, allow_pickle=False) as z:
            out[p.name] = {k: z[k] for k in z.files}
    return out


def test_index_the_same_whatever_reads_it(folder, tmp_path, cluster):
    dbs, caches = [], []
    for k, how in enumerate(({"workers": 1}, {"workers": 2}, {"dask": cluster})):
        cache = tmp_path / f"cache{k}"
        dbs.append(database.build([folder], cache_dir=cache, **how))
        caches.append(cache_contents(cache))
    same_database(dbs[0], dbs[1])
    same_database(dbs[0], dbs[2])
    assert any("cut.bvh" in n and "truncated" in n for n in dbs[0].notes)  # reported, the rest read
    assert dbs[0].n_files == 7 and len(caches[0]) == 7
    for other in caches[1:]:  # one plain .npz per file, named by its content: the same files, the same arrays
        assert other.keys() == caches[0].keys()
        for name, arrays in caches[0].items():
            assert other[name].keys() == arrays.keys()
            for key, v in arrays.items():
                np.testing.assert_array_equal(other[name][key], v)
    again = database.build([folder], cache_dir=tmp_path / "cache1", workers=2)  # all from the cache now
    assert again.from_cache == 7
    same_database(dbs[0], again)


def test_seam_index_with_workers(folder, tmp_path):
    r = seam("index", folder, "--cache", tmp_path / "c", "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    rep = __import__("json").loads(r.stdout)
    assert rep["files"] == 7 and rep["from_cache"] == 0 and any("cut.bvh" in n for n in rep["notes"])


def test_corpus_compress_same_bytes_with_two_workers(tmp_path):
    src = tmp_path / "corpus"
    src.mkdir()
    for name in ("bvhio_example.bvh", "fairmotion_sinusoidal.bvh", "fairmotion_pfnn_hierarchy.bvh", "dme_example.bvh"):
        os.symlink(data_file("bvh", name), src / name)  # read where it is, never copied
    one, r1 = compressed(src, tmp_path / "w1", "--workers", "1")
    two, r2 = compressed(src, tmp_path / "w2", "--workers", "2")
    assert r1.returncode == r2.returncode == 0, r1.stderr + r2.stderr
    assert len(one) == 4 and one == two
