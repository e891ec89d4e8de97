"""`seam match` and `seam sequence --snap` as a person runs them: a real subprocess on files
the project writes; the report equal to core's, the heat map a real picture, every bad
input one line and a status."""

import json

import numpy as np
import pytest
from PIL import Image

from app import heatmap
from core.io import load
from core.transition import match
from tests.conftest import data_file, one_line, seam
from tests.core.transition_fixtures import CHAIN_BVH, write_demo_folder


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("match")
    a, b = write_demo_folder(root)
    chain = root / "chain.bvh"
    chain.write_text(CHAIN_BVH)
    return root, a, b, chain


def test_help_lists_match():
    assert "  match " in seam("--help").stdout


def test_json_report_is_core_s_matches(files):
    root, a, b, _ = files
    r = seam("match", a, b, "--a-range", "100:400", "--b-range", ":300", "--top", 4, "--min-gap", 0.4, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert set(rep) == {"a", "b", "a_range", "b_range", "matches"}
    assert rep["a"] == str(a) and rep["b"] == str(b)
    want = match.compute(load(a), load(b), (100, 400), (0, 300), top=4, min_gap_s=0.4)
    assert rep["a_range"] == [100, 400] and rep["b_range"] == list(want.b_range)
    assert [(m["a_out"], m["b_in"]) for m in rep["matches"]] == [(m.a_out, m.b_in) for m in want.matches]
    assert [m["distance_cm"] for m in rep["matches"]] == pytest.approx([m.distance_cm for m in want.matches], abs=1e-3)
    assert len(rep["matches"]) == 4


def test_table_and_heat_map(files, tmp_path):
    root, a, b, _ = files
    png = tmp_path / "grid.png"
    r = seam("match", a, b, "--a-range", "100:400", "--b-range", "0:300", "--top", 3, "--image", png)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("A  ") and "frames 100-400" in lines[0]
    assert any(line.split()[:1] == ["1"] and line.endswith("cm") for line in lines)
    img = np.asarray(Image.open(png).convert("RGB"))
    assert img.shape[0] > 300 and img.shape[1] > 300
    # the grid is a picture, not a flat colour, and the three minima are ringed in MARK
    assert img.reshape(-1, 3).std(axis=0).min() > 20
    ringed = np.all(img == np.array(heatmap.MARK, np.uint8), axis=-1)
    assert ringed.sum() > 3 * 20


def test_bad_input_is_one_line(files, tmp_path):
    root, a, b, chain = files
    assert "different skeletons" in one_line(seam("match", a, chain), 2)
    assert "reversed" in one_line(seam("match", a, b, "--a-range", "300:200"), 2)
    assert "no frame in A's range 0:1" in one_line(seam("match", a, b, "--a-range", "0:1"), 2)
    assert "outside the clip" in one_line(seam("match", a, b, "--b-range", "90000:90010"), 2)
    assert "does not exist" in one_line(seam("match", a, b, "--image", tmp_path / "nope" / "x.png"), 2)
    assert "S:E" in one_line(seam("match", a, b, "--a-range", "12"), 2)
    broken = tmp_path / "broken.bvh"
    broken.write_text(CHAIN_BVH[:200])
    assert str(broken) in one_line(seam("match", broken, b), 1)


def test_sequence_snap_moves_cuts_and_saves_them(files, tmp_path):
    root, a, b, _ = files
    out, proj = tmp_path / "s.bvh", tmp_path / "s.seamproj"
    r = seam("sequence", f"{a}@0:300", f"{b}@100:", "--snap", 1, "-o", out, "--project", proj, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    (s,) = rep["snapped"]
    assert s["a_out"][0] == 300 and s["b_in"][0] == 100
    ca, cb = load(a), load(b)
    want = match.snap(ca, 300, cb, 100, 1.0, a_first=0).match
    if want is None:
        assert s["a_out"][1] == 300 and s["b_in"][1] == 100 and s["note"]
    else:
        assert (s["a_out"][1], s["b_in"][1]) == (want.a_out, want.b_in)
        assert abs(s["a_out"][1] - 300) <= ca.fps and abs(s["b_in"][1] - 100) <= cb.fps
    saved = json.loads(proj.read_text())["sequence"]["cuts"]
    assert (saved[0]["out"], saved[1]["in"]) == (s["a_out"][1], s["b_in"][1])
    r = seam("sequence", f"{a}@0:300", f"{b}@100:", "--snap", 0, "-o", out)
    assert "--snap" in one_line(r, 2)


def test_bandai_snap_never_pops_more_than_the_cut_it_moves():
    a = load(data_file("bandai", "bandai1_dataset-1_walk_happy_001.bvh"))
    b = load(data_file("bandai", "bandai1_dataset-1_punch_normal_001.bvh"))
    from core.transition import join

    for a_out, b_in in ((120, 40), (90, 60), (150, 120)):
        s = match.snap(a, a_out, b, b_in, 1.0)
        if s.match is not None:
            assert s.match.pop <= join.direct_pop(a, a_out, b, b_in) + match.POP_SLACK
        else:
            assert s.note
