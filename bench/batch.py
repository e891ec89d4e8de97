"""Batch work over a folder: `seam compress DIR` and `seam index DIR` in one process, in
worker processes, and on a Dask LocalCluster this script starts, with their wall times and
whether the outputs are the same bytes as one process writes.

    .venv/bin/python bench/batch.py [DIR] [--runs 3] [--workers 1 2] [--dask-workers 2]

DIR defaults to the corpus' bvh/ folder. Every figure is the wall time of the whole `seam`
command as a person runs it (process start, reading, compressing, writing), median of
--runs runs, each into a fresh output folder (a fresh cache for index). Two Dask rows: the
cluster's workers as Dask starts them (its nanny sets MALLOC_TRIM_THRESHOLD_=65536, so
freed memory goes back to the kernel at once and is faulted in again), and the same workers
tuned as `seam` tunes its own processes (app.allocator, run on each worker once). On a
shared machine the times move with whatever else runs: the table says how many cores
this process may use, and the byte check does not depend on it.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core.batch import default_workers  # noqa: E402

DATA = ROOT.parent / "shared" / "data"


def seam(*args) -> float:
    t = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "app.cli", *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        raise SystemExit(f"seam {' '.join(map(str, args))} failed:\n{r.stderr}")
    return dt


def outputs(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*.seamz"))}


def index_contents(cache: Path) -> dict[str, dict]:
    import numpy as np

    out = {}
    for p in sorted(cache.glob("*.npz")):
        with np.load(p, allow_pickle=False) as z:
            out[p.name] = {k: z[k].tobytes() + str(z[k].dtype).encode() for k in z.files}
    return out


def measure(src: Path, tmp: Path, label: str, how: list[str], runs: int, reference: dict | None):
    rows = []
    for command in ("compress", "index"):
        times, same = [], True
        for r in range(runs):
            out = tmp / f"{command}-{label}-{r}"
            if command == "compress":
                times.append(seam("compress", src, "-o", out, *how))
                got = outputs(out)
            else:
                times.append(seam("index", src, "--cache", out, *how))
                got = index_contents(out)
            if reference is not None and command in reference:
                same &= got == reference[command]
            elif reference is not None:
                reference[command] = got
        rows.append((command, label, times, same, len(got)))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", nargs="?", default=str(DATA / "bvh"))
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--dask-workers", type=int, default=2, help="worker processes of the LocalCluster (1 thread each)")
    args = ap.parse_args()
    src = Path(args.folder)
    if not src.is_dir():
        raise SystemExit(f"{src}: no such folder")
    reference: dict = {}
    rows = []
    with tempfile.TemporaryDirectory(prefix="seam-batch-") as t:
        tmp = Path(t)
        for w in args.workers:
            rows += measure(src, tmp, f"--workers {w}", ["--workers", str(w)], args.runs, reference)
        from distributed import Client, LocalCluster

        from app.allocator import reuse_freed_memory

        with (
            LocalCluster(
                n_workers=args.dask_workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            client.run(lambda: __import__("core.codec"))  # workers import Seam once, before the clock
            label = f"--dask ({args.dask_workers} workers)"
            rows += measure(src, tmp, label, ["--dask", cluster.scheduler_address], args.runs, reference)
            client.run(reuse_freed_memory)
            rows += measure(src, tmp, label + ", tuned", ["--dask", cluster.scheduler_address], args.runs, reference)

    files = len(reference["compress"])
    print(f"{src}: {files} clips; {default_workers()} cores for this process; median of {args.runs} runs\n")
    base = {c: statistics.median(ts) for c, label, ts, _, _ in rows if label == f"--workers {args.workers[0]}"}
    head = f"{'command':<9} {'how':<30} {'median s':>9} {'min s':>7} {'speed-up':>9}  same as one process"
    print(head)
    print("-" * len(head))
    for command, label, times, same, n in rows:
        med = statistics.median(times)
        print(
            f"{command:<9} {label:<30} {med:>9.2f} {min(times):>7.2f} {base[command] / med:>8.2f}x  "
            f"{'yes' if same else 'NO'} ({n} {'files' if command == 'compress' else 'cache files'})"
        )


if __name__ == "__main__":
    main()
