"""`seam footslide`: how far the feet of clips slide while planted (core.footslide)."""

from __future__ import annotations

import argparse
import json

from app.cli.common import COMMANDS, skeleton_clips


def cmd_footslide(argv) -> int:
    from core import contact
    from core.footslide import foot_slide

    p = argparse.ArgumentParser(prog="seam footslide", description=COMMANDS["footslide"])
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true")
    p.add_argument("--worst", type=int, default=3, help="how many of the worst contacts to list")
    args = p.parse_args(argv)
    rows: list = []
    failed: list = []
    for path, clip in skeleton_clips(args.files, "{path}: markers have no feet to find (a {format} file)", failed):
        c = contact.detect(clip)
        rep = foot_slide(clip, c)
        row = {
            "file": path,
            **rep.summary(),
            "worst_contacts": [
                {"joint": w.name, "start": w.start, "stop": w.stop, "cm": w.travel_cm} for w in rep.worst(args.worst)
            ],
        }
        rows.append(row)
        if not args.json:
            print(
                f"{path}: {row['contacts']} contacts over {row['contact_frames']} contact-frames, "
                f"{row['total_cm']:.2f} cm slid, {row['cm_per_contact_frame']:.4f} cm per contact-frame, "
                f"skating {row['skating_cm_s']:.3f} cm/s"
            )
            for w in row["worst_contacts"]:
                print(f"  {w['joint']:<24} frames {w['start']}-{w['stop'] - 1}: {w['cm']:.2f} cm")
    if args.json:
        print(json.dumps(rows, indent=2))
    return 1 if failed else 0
