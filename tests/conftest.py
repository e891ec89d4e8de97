"""Shared test helpers. Two tiers of data:

- fixtures the project makes itself: small files under tests/fixtures/ (written by
  tests/fixtures/make.py) and the demo phrases of core/demo.py, written as BVH on demand;
  every test that needs a file has these, so a fresh clone tests itself anywhere;
- the corpus of real capture files, $SEAM_CORPUS or ../shared/data: tests of it run when it
  is there and are skipped, with one line saying where it was looked for, when it is not.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("SEAM_CORPUS") or (ROOT / ".." / "shared" / "data")).resolve()
FIXTURES = ROOT / "tests" / "fixtures"
HAVE_CORPUS = DATA.is_dir()
NO_CORPUS = f"the corpus tests: no corpus at {DATA} (set SEAM_CORPUS=DIR)"


def corpus(folder: str, *suffixes: str) -> list[Path]:
    d = DATA / folder
    if not d.is_dir():
        return []
    return sorted(p for p in d.iterdir() if p.suffix.lower() in suffixes)


def fixtures(folder: str, *suffixes: str) -> list[Path]:
    d = FIXTURES / folder
    return sorted(p for p in d.iterdir() if p.suffix.lower() in suffixes)


BVH_FILES = corpus("bvh", ".bvh")
ASE_FILES = corpus("ase", ".ase")
TRC_FILES = corpus("trc", ".trc")
LAFAN_FILES = corpus("lafan1", ".bvh")
FIX_BVH = fixtures("bvh", ".bvh")
FIX_ASE = fixtures("ase", ".ase")
FIX_TRC = fixtures("trc", ".trc")


def ids(paths):
    return [p.name for p in paths]


def data_file(folder: str, name: str) -> Path:
    """A corpus file; the test is skipped where the corpus is not."""
    p = DATA / folder / name
    if not HAVE_CORPUS:
        pytest.skip(NO_CORPUS)  # one reason for all: -ra shows it as one line
    if not p.is_file():
        pytest.skip(f"{p} is not in the corpus")
    return p


def fixture_file(folder: str, name: str) -> Path:
    return FIXTURES / folder / name


_DEMO_DIR: list[Path] = []


def demo_file(name: str = "demo_step_touch") -> Path:
    """One of the demo phrases (demo_step_touch, demo_box_turn), written as BVH once per run."""
    if not _DEMO_DIR:
        from core import demo
        from core.io import bvh

        d = Path(tempfile.mkdtemp(prefix="seam-demo-"))
        for clip in (x.clip for x in demo.demos()):
            bvh.write(clip, d / f"{clip.name}.bvh")
        _DEMO_DIR.append(d)
    return _DEMO_DIR[0] / f"{name}.bvh"


def source(name: str) -> Path:
    """A file by where it comes from: 'fixture:bvh/sine.bvh', 'demo:demo_step_touch' (written
    by core/demo.py) or 'corpus:bvh/fairmotion_01_01.bvh' (skipped without the corpus)."""
    kind, _, rest = name.partition(":")
    if kind == "fixture":
        return FIXTURES / rest
    if kind == "demo":
        return demo_file(rest)
    folder, _, file = rest.partition("/")
    return data_file(folder, file)


def source_id(name: str) -> str:
    return name.split(":", 1)[1].split("/")[-1]


def through_bvh(clip, folder: Path):
    """The clip written to a BVH in `folder` and read back."""
    from core.io import bvh, load

    out = Path(folder) / f"{clip.name or 'clip'}.again.bvh"
    bvh.write(clip, out)
    return load(out)


def seam(*args, cache=None, timeout: float = 600):
    """`seam ARGS...` as a person runs it: a subprocess of this checkout's Python. `cache`:
    where the motion database's cache goes (XDG_CACHE_HOME), away from the user's."""
    env = dict(os.environ)
    if cache is not None:
        env["XDG_CACHE_HOME"] = str(cache)
    return subprocess.run(
        [sys.executable, "-m", "app.cli", *map(str, args)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def one_line(r, status: int) -> str:
    """The command failed with `status` and said why in one line, without a traceback."""
    assert r.returncode == status, (r.returncode, r.stdout, r.stderr)
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("seam: "), r.stderr
    assert "Traceback" not in r.stderr
    return err[0]


def pytest_report_header(config):
    where = (
        f"corpus: {DATA}"
        if HAVE_CORPUS
        else f"corpus: not found at {DATA} (set SEAM_CORPUS): its tests are skipped, the fixtures' run"
    )
    return [where]


# --- the user's machine is left alone -------------------------------------------------------
# Every test (and every process it starts) sees a HOME and XDG folders of its own: a test run
# neither writes into the user's cache, config or data (the motion database's cache, the
# editor's settings, autosaves) nor reads what is there. The session fails if anything of
# Seam's changed under the real ones.

PRIVATE = (
    ("HOME", ""),
    ("XDG_CACHE_HOME", ".cache"),
    ("XDG_CONFIG_HOME", ".config"),
    ("XDG_DATA_HOME", ".local/share"),
)


_REAL = pytest.StashKey[dict]()
_BEFORE = pytest.StashKey[dict]()


def _seam_folders(env: dict) -> list[Path]:
    """Where Seam writes in a user's folders, for the environment `env`."""
    home = Path(env.get("HOME") or os.path.expanduser("~"))
    cache = Path(env.get("XDG_CACHE_HOME") or home / ".cache")
    config = Path(env.get("XDG_CONFIG_HOME") or home / ".config")
    data = Path(env.get("XDG_DATA_HOME") or home / ".local" / "share")
    return [cache / "seam", config / "Seam", config / "seam", data / "seam"]


def _listing(folders: list[Path]) -> dict:
    out = {}
    for f in folders:
        for dirpath, _, names in os.walk(f):
            for n in names:
                p = os.path.join(dirpath, n)
                try:
                    st = os.stat(p)
                except OSError:
                    continue
                out[p] = (st.st_mtime_ns, st.st_size)
    return out


def pytest_configure(config):
    real = {k: os.environ.get(k) for k, _ in PRIVATE}
    config.stash[_REAL] = real
    config.stash[_BEFORE] = _listing(_seam_folders(real))
    home = Path(tempfile.mkdtemp(prefix="seam-test-home-"))
    for key, sub in PRIVATE:
        (home / sub).mkdir(parents=True, exist_ok=True)
        os.environ[key] = str(home / sub)


def pytest_sessionfinish(session, exitstatus):
    config = session.config
    if _REAL not in config.stash:
        return
    after = _listing(_seam_folders(config.stash[_REAL]))
    before = config.stash[_BEFORE]
    changed = sorted(p for p in after if before.get(p) != after[p])
    if changed:
        print(f"\nseam tests wrote into the user's folders ({len(changed)} files), e.g. {changed[:3]}", file=sys.stderr)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
