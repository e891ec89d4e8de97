"""The project file (.seamproj) and the two commands that use it, `seam sequence` and `seam
render-sequence`: exact round trips, paths relative to the file, atomic saves, and every bad
project one line."""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from core import project as proj
from core.io import load
from core.sequence import Cut, Sequence, Transition
from tests.conftest import ROOT, one_line, seam
from tests.core.transition_fixtures import write_demo_folder


def sample_project(folder):
    a, b = write_demo_folder(folder / "takes")
    seq = Sequence(
        (Cut(0, 10, 200), Cut(1, 20, 300), Cut(0, 300, 500)),
        (Transition("search", None, None, 2), Transition("direct", 24, 24, None, "smooth", False, True)),
    )
    return proj.Project([str(a), str(b)], seq, str(folder / "takes"), {"view": {"actor_size": 1.5}, "dials": [1, 2]})


def test_round_trip_is_exact_and_paths_are_relative(tmp_path):
    p = sample_project(tmp_path)
    path = tmp_path / "dance.seamproj"
    proj.save(p, path)
    text = path.read_text()
    d = json.loads(text)
    assert d["format"] == "seam-project" and d["version"] == 1
    assert [c["path"] for c in d["clips"]] == ["takes/demo_step_touch.bvh", "takes/demo_box_turn.bvh"]
    assert d["database"] == "takes"
    assert d["sequence"]["cuts"][1] == {"clip": 1, "in": 20, "out": 300}
    assert d["sequence"]["transitions"][0]["length"] == "auto" and d["sequence"]["transitions"][0]["pick"] == 2
    back = proj.load(path)
    assert back.sequence == p.sequence and back.clips == p.clips and back.settings == p.settings
    proj.save(back, tmp_path / "again.seamproj")
    assert (tmp_path / "again.seamproj").read_text() == text  # save, open, save: the same JSON
    # the folder moved elsewhere: the project still finds its clips
    moved = tmp_path.parent / (tmp_path.name + "_moved")
    os.rename(tmp_path, moved)
    assert proj.load(moved / "dance.seamproj").clips[0] == str(moved / "takes" / "demo_step_touch.bvh")


