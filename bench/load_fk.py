"""Load and FK speed on the corpus BVHs and on a 100,000-frame file, against the Python
BVH libraries people use (bvhio, bvh), in the same process.

    python bench/load_fk.py [--runs 5] [--lib-runs 5] [--frames 100000]

Prints one table row per file: medians of --runs runs. 'load' is bytes on disk to a Clip
(parsing, Euler to quaternions, unit guess); FK is world rotations and positions of every
joint (End Sites included) at every frame. Peak memory is tracemalloc's peak over load+FK,
against the float64 arrays of the clip (rotations + translations).
"""

from __future__ import annotations

import argparse
import gc
import os
import statistics
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from app.allocator import reuse_freed_memory  # noqa: E402
from core import fk  # noqa: E402
from core.io import bvh as seam_bvh  # noqa: E402

DATA = ROOT.parent / "shared" / "data"


def median_time(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        gc.collect()
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


# --- the libraries, used the way their documentation shows --------------------------------


def bvhio_load_fk(path):
    import bvhio

    root = bvhio.readAsHierarchy(str(path))
    joints = [j for j, _, _ in root.layout()]
    frames = root.getKeyframeRange()[1] + 1
    out = np.empty((frames, len(joints), 3))
    for f in range(frames):
        root.loadPose(f)
        for k, j in enumerate(joints):
            p = j.PositionWorld
            out[f, k] = (p.x, p.y, p.z)
    return out


def _axis(axis: str, deg: float) -> np.ndarray:
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    if axis == "X":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "Y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def bvh_load_fk(path):
    """The `bvh` package parses; it has no FK, so this is the per-frame loop its users write."""
    from bvh import Bvh

    with open(path) as f:
        mocap = Bvh(f.read())
    names = mocap.get_joints_names()
    index = {n: i for i, n in enumerate(names)}
    parents = [index.get(mocap.joint_parent(n).name) if mocap.joint_parent(n) else -1 for n in names]
    offsets = [np.array(mocap.joint_offset(n)) for n in names]
    chans = [mocap.joint_channels(n) for n in names]
    starts = np.cumsum([0] + [len(c) for c in chans])
    frames = np.array(mocap.frames, dtype=float)
    out = np.empty((len(frames), len(names), 3))
    for f, row in enumerate(frames):
        rots, poss = [], []
        for j, cs in enumerate(chans):
            r = np.eye(3)
            t = offsets[j].copy()
            for k, c in enumerate(cs):
                v = row[starts[j] + k]
                if c.endswith("position"):
                    t["XYZ".index(c[0])] = v
                else:
                    r = r @ _axis(c[0], v)
            p = parents[j]
            if p < 0:
                rots.append(r)
                poss.append(t)
            else:
                rots.append(rots[p] @ r)
                poss.append(poss[p] + rots[p] @ t)
        out[f] = poss
    return out


LIBS = {"bvhio": bvhio_load_fk, "bvh": bvh_load_fk}
LIB_TIMEOUT = 900.0  # seconds for one library run; beyond it the run is stopped and said so
LONG_RUN = 60.0  # a library run this long is not repeated (its median would take hours)


def _lib_child(name, path, runs, conn):
    try:
        times = []
        for _ in range(runs):
            t = time.perf_counter()
            LIBS[name](path)
            times.append(time.perf_counter() - t)
            if times[-1] > LONG_RUN:
                break
        conn.send(("ok", times))
    except Exception as e:  # a library that cannot read a file says so in the table
        conn.send(("fails", f"{type(e).__name__}: {e}"[:80]))


def lib_time(name, path, runs):
    """Median seconds of `runs` runs of a library in a child process (with a time limit),
    the number of runs made, or why there is no figure."""
    import multiprocessing as mp

    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_lib_child, args=(name, path, runs, child))
    proc.start()
    # the first run may take up to LIB_TIMEOUT, each further one about as long as the first
    if parent.poll(LIB_TIMEOUT + (runs - 1) * LONG_RUN):
        status, value = parent.recv()
        proc.join()
        if status == "ok":
            return statistics.median(value), len(value)
        return f"fails ({value})", 0
    proc.kill()
    proc.join()
    return f"> {LIB_TIMEOUT:.0f} s (stopped)", 0


