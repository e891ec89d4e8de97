"""`seam index`: build or refresh the motion database of a folder (core.transition.database),
cached for the transition commands."""

from __future__ import annotations

import argparse
import json

from app.cli.common import COMMANDS, _batch_args, _fail, _open_db, _workers


def cmd_index(argv) -> int:
    import time

    p = argparse.ArgumentParser(prog="seam index", description=COMMANDS["index"])
    p.add_argument("folder", metavar="DIR")
    p.add_argument("--cache", metavar="DIR", help="where the cache goes (default: $XDG_CACHE_HOME/seam/db)")
    p.add_argument("--no-mirror", action="store_true", help="do not add the mirror image of each clip")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    _batch_args(p)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    args.db = args.folder
    args.workers_n = _workers(args)
    if args.workers_n is None:
        return 2
    t0 = time.perf_counter()
    db, problem = _open_db(args)
    if db is None:
        _fail(problem)
        return 1
    dt = time.perf_counter() - t0
    from core.transition.database import default_cache_dir

    groups = [
        {
            "joints": g.skeleton.n_joints,
            "root": g.skeleton.names[0],
            "clips": g.n_clips,
            "mirrored": g.symmetry is not None,
            "frames": g.n_frames,
            "fps": g.fps,
        }
        for g in db.groups.values()
    ]
    report = {
        "folder": args.folder,
        "files": db.n_files,
        "from_cache": db.from_cache,
        "frames": db.n_frames,
        "seconds": round(dt, 3),
        "cache": str(args.cache or default_cache_dir()),
        "groups": groups,
        "notes": db.notes,
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(
            f"{args.folder}: {db.n_files} files ({db.from_cache} from the cache), {db.n_frames} frames "
            f"in {len(groups)} skeleton group(s), {dt:.2f} s; cache {report['cache']}"
        )
        for g in groups:
            print(
                f"  {g['joints']:>3} joints ({g['root']}...): {g['clips']} clips"
                f"{' with mirrors' if g['mirrored'] else ''}, {g['frames']} frames at {g['fps']:g} fps"
            )
        for n in db.notes:
            print(f"  note: {n}")
    return 0
