"""`seam index`, `seam transition` and `seam inbetween` as a person runs them: a real
subprocess on files the project writes, every bad input one line and a status, nothing
half-written."""

import json

import numpy as np
import pytest

from core import fk
from core.io import bvh, load
from core.transition.warnings import KINDS
from tests.conftest import one_line, seam
from tests.core.transition_fixtures import CHAIN_BVH, write_demo_folder


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli")
    a, b = write_demo_folder(root / "db")
    return root, a, b


def test_help_lists_the_transition_commands():
    r = seam("--help")
    for cmd in ("index", "transition", "inbetween"):
        assert f"  {cmd} " in r.stdout


def test_index_builds_then_reads_the_cache(files):
    root, a, b = files
    cache = root / "cache_index"
    r = seam("index", root / "db", "--cache", cache, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert (rep["files"], rep["from_cache"]) == (2, 0)
    assert rep["groups"][0]["clips"] == 4 and rep["groups"][0]["mirrored"]
    assert len(list(cache.glob("*.npz"))) == 2
    r = seam("index", root / "db", "--cache", cache)
    assert r.returncode == 0 and "(2 from the cache)" in r.stdout


@pytest.mark.parametrize("mode", ["direct", "search", "graph"])
def test_transition_writes_a_then_the_transition_then_b(files, tmp_path, mode):
    root, a_path, b_path = files
    out = tmp_path / "joined.bvh"
    r = seam(
        "transition",
        a_path,
        b_path,
        "--db",
        root / "db",
        "--cache",
        root / "cache",
        "--a-out",
        200,
        "--b-in",
        50,
        "--length",
        30,
        "--mode",
        mode,
        "-o",
        out,
        "--json",
    )
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    a, b, c = load(a_path), load(b_path), load(out)
    assert rep["mode"] == mode and rep["transition"] == {"first": 201, "frames": 30, "seconds": 0.5}
    assert c.n_frames == rep["output_frames"] == 201 + 30 + b.n_frames - 50
    # A's frames as they were (through BVH's text: to print precision)
    np.testing.assert_allclose(fk.positions(c)[:201], fk.positions(a)[:201], atol=1e-6)
    if mode != "direct":
        assert {"clip", "start", "end", "distance_a_cm", "distance_b_cm"} <= set(rep["chosen"])
        assert len(rep["alternatives"]) >= 1
    # flat demo floors: whatever the join says, it says it of its own frames, never floor
    for w in rep["warnings"]:
        assert set(w) == {"kind", "frames", "detail"} and w["kind"] in KINDS and w["kind"] != "floor"
        assert 200 <= w["frames"][0] <= w["frames"][1] <= 231


def test_transition_onto_a_box_warns_of_the_floor(files, tmp_path):
    root, a_path, b_path = files
    b = load(b_path)
    tr = b.translations.copy()
    tr[:, 0, 1] += 30.0 / b.cm_per_unit  # B danced on a box 30 cm high
    box = tmp_path / "on_a_box.bvh"
    bvh.write(b.with_motion(b.rotations, tr), box)
    args = ("transition", a_path, box, "--mode", "direct", "--a-out", 200, "--b-in", 50, "--length", 30)
    r = seam(*args, "-o", tmp_path / "j.bvh", "--json")
    assert r.returncode == 0, r.stderr
    floor = [w for w in json.loads(r.stdout)["warnings"] if w["kind"] == "floor"]
    assert len(floor) == 1 and "30 cm above" in floor[0]["detail"] and floor[0]["frames"] == [201, 230]
    r = seam(*args, "-o", tmp_path / "j2.bvh")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("  warning (")]
    assert any(ln.startswith("  warning (floor): B's feet") and ln.endswith("(frames 201-230)") for ln in lines)
    flat = seam(*args[:2], b_path, *args[3:], "-o", tmp_path / "j3.bvh", "--json")
    assert "floor" not in [w["kind"] for w in json.loads(flat.stdout)["warnings"]]