def make_big(frames: int, folder: str) -> Path:
    """fairmotion_01_01.bvh with its motion rows repeated to `frames` rows."""
    src = (DATA / "bvh" / "fairmotion_01_01.bvh").read_bytes()
    head_end = src.index(b"Frames:")
    body_start = src.index(b"\n", src.index(b"Frame Time")) + 1
    rows = src[body_start:].rstrip(b"\n").split(b"\n")
    rows = (rows * (frames // len(rows) + 1))[:frames]
    path = Path(folder) / f"fairmotion_01_01_x{frames}.bvh"
    path.write_bytes(src[:head_end] + b"Frames: %d\nFrame Time: .0083333\n" % frames + b"\n".join(rows) + b"\n")
    return path


def measure(path: Path, runs: int, lib_runs: int, libs: bool):
    size = path.stat().st_size
    clip = seam_bvh.read(path)
    F, J = clip.n_frames, clip.n_joints
    t_load = median_time(lambda: seam_bvh.read(path), runs)
    t_fk = median_time(lambda: fk.world(clip), runs)
    t_frame = median_time(lambda: [fk.frame(clip, f) for f in range(0, F, max(1, F // 50))], runs) / len(
        range(0, F, max(1, F // 50))
    )
    arrays = clip.rotations.nbytes + clip.translations.nbytes
    clip = None  # let it go before measuring peak memory
    gc.collect()
    tracemalloc.start()
    c = seam_bvh.read(path)
    w = fk.world(c)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    del c, w
    row = {
        "file": path.name,
        "MB": size / 1e6,
        "frames": F,
        "joints": J,
        "load MB/s": size / t_load / 1e6,
        "FK Mjf/s": F * J / t_fk / 1e6,
        "frame us": t_frame * 1e6,
        "peak MB": peak / 1e6,
        "peak/arrays": peak / arrays,
        "seam s": t_load + t_fk,
    }
    if libs:
        stopped = []
        for name in LIBS:
            value, n = lib_time(name, path, lib_runs)
            row[f"{name} s"] = value
            row[f"{name} runs"] = n
            if isinstance(value, str) and value.startswith(">"):
                stopped.append(LIB_TIMEOUT)
        best = [v for k, v in row.items() if k in ("bvhio s", "bvh s") and isinstance(v, float)] + stopped
        row["x fastest lib"] = min(best) / row["seam s"] if best else float("nan")
    return row


def print_table(rows):
    cols = list(rows[0].keys())
    for r in rows:
        cols += [k for k in r if k not in cols]
    fmt = lambda v: (
        f"{v:.3g}" if isinstance(v, float) and abs(v) < 100 else (f"{v:.0f}" if isinstance(v, float) else str(v))
    )
    print("| " + " | ".join(cols) + " |")
    print("|" + "---|" * len(cols))
    for r in rows:
        print("| " + " | ".join(fmt(r.get(c, "")) for c in cols) + " |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--lib-runs", type=int, default=5)
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--no-libs", action="store_true")
    ap.add_argument("--only-big", action="store_true")
    args = ap.parse_args()
    reuse_freed_memory()  # as the `seam` command does
    import bvhio  # noqa: F401  (fail early when the bench extra is missing)

    rows = []
    if not args.only_big:
        for path in sorted((DATA / "bvh").glob("*.bvh")):
            rows.append(measure(path, args.runs, args.lib_runs, not args.no_libs))
            print(f"  {path.name} done", file=sys.stderr)
    with tempfile.TemporaryDirectory() as tmp:
        big = make_big(args.frames, tmp)
        rows.append(measure(big, args.runs, args.lib_runs, not args.no_libs))
    print(f"runs: {args.runs} (libraries {args.lib_runs}); medians; numpy {np.__version__}; {os.cpu_count()} cores")
    print_table(rows)
    big = rows[-1]
    print(
        "(a library run over 60 s is not repeated; one over 900 s is stopped, and the ratio "
        "then counts it as 900 s: a lower bound)"
    )
    print()
    print(
        f"targets on {big['file']}: load {big['load MB/s']:.0f} MB/s (>= 100); "
        f"FK {big['FK Mjf/s']:.1f} M joint-frames/s (>= 10); peak {big['peak/arrays']:.2f}x the "
        f"clip's arrays (<= 3)"
        + (
            f"; load+FK {big['x fastest lib']:.0f}x faster than the fastest library (>= 10)"
            if "x fastest lib" in big
            else ""
        )
    )


if __name__ == "__main__":
    main()
