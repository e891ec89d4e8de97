"""Shared test helpers: where the real capture files are (../shared/data)."""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = (ROOT / ".." / "shared" / "data").resolve()


def corpus(folder: str, *suffixes: str) -> list[Path]:
    d = DATA / folder
    if not d.is_dir():
        return []
    return sorted(p for p in d.iterdir() if p.suffix.lower() in suffixes)


def require_data():
    if not DATA.is_dir():
        pytest.skip(f"the shared corpus is not at {DATA}")


BVH_FILES = corpus("bvh", ".bvh")
ASE_FILES = corpus("ase", ".ase")
TRC_FILES = corpus("trc", ".trc")
LAFAN_FILES = corpus("lafan1", ".bvh")


def ids(paths):
    return [p.name for p in paths]


def data_file(folder: str, name: str) -> Path:
    p = DATA / folder / name
    if not p.is_file():
        pytest.skip(f"{p} is not here")
    return p


def through_bvh(clip, folder: Path):
    """The clip written to a BVH in `folder` and read back."""
    from core.io import bvh, load
    out = Path(folder) / f"{clip.name or 'clip'}.again.bvh"
    bvh.write(clip, out)
    return load(out)
