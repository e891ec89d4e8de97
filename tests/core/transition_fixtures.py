"""Clips the transition tests are made of: the project's own demo phrases, written as BVH."""

from __future__ import annotations

from pathlib import Path

from core import demo
from core.io import bvh, load

CHAIN_BVH = """HIERARCHY
ROOT base
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT tip
\t{
\t\tOFFSET 0 10 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 5 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.0166667
0 90 0 0 0 0 0 0 0
1 90 0 0 0 0 0 5 0
2 90 0 0 0 0 0 10 0
"""


def write_demo_folder(folder: Path) -> list[Path]:
    """The two demo phrases as BVH files in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for d in demo.demos():
        p = folder / f"{d.clip.name}.bvh"
        bvh.write(d.clip, p)
        out.append(p)
    return out


def demo_clips(folder: Path):
    """The demo phrases as read back from their BVH files (what a user's files are)."""
    return [load(p) for p in sorted(folder.glob("demo_*.bvh"))]
