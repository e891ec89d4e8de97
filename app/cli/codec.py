"""`seam compress`, `seam decompress` and `seam codec-stats`: the .seamz codecs (core.codec)
on files, in worker processes or on a Dask cluster (core.batch)."""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np

from app.allocator import reuse_freed_memory
from app.cli.common import COMMANDS, _at, _bar, _batch_args, _fail, _workers, skeleton_clips


def _codec_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--codec", choices=("seam", "seed"), default="seam")
    p.add_argument(
        "--max-error-cm",
        type=float,
        default=0.01,
        metavar="E",
        help="the Seam codec's bound on the error of every joint at every frame (default 0.01)",
    )
    p.add_argument(
        "--shell-cm",
        type=float,
        default=3.0,
        metavar="D",
        help="distance of the virtual vertices the error is measured on (default 3)",
    )


def _problem(path, error: BaseException) -> str:
    """One line for a file whose job failed."""
    from core import io
    from core.batch import WorkerDied

    if isinstance(error, io.FormatError):
        return str(error)
    if isinstance(error, WorkerDied):
        return f"{path}: {error}"
    if isinstance(error, MemoryError):
        return f"{path}: too large to work on in memory"
    return f"{path}: failed ({type(error).__name__}: {error}): a bug in Seam, not in the file; please report it"


def _size(path) -> int:
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


CLIP_EXTENSIONS = (".bvh", ".ase")  # what a folder given to compress contributes


def _compress_jobs(inputs: list[str], output: str) -> tuple[list[tuple[str, str]], list[str]]:
    """(input, output path) for every file to compress, and the problems found on the way.
    A folder gives its BVH and ASE files (recursively), written under OUT by their paths
    relative to it."""
    from core import io

    named: list[tuple[str, str]] = []
    problems = []
    for path in inputs:
        if os.path.isdir(path):
            found = io.capture_files(path, CLIP_EXTENSIONS)
            if not found:
                problems.append(f"{path}: no BVH or ASE file in this folder")
            named += [(str(f), os.path.relpath(f, path)) for f in found]
        else:
            named.append((path, os.path.basename(path)))
    many = len(named) > 1 or os.path.isdir(output) or any(os.path.isdir(p) for p in inputs)
    jobs: list[tuple[str, str]] = []
    taken: dict[str, str] = {}  # output -> the input written there
    for path, rel in named:
        out = os.path.join(output, os.path.splitext(rel)[0] + ".seamz") if many else output
        if out in taken:
            problems.append(f"{path}: {taken[out]} is written to {out} too; compress them into separate folders")
            continue
        taken[out] = path
        jobs.append((path, out))
    return jobs, problems


