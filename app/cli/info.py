"""`seam info` (what a capture file holds; with --parts, its humanoid body-part map) and
`seam convert` (a clip to BVH, or its world positions to .npy / .csv)."""

from __future__ import annotations

import argparse
import json
import os

from app.cli.common import COMMANDS, _fail


def _info_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="seam info", description=COMMANDS["info"])
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true", help="one JSON object per file, in a list")
    p.add_argument(
        "--parts",
        action="store_true",
        help="also the humanoid body-part map found (VRM bone, joint, found by name, structure or map) "
        "and the rig family",
    )
    p.add_argument(
        "--map",
        metavar="FILE",
        help="a map of rig joint -> bone (JSON or TOML, the top level or a [parts] table) that wins "
        "over the names; implies --parts",
    )
    return p


def _fmt_parts(d: dict) -> str:
    lines = [f"  family     {d['family']}"]
    how = d["parts_how"]
    counts = ", ".join(f"{n} by {k}" for k in ("name", "structure", "map") if (n := sum(v == k for v in how.values())))
    lines.append(f"  parts      {len(d['parts'])} bones ({counts})")
    width = max(len(b) for b in d["parts"])
    jwidth = max(len(j) for j in d["parts"].values())
    lines.append(f"    {'bone':<{width}}  {'joint':<{jwidth}}  how")
    lines += [f"    {b:<{width}}  {j:<{jwidth}}  {how[b]}" for b, j in d["parts"].items()]
    return "\n".join(lines)


def _parts_of(motion, path: str, override: dict[str, str] | None) -> tuple[dict, str | None]:
    """The 'family', 'parts' and 'parts_how' entries of a file's info, or why there are none."""
    from core import parts
    from core.clip import Markers

    if isinstance(motion, Markers):
        what = f"a {motion.format.upper()} file has markers, not a skeleton: no body-part map"
        return {"family": None, "parts": None, "parts_how": None}, f"{path}: {what}"
    d: dict = {"family": parts.family(motion.skeleton), "parts": None, "parts_how": None}
    try:
        found = parts.of_clip(motion, override)
    except parts.PartsError as e:
        return d, f"{path}: {e}"
    rows = found.table()
    d["parts"] = {b: j for b, j, _ in rows}
    d["parts_how"] = {b: h for b, _, h in rows}
    return d, None


def _fmt_info(d: dict) -> str:
    orders = ", ".join(f"{o} x{n}" for o, n in sorted(d["rotation_orders"].items())) or "-"
    lines = [
        f"{d['file']}",
        f"  format     {d['format']}",
        f"  joints     {d['joints']}"
        + (
            f" ({d['joints_with_channels']} with channels, {d['end_sites']} end sites)"
            if "end_sites" in d
            else " markers"
        ),
        f"  frames     {d['frames']}",
        f"  fps        {d['fps']:g}" + (f" (frame time {d['frame_time']:.9g} s)" if d["fps"] != d["fps_exact"] else ""),
        f"  duration   {d['duration_s']:.3f} s",
        f"  unit       {d['unit']} ({d['cm_per_unit']:g} cm per unit)",
        f"  height     {d['height_units']:.2f} units = {d['height_cm']:.1f} cm",
        f"  rotations  {orders}",
    ]
    if "motion_root" in d:
        r = d["motion_root"]
        lines.append(f"  body       {r['name']} (joint {r['joint']}): {r['reason']}")
    lines += [f"  note       {n}" for n in d["notes"]]
    return "\n".join(lines)


def cmd_info(argv) -> int:
    from core import io
    from core.info import describe

    args = _info_parser().parse_args(argv)
    override = None
    if args.map is not None:
        from core import parts

        try:
            override = parts.load_map(args.map)
        except parts.PartsError as e:
            _fail(str(e))
            return 1
    want_parts = args.parts or args.map is not None
    out, status = [], 0
    for path in args.files:
        try:
            motion = io.load(path)
        except io.FormatError as e:
            _fail(str(e))
            status = 1
            continue
        d = describe(motion)
        why_not = None
        if want_parts:
            found, why_not = _parts_of(motion, path, override)
            d.update(found)
        out.append(d)
        if not args.json:
            print(_fmt_info(d))
            if d.get("parts"):
                print(_fmt_parts(d))
            elif want_parts and d.get("family"):
                print(f"  family     {d['family']}")
        if why_not:
            _fail(why_not)
            status = 1
    if args.json:
        print(json.dumps(out, indent=2))
    return status


def _convert_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seam convert",
        description=COMMANDS["convert"],
        epilog=".npy: float64 array (frames, joints, 3) of world positions in the file's units, "
        "joints in file order with End Sites. .csv: one row per frame, "
        "frame,time,<joint>.x,<joint>.y,<joint>.z,...",
    )
    p.add_argument("input", metavar="IN")
    p.add_argument("output", metavar="OUT", help="ends in .bvh, .npy or .csv")
    return p


def cmd_convert(argv) -> int:
    from core import io
    from core.clip import Markers
    from core.io import positions

    args = _convert_parser().parse_args(argv)
    ext = os.path.splitext(args.output)[1].lower()
    if ext not in (".bvh", ".npy", ".csv"):
        _fail(f"{args.output}: OUT must end in .bvh, .npy or .csv")
        return 2
    if os.path.abspath(args.output) == os.path.abspath(args.input):
        _fail(f"{args.output}: refusing to write over the input")
        return 2
    try:
        motion = io.load(args.input)
    except io.FormatError as e:
        _fail(str(e))
        return 1
    try:
        if ext == ".bvh":
            if isinstance(motion, Markers):
                _fail(
                    f"{args.input}: a {motion.format.upper()} file has markers, not a skeleton, so no BVH: "
                    "convert it to .npy or .csv"
                )
                return 1
            io.save(motion, args.output)
        elif ext == ".npy":
            positions.save_npy(motion, args.output)
        else:
            positions.save_csv(motion, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    print(
        f"{args.input} -> {args.output}: {motion.n_frames} frames, {motion.n_joints} "
        f"{'markers' if isinstance(motion, Markers) else 'joints'}"
    )
    return 0