def test_transition_bad_inputs_are_one_line_each(files, tmp_path):
    root, a_path, b_path = files
    chain = tmp_path / "chain.bvh"
    chain.write_text(CHAIN_BVH)
    broken = tmp_path / "broken.bvh"
    broken.write_text("HIERARCHY\nROOT a\n{\n")
    out = tmp_path / "out.bvh"
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "notes.txt").write_text("no capture files here")
    db = ("--db", root / "db", "--cache", root / "cache")
    cases = [
        ((a_path, chain, *db), 2, "skeleton"),
        ((a_path, b_path, *db, "--a-out", 99999), 2, "--a-out 99999 is outside"),
        ((a_path, b_path, *db, "--b-in", -3), 2, "--b-in -3 is outside"),
        ((a_path, b_path, "--db", tmp_path / "nowhere"), 1, "no such folder"),
        ((a_path, b_path, "--db", empty), 1, "the database is empty"),
        ((a_path, b_path, "--mode", "search"), 2, "needs --db"),
        ((broken, b_path, *db), 1, f"{broken}:3: "),
        ((a_path, b_path, *db, "--length", "soon"), 2, "--length"),
    ]
    for args, status, text in cases:
        line = one_line(seam("transition", *args, "-o", out), status)
        assert text in line, line
        assert not out.exists()
    line = one_line(seam("transition", a_path, b_path, *db, "-o", tmp_path / "out.txt"), 2)
    assert "must end in .bvh" in line
    # a database of other skeletons only: joined directly, and said so
    others = tmp_path / "others"
    others.mkdir()
    (others / "chain.bvh").write_text(CHAIN_BVH)
    r = seam("transition", a_path, b_path, "--db", others, "--cache", root / "cache", "-o", out, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["mode"] == "direct" and rep["asked_mode"] == "search"
    assert any("other skeleton" in n for n in rep["notes"]) and any("no clip of" in n for n in rep["notes"])


def test_sequence_reports_each_transitions_warnings(files, tmp_path):
    root, a_path, b_path = files
    b = load(b_path)
    tr = b.translations.copy()
    tr[:, 0, 1] += 30.0 / b.cm_per_unit
    box = tmp_path / "on_a_box.bvh"
    bvh.write(b.with_motion(b.rotations, tr), box)
    pieces = (f"{a_path}@10:200", f"{b_path}@20:300", f"{box}@300:400")
    args = ("sequence", *pieces, "--mode", "direct", "--length", 24)
    r = seam(*args, "-o", tmp_path / "s.bvh", "--json")
    assert r.returncode == 0, r.stderr
    flat, onto_box = json.loads(r.stdout)["transitions"]
    assert "floor" not in [w["kind"] for w in flat["warnings"]]
    floor = [w for w in onto_box["warnings"] if w["kind"] == "floor"]
    first, last = onto_box["start"], onto_box["start"] + onto_box["frames"] - 1
    assert len(floor) == 1 and floor[0]["frames"] == [first, last] and "30 cm above" in floor[0]["detail"]
    r = seam(*args, "-o", tmp_path / "s2.bvh")
    assert r.returncode == 0, r.stderr
    assert "    warning (floor): B's feet at its in-point are 30 cm above A's floor" in r.stdout
    assert f"(frames {first}-{last})" in r.stdout


def _windows(folder, clip, n_windows=2, n=12, context=10):
    """An in-betweening folder made from a clip: windows with scrambled placeholder rows."""
    folder.mkdir(parents=True, exist_ok=True)
    spec = {"fps": clip.fps, "context": context, "lengths": [n], "windows": []}
    for k in range(n_windows):
        s = 60 + 70 * k
        w = clip.slice(s, s + context + n + 3)
        rot = w.rotations.copy()
        rot[context : context + n] = rot[0]  # placeholder frames: any values
        w = w.with_motion(rot, w.translations.copy())
        name = f"w{k}"
        bvh.write(w, folder / f"{name}.bvh")
        spec["windows"].append(
            {
                "name": name,
                "n": n,
                "frames": w.n_frames,
                "transition": [context, context + n - 1],
                "target": context + n,
            }
        )
    (folder / "windows.json").write_text(json.dumps(spec))
    return spec


@pytest.mark.parametrize("mode", ["direct", "search", "graph"])
def test_inbetween_fills_only_the_placeholder_rows(files, tmp_path, mode):
    root, a_path, b_path = files
    spec = _windows(tmp_path / "in", load(b_path))
    r = seam(
        "inbetween",
        tmp_path / "in",
        "-o",
        tmp_path / "out",
        "--db",
        root / "db",
        "--cache",
        root / "cache",
        "--mode",
        mode,
    )
    assert r.returncode == 0, r.stderr
    for w in spec["windows"]:
        src = (tmp_path / "in" / f"{w['name']}.bvh").read_bytes().split(b"\n")
        dst = (tmp_path / "out" / f"{w['name']}.bvh").read_bytes().split(b"\n")
        assert len(src) == len(dst)
        first_row = src.index(b"MOTION") + 3
        changed = [i - first_row for i, (x, y) in enumerate(zip(src, dst)) if x != y]
        lo, hi = w["transition"]
        assert changed and set(changed) <= set(range(lo, hi + 1))
        assert len(changed) >= (hi - lo + 1) - 1  # the placeholders were filled
        c = load(tmp_path / "out" / f"{w['name']}.bvh")
        assert c.n_frames == w["frames"]
        # the filled frames join the context to the target smoothly
        p = fk.positions(c) * c.cm_per_unit
        step = np.linalg.norm(np.diff(p[lo - 1 : hi + 2], axis=0), axis=-1).max()
        assert step < 10.0


def test_inbetween_json_gives_each_windows_warnings(files, tmp_path):
    root, a_path, b_path = files
    spec = _windows(tmp_path / "in", load(b_path))
    db = ("--db", root / "db", "--cache", root / "cache")
    r = seam("inbetween", tmp_path / "in", "-o", tmp_path / "out", *db, "--mode", "direct", "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert [w["name"] for w in rep["windows"]] == [w["name"] for w in spec["windows"]]
    for row, w in zip(rep["windows"], spec["windows"]):
        assert row["mode"] == "direct" and isinstance(row["warnings"], list)
        for x in row["warnings"]:  # in the window's own rows: the filled ones and their seams
            assert x["kind"] in KINDS and x["kind"] != "floor"  # one take, one floor
            lo, hi = w["transition"]
            assert lo - 1 <= x["frames"][0] <= x["frames"][1] <= hi + 1


def test_inbetween_bad_inputs_write_nothing(files, tmp_path):
    root, a_path, b_path = files
    db = ("--db", root / "db", "--cache", root / "cache")
    good = _windows(tmp_path / "in", load(b_path))

    def spec_with(**change):
        s = json.loads(json.dumps(good))
        s["windows"][0].update(change)
        (tmp_path / "in" / "windows.json").write_text(json.dumps(s))

    cases = [
        (lambda: spec_with(n=5), 2, "n is 5"),
        (lambda: spec_with(target=3), 2, "target is 3"),
        (lambda: spec_with(frames=999), 2, "has 25 frames, windows.json says 999"),
        (lambda: spec_with(name="../escape"), 2, "plain file name"),
        (lambda: spec_with(name="missing"), 1, "cannot open"),
        (lambda: (tmp_path / "in" / "windows.json").write_text("{not json"), 2, "not valid JSON"),
        (lambda: (tmp_path / "in" / "windows.json").write_text('{"fps": 60}'), 2, "'context' is missing"),
    ]
    for make, status, text in cases:
        make()
        line = one_line(seam("inbetween", tmp_path / "in", "-o", tmp_path / "out", *db), status)
        assert text in line, line
        assert not (tmp_path / "out").exists()


def test_transition_without_a_database_joins_directly_as_sequence_does(files, tmp_path):
    """One rule for seam transition and seam sequence: search with --db, direct without."""
    root, a_path, b_path = files
    out = tmp_path / "direct.bvh"
    r = seam("transition", a_path, b_path, "--a-out", 200, "--b-in", 50, "-o", out, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["mode"] == "direct" and rep["asked_mode"] == "direct" and out.exists()