def cmd_compress(argv) -> int:
    import time

    from core import batch, codec, io

    p = argparse.ArgumentParser(prog="seam compress", description=COMMANDS["compress"])
    p.add_argument("inputs", nargs="+", metavar="IN", help="capture files, or folders (their BVH and ASE files)")
    p.add_argument(
        "-o", "--output", required=True, metavar="OUT", help="a .seamz file for one input, a folder for several"
    )
    _codec_args(p)
    _batch_args(p)
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    args = p.parse_args(argv)
    workers = _workers(args)
    if workers is None:
        return 2
    jobs, problems = _compress_jobs(args.inputs, args.output)
    for line in problems:
        _fail(line)
    if not jobs:
        return 1
    n = len(jobs)
    workers = min(workers, n)
    settings = (args.codec, args.max_error_cm, args.shell_cm)
    bar = _bar(n, "file", args.progress)
    done = failed = 0

    def job(i: int) -> tuple:
        path = jobs[i][0]
        return (io.read_bytes(path), path, *settings)

    def within(i: int, fraction: float) -> None:  # a long file, compressed in this process
        _at(bar, done + fraction, os.path.basename(jobs[i][0]))

    # in parallel, the largest files first: no worker is left with a long one at the end
    order = sorted(range(n), key=lambda i: -_size(jobs[i][0])) if workers > 1 or args.dask else None
    t0 = time.perf_counter()
    try:
        for o in batch.run(codec.compress_file, job, n, workers, args.dask, reuse_freed_memory, within, order):
            path, out = jobs[o.index]
            done += 1
            _at(bar, done, os.path.basename(path))
            if o.error is not None:  # not o.ok
                bar.write(f"seam: {_problem(path, o.error)}", file=sys.stderr)
                failed += 1
                continue
            data, size = o.value
            try:
                if os.path.dirname(out):
                    os.makedirs(os.path.dirname(out), exist_ok=True)
                codec.container.save(out, data)
            except OSError as e:
                bar.write(f"seam: {out}: cannot write: {e.strerror or e}", file=sys.stderr)
                failed += 1
                continue
            if bar.disable:
                print(
                    f"{path} -> {out}: {len(data)} bytes, {size.ratio:.2f}:1, "
                    f"{size.bits_per_joint_sample:.2f} bits per joint-sample"
                )
    except batch.NoCluster as e:
        bar.close()
        _fail(str(e))
        return 2
    bar.close()
    if n > 1:
        dt = time.perf_counter() - t0
        print(
            f"{n - failed} of {n} files compressed in {dt:.2f} s by {batch.how(workers, args.dask)}"
            + (f"; {failed} failed" if failed else "")
        )
    return 1 if failed or problems else 0


def cmd_decompress(argv) -> int:
    from core import io
    from core.codec import container

    p = argparse.ArgumentParser(prog="seam decompress", description=COMMANDS["decompress"])
    p.add_argument("input", metavar="IN.seamz")
    p.add_argument("-o", "--output", required=True, metavar="OUT.bvh")
    p.add_argument("--ik", action="store_true", help="repair foot slide: feet back to where they were planted")
    p.add_argument(
        "--ik-targets",
        choices=("stored", "spline"),
        default="stored",
        help="stored: the planted positions in the file (default); spline: the thesis' "
        "cubic spline through the feet at the kept frames",
    )
    args = p.parse_args(argv)
    if not args.output.lower().endswith(".bvh"):
        _fail(f"{args.output}: OUT must end in .bvh")
        return 2
    try:
        packed = container.load(args.input)
        clip = packed.clip()
    except io.FormatError as e:
        _fail(str(e))
        return 1
    if args.ik:
        from core import ik
        from core.codec import seed

        kept = seed.kept_frames(clip.n_frames) if packed.codec == "seed" else None
        clip, reached = ik.repair(clip, packed.plants, kept, args.ik_targets)
        if reached:
            print(
                f"IK: {len(reached)} joints locked, {100 * np.mean(list(reached.values())):.1f}% "
                f"of their contact frames within 0.1 mm"
            )
    try:
        io.save(clip, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    print(f"{args.input} -> {args.output}: {clip.n_frames} frames, {clip.n_joints} joints")
    return 0


def cmd_codec_stats(argv) -> int:
    from core import io
    from core.codec.stats import STAT_COLUMNS, format_table, measure

    p = argparse.ArgumentParser(prog="seam codec-stats", description=COMMANDS["codec-stats"])
    p.add_argument("files", nargs="+", metavar="FILE")
    _codec_args(p)
    p.add_argument("--runs", type=int, default=3, help="runs for the speed figures (medians)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rows: list = []
    failed: list = []
    # marker files refused as seam compress refuses them
    for path, clip in skeleton_clips(
        args.files, "{path}: a {format} file has markers, no skeleton to compress", failed
    ):
        try:
            rows.append(measure(clip, args.codec, args.max_error_cm, args.shell_cm, runs=args.runs))
        except io.FormatError as e:
            _fail(str(e))
            failed.append(path)
    if args.json:
        print(json.dumps(rows, indent=2))
    elif rows:
        print(format_table(rows, STAT_COLUMNS))
    return 1 if failed else 0
