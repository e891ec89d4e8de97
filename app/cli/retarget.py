"""`seam retarget`: a clip's motion onto another rig's skeleton, by body-part directions."""

from __future__ import annotations

import argparse
import json
import os

from app.cli.common import COMMANDS, _fail, _load_clip


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seam retarget",
        description=COMMANDS["retarget"],
        epilog="Each bone of RIG points where IN's bone of the same body part points (the two rest "
        "poses compared: a T-pose onto an A-pose comes out right); RIG's other joints keep their "
        "rest pose, unless IN has a joint of the same name under a parent of the same name. The "
        "hips travel as IN's, scaled by the ratio of leg lengths; the feet are put on the floor "
        "and IN's planted contacts held. `seam info --parts FILE` shows the map a rig gets.",
    )
    p.add_argument("input", metavar="IN", help="the clip whose motion is taken (BVH, ASE)")
    p.add_argument(
        "--to", required=True, metavar="RIG", help="a clip of the rig to put it on: only its skeleton is used"
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="the retargeted clip (.bvh)")
    p.add_argument("--map", metavar="FILE", help="IN's body-part map (JSON/TOML: joint = bone), over the one found")
    p.add_argument("--to-map", metavar="FILE", help="RIG's body-part map, over the one found")
    p.add_argument("--no-hold", action="store_true", help="leave the feet where the directions put them")
    p.add_argument("--json", action="store_true", help="report the map, the scale and the contact error as JSON")
    return p


def cmd_retarget(argv) -> int:
    from core import io, parts
    from core.retarget import retarget

    args = _parser().parse_args(argv)
    if os.path.splitext(args.output)[1].lower() != ".bvh":
        _fail(f"{args.output}: OUT must end in .bvh")
        return 2
    for given in (args.input, args.to):
        if os.path.exists(args.output) and os.path.samefile(args.output, given):
            _fail(f"{args.output}: refusing to write over an input")
            return 2
    try:
        src = _load_clip(args.input, "IN")
        rig = _load_clip(args.to, "RIG")
    except io.FormatError as e:
        _fail(str(e))
        return 1
    found = []
    for clip, path, map_file in ((src, args.input, args.map), (rig, args.to, args.to_map)):
        try:
            override = parts.load_map(map_file) if map_file else None
            found.append(parts.of_clip(clip, override))
        except parts.PartsError as e:
            _fail(str(e) if map_file and str(e).startswith(map_file) else f"{path}: {e}")
            return 1
    out, report = retarget(src, rig, found[0], found[1], hold_feet=not args.no_hold)
    try:
        io.save(out, args.output)
    except OSError as e:
        _fail(f"{args.output}: cannot write: {e.strerror or e}")
        return 1
    if args.json:
        print(json.dumps({"input": args.input, "rig": args.to, "output": args.output} | report.as_dict(), indent=2))
        return 0
    print(
        f"{args.input} -> {args.output}: {out.n_frames} frames on {args.to}'s rig "
        f"({len(report.parts)} bones mapped, scale {report.scale:.3f})"
    )
    print(
        f"  feet: floor offset {report.floor_offset_cm:+.1f} cm, planted slide {report.target_slide_cm_s:.2f} cm/s "
        f"(source {report.source_slide_cm_s:.2f}), contact error p95 {report.contact_error_cm:.2f} cm"
    )
    return 0
