"""The LAFAN1 in-betweening benchmark's set-up and scoring (Harvey et al. 2020), shared by
bench/transition.py (the searched methods) and bench/learned.py (a trained model): test
windows from the subject-4 files, the database from the subject-1-3 files, the metrics of
core.transition.metrics with the std of the database's own windows, and the table."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import io  # noqa: E402
from core.transition import database, metrics, protocol  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "lafan1"
FEET = ("LeftFoot", "LeftToe", "RightFoot", "RightToe")
COLUMNS = ("L2Q", "L2P", "NPSS", "skate")


def files(subjects):
    return sorted(p for p in DATA.glob("*.bvh") if any(p.stem.endswith(f"subject{s}") for s in subjects))


@dataclass
class Bench:
    """The database, the test windows and what the metrics need of them."""

    db: database.Database
    group: database.Group
    windows: protocol.Windows
    n_test_files: int
    joints: list[int]
    feet: list[int]
    ground: np.ndarray
    std: np.ndarray
    seconds_db: float
    truth_q: np.ndarray  # the test windows' global quaternions and positions
    truth_p: np.ndarray

    @property
    def skeleton(self):
        return self.group.skeleton


def setup(db_subjects: str = "123", test_subjects: str = "4", limit: int = 0, cache=None, db_folder=None) -> Bench:
    """`db_folder`: the database is that folder's clips instead (of any rig: other rigs'
    are searched retargeted onto LAFAN1's)."""
    t0 = time.perf_counter()
    clips = [io.load(p) for p in files(test_subjects)]
    db = database.build([db_folder] if db_folder else files(db_subjects), cache_dir=cache)
    g = db.group_for(clips[0].skeleton, clips[0])
    t_db = time.perf_counter() - t0
    assert g is not None
    sk = g.skeleton
    ws = protocol.join([protocol.windows(c) for c in clips])
    if limit:
        ws = protocol.Windows(ws.rotations[::limit], ws.translations[::limit], ws.origin[::limit])
    ends = set(int(e) for e in sk.end_sites)
    joints = [j for j in range(sk.n_joints) if j not in ends]
    feet = [joints.index(sk.index(n)) for n in FEET]
    ground = np.array([g.ground_cm[list(g.contact_joints).index(sk.index(n))] for n in FEET])
    # per-coordinate spread of global positions over the database's own windows
    dbw = protocol.join([protocol.windows(g.clip(i)) for i, e in enumerate(g.entries) if not e.mirrored])
    _, dbp = protocol.global_motion(sk, dbw.rotations, dbw.translations, joints)
    std = dbp.reshape(-1, len(joints), 3).std(axis=0)
    gq, gp = protocol.global_motion(sk, ws.rotations, ws.translations, joints)
    return Bench(db, g, ws, len(clips), joints, feet, ground, std, t_db, gq, gp)


def scores(b: Bench, n: int, rot: np.ndarray, tr: np.ndarray) -> dict:
    """The metrics of windows whose gap of n frames holds generated frames."""
    gq, gp = b.truth_q, b.truth_p
    sl = slice(protocol.CONTEXT, protocol.CONTEXT + n)
    pq, pp = protocol.global_motion(b.skeleton, rot, tr, b.joints)
    return {
        "L2Q": metrics.l2q(pq[:, sl], gq[:, sl]),
        "L2P": metrics.l2p(pp[:, sl], gp[:, sl], b.std),
        "NPSS": metrics.npss(pq[:, sl], gq[:, sl]),
        "skate": metrics.skate(
            pp[:, sl][..., b.feet, :] * 1.0, list(range(4)), b.ground, pp[:, protocol.CONTEXT - 1][:, b.feet]
        ),
    }


def truth_skate(b: Bench, n: int) -> float:
    gp = b.truth_p
    sl = slice(protocol.CONTEXT, protocol.CONTEXT + n)
    return metrics.skate(gp[:, sl][..., b.feet, :], list(range(4)), b.ground, gp[:, protocol.CONTEXT - 1][:, b.feet])


def print_table(rows: dict, lengths, methods) -> None:
    """rows[(n, method)]: scores with 'ms' and 'notes'; rows[(n, 'truth')]: {'skate'}."""
    cols = COLUMNS
    head = (
        f"{'n':>3} {'method':<8} "
        + " ".join(f"{c:>8}" for c in cols)
        + "  "
        + " ".join(f"{c + '/int':>9}" for c in cols)
        + f" {'ms/win':>7}"
    )
    print(head)
    print("-" * len(head))
    for n in lengths:
        base = rows.get((n, "interp"))
        for m in methods:
            r = rows[(n, m)]
            ratio = " ".join(f"{r[c] / base[c]:>9.4f}" if base and base[c] else f"{'':>9}" for c in cols)
            extra = "  " + ", ".join(f"{k}: {v}" for k, v in r["notes"].items()) if r["notes"] else ""
            print(
                f"{n:>3} {m:<8} " + " ".join(f"{r[c]:>8.4g}" for c in cols) + "  " + ratio + f" {r['ms']:>7.1f}" + extra
            )
        print(f"{n:>3} {'truth':<8} {'':>8} {'':>8} {'':>8} {rows[(n, 'truth')]['skate']:>8.4g}")
    print("skate in cm/frame; L2P on positions / the database's per-coordinate std; ratios against interp")