def test_a_failed_save_leaves_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "dance.seamproj"
    p = sample_project(tmp_path)
    proj.save(p, path)
    before = path.read_bytes()

    def broken(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", broken)
    with pytest.raises(OSError):
        proj.save(proj.Project(p.clips, Sequence()), path)
    assert path.read_bytes() == before
    assert sorted(f.name for f in tmp_path.iterdir()) == ["dance.seamproj", "takes"]  # no temporary left


GOOD = {
    "format": "seam-project",
    "version": 1,
    "clips": [{"path": "a.bvh"}, {"path": "b.bvh"}],
    "sequence": {
        "cuts": [{"clip": 0, "in": 0, "out": 10}, {"clip": 1, "in": 5, "out": 9}],
        "transitions": [{"mode": "direct", "length": 8}],
    },
}


def _with(path, value):
    d = json.loads(json.dumps(GOOD))
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return json.dumps(d)


BAD = {
    "not JSON": ("{'format': 1", r":1: not valid JSON"),
    "truncated": (json.dumps(GOOD)[:60], r":1: not valid JSON"),
    "a list": ("[1, 2]", "not a Seam project"),
    "another format": (_with(["format"], "bvh"), "not a Seam project"),
    "newer version": (_with(["version"], 2), "made by a newer Seam"),
    "version text": (_with(["version"], "1"), "version must be a whole number"),
    "no clips": (_with(["clips"], KeyError), "has no 'clips'"),
    "clip no path": (_with(["clips", 1], {"file": "b.bvh"}), "clip 2 has no 'path'"),
    "clip path number": (_with(["clips", 0], {"path": 3}), "clip 1: 'path' must be a str"),
    "cut clip out of range": (
        _with(["sequence", "cuts", 1, "clip"], 2),
        r"cut 2: clip 2 is not in the project's clips",
    ),
    "cut out before in": (_with(["sequence", "cuts", 0, "out"], -1), r"cut 1: frames in 0, out -1"),
    "cut in float": (_with(["sequence", "cuts", 0, "in"], 1.5), "cut 1: 'in' must be a whole number"),
    "cut in bool": (_with(["sequence", "cuts", 0, "in"], True), "cut 1: 'in' must be a whole number"),
    "too many transitions": (
        _with(["sequence", "transitions"], [{"mode": "direct"}, {"mode": "direct"}]),
        "2 cuts and 2 transitions: it needs 1",
    ),
    "bad mode": (_with(["sequence", "transitions", 0, "mode"], "morph"), 'mode "morph" is not one of'),
    "zero length": (_with(["sequence", "transitions", 0, "length"], 0), "'length' must be a number of frames"),
    "bad shape": (_with(["sequence", "transitions", 0, "shape"], "wobbly"), 'shape "wobbly"'),
    "bad pick": (_with(["sequence", "transitions", 0, "pick"], -1), "pick must be null or a rank"),
    "bad settings": (_with(["settings"], [1]), '"settings" must be an object'),
    "bad database": (_with(["database"], 7), '"database" must be a folder or null'),
}


@pytest.mark.parametrize("name", list(BAD))
def test_every_bad_project_is_one_error_naming_the_file(tmp_path, name):
    text, message = BAD[name]
    path = tmp_path / "bad.seamproj"
    path.write_text(text)
    with pytest.raises(proj.ProjectError) as e:
        proj.load(path)
    assert str(e.value).startswith(str(path)) and e.value.__cause__ is None
    assert re.search(message, str(e.value)), str(e.value)


def test_binary_and_missing_files_are_refused(tmp_path):
    path = tmp_path / "x.seamproj"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe" * 10)
    with pytest.raises(proj.ProjectError, match="not a project file"):
        proj.load(path)
    with pytest.raises(proj.ProjectError, match="cannot read"):
        proj.load(tmp_path / "none.seamproj")


# --- the commands -------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def takes(tmp_path_factory):
    root = tmp_path_factory.mktemp("seq")
    a, b = write_demo_folder(root / "takes")
    return root, a, b


def test_sequence_then_render_sequence_give_the_same_file(takes, tmp_path):
    root, a, b = takes
    out, project = tmp_path / "out.bvh", tmp_path / "dance.seamproj"
    r = seam(
        "sequence", f"{a}@10:200", f"{b}@20:300", f"{a}@300:", "--db", root / "takes", "-o", out,
        "--project", project, "--json", cache=tmp_path / "cache",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert set(rep) >= {"frames", "cuts", "transitions"}
    assert [c["frames"] for c in rep["cuts"]] == [191, 281, 240]
    assert len(rep["transitions"]) == 2
    for t in rep["transitions"]:
        assert t["mode"] == "search" and set(t) >= {"start", "frames", "mode", "source", "distance_cm"}
        assert set(t["source"]) >= {"path", "start", "end"} and len(t["distance_cm"]) == 2
    clip = load(out)
    assert clip.n_frames == rep["frames"]
    c1 = rep["cuts"][1]
    src = load(b)
    assert np.allclose(
        clip.rotations[c1["start"] : c1["start"] + c1["frames"], 1:], src.rotations[20:301, 1:], atol=1e-5
    )
    r = seam("render-sequence", project, "-o", tmp_path / "again.bvh", cache=tmp_path / "cache")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "again.bvh").read_bytes() == out.read_bytes()


def test_sequence_pieces_that_are_wrong(takes, tmp_path):
    root, a, b = takes
    out = tmp_path / "o.bvh"
    assert "are outside" in one_line(seam("sequence", f"{a}@10:9999", f"{b}", "-o", out), 2)
    assert "FILE@IN:OUT" in one_line(seam("sequence", f"{a}@10", f"{b}", "-o", out), 2)
    assert "frame numbers" in one_line(seam("sequence", f"{a}@x:y", f"{b}", "-o", out), 2)
    assert "reversed" in one_line(seam("sequence", f"{a}@300:200", f"{b}", "-o", out), 2)
    assert "needs --db" in one_line(seam("sequence", a, b, "--mode", "search", "-o", out), 2)
    assert "cannot" in one_line(seam("sequence", a, tmp_path / "nothing.bvh", "-o", out), 1)
    assert "refusing to write over an input" in one_line(seam("sequence", a, b, "-o", a), 2)
    assert not out.exists()


@pytest.mark.parametrize(
    "case",
    ["bad json", "missing clip", "cut outside", "mixed skeletons", "markers"],
)
def test_a_project_that_cannot_be_rendered_is_one_line_and_stays_untouched(takes, tmp_path, case):
    root, a, b = takes
    project = tmp_path / "p.seamproj"
    d = json.loads(json.dumps(GOOD))
    d["clips"] = [{"path": str(a)}, {"path": str(b)}]
    status, message = 2, ""
    if case == "bad json":
        text = json.dumps(d)[:-5]
        message = "not valid JSON"
    else:
        if case == "missing clip":
            d["clips"][1] = {"path": "gone.bvh"}
            status, message = 1, "clip 2"
        elif case == "cut outside":
            d["sequence"]["cuts"][1]["out"] = 99999
            message = "cut 2: frames 5-99999 are outside"
        elif case == "mixed skeletons":
            chain = tmp_path / "chain.bvh"
            from tests.core.transition_fixtures import CHAIN_BVH

            chain.write_text(CHAIN_BVH)
            d["clips"][1] = {"path": str(chain)}
            d["sequence"]["cuts"][1] = {"clip": 1, "in": 0, "out": 2}
            message = "another skeleton"
        elif case == "markers":
            trc = ROOT / "tests" / "fixtures" / "trc"
            d["clips"][1] = {"path": str(sorted(trc.glob("*.trc"))[0])}
            status, message = 1, "has no skeleton"
        text = json.dumps(d)
    project.write_text(text)
    before = project.read_bytes()
    line = one_line(seam("render-sequence", project, "-o", tmp_path / "o.bvh"), status)
    assert message in line, line
    assert project.read_bytes() == before
    assert not (tmp_path / "o.bvh").exists()
