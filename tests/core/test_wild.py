"""Files as exporters in the wild write them (FORMATS.md, "What exporters in the wild do"):
the sloppy ones that Blender, assimp or OpenSim open are opened, with a note saying what
was forgiven; the broken ones stay refused with the line. The files are written by
tests/fixtures/make.py; each sloppy one is checked against the clean file it stands for,
or against positions worked out here by hand."""

import numpy as np
import pytest

from core import fk
from core.io import FormatError, load
from tests.conftest import fixture_file

WILD = fixture_file("wild", "")


def wild(name: str):
    return load(WILD / name)


def refused(name: str) -> FormatError:
    with pytest.raises(FormatError) as e:
        load(WILD / name)
    assert e.value.path == str(WILD / name)
    return e.value


def same_motion(a, b) -> None:
    assert a.skeleton.names == b.skeleton.names
    np.testing.assert_array_equal(a.skeleton.parents, b.skeleton.parents)
    np.testing.assert_array_equal(a.skeleton.offsets, b.skeleton.offsets)
    np.testing.assert_array_equal(a.rotations, b.rotations)
    np.testing.assert_array_equal(a.translations, b.translations)


def rest_positions_by_hand(skeleton) -> np.ndarray:
    """Rest pose: every joint at the sum of the offsets from its root down (no rotation)."""
    out = np.zeros((skeleton.n_joints, 3))
    for j in range(skeleton.n_joints):
        k = j
        while k >= 0:
            out[j] += skeleton.offsets[k]
            k = int(skeleton.parents[k])
    return out


def test_the_clean_file_has_no_notes():
    clean = wild("clean.bvh")
    assert clean.n_frames == 6 and clean.notes == []
    assert wild("clean.trc").notes == []


def test_a_name_after_end_site_is_ignored_as_blender_does():
    clip = wild("end_site_names.bvh")  # 'End Site Head_end' and 'End Site #6'
    same_motion(clip, wild("clean.bvh"))
    assert clip.skeleton.names[-1] == "Leg_End"  # Seam's own End Site name, not '#6'
    (note,) = clip.notes
    assert "name after 'End Site' ignored" in note and "2 End Site(s)" in note and "line 14" in note


def test_end_site_with_a_digit_glued_on_stays_an_error():
    e = refused("end_site_glued.bvh")
    assert e.line == 14 and "expected 'End Site', got 'End Site4'" in e.message


def test_more_rows_than_frames_reads_the_declared_count_as_assimp_does():
    clip = wild("extra_row.bvh")  # Frames: 5 over 6 rows
    clean = wild("clean.bvh")
    assert clip.n_frames == 5
    np.testing.assert_array_equal(clip.rotations, clean.rotations[:5])
    np.testing.assert_array_equal(clip.translations, clean.translations[:5])
    (note,) = clip.notes
    assert "1 motion row more than 'Frames: 5'" in note and "assimp" in note


def test_more_rows_than_frames_still_checks_the_rows_after(tmp_path):
    text = (WILD / "extra_row.bvh").read_text().rstrip("\n").rsplit("\n", 1)[0] + "\n1 2 3\n"
    (tmp_path / "x.bvh").write_text(text)
    with pytest.raises(FormatError) as e:
        load(tmp_path / "x.bvh")
    assert e.value.line == 38 and "row has 3 values, expected 12" in e.value.message
    assert "1 motion row of the 6 has another width" in e.value.message


@pytest.mark.parametrize("name,says", [("rest_pose.bvh", "no MOTION section"), ("frames_zero.bvh", "'Frames: 0'")])
def test_no_motion_or_frames_zero_is_the_rest_pose(name, says):
    clip = wild(name)
    assert clip.n_frames == 1
    np.testing.assert_array_equal(clip.rotations[0, :, 0], 1.0)  # no rotation anywhere
    np.testing.assert_allclose(fk.positions(clip)[0], rest_positions_by_hand(clip.skeleton), atol=1e-12)
    assert clip.skeleton.names == wild("clean.bvh").skeleton.names
    # Frames: 0 keeps its Frame Time; with no MOTION there is none, and 1/30 s is taken
    assert clip.frame_time == (0.0333333 if name == "frames_zero.bvh" else 1 / 30)
    (note,) = clip.notes
    assert says in note and "rest pose" in note


def test_fewer_rows_than_frames_stays_an_error():
    e = refused("too_few_rows.bvh")
    assert e.line == 38 and "'Frames: 8' but the file has only 6 motion rows" in e.message


def test_every_row_too_wide_is_named_a_writers_bug():
    e = refused("every_row_wide.bvh")
    assert e.line == 33 and "row has 13 values, expected 12" in e.message
    assert "every motion row has 13" in e.message and "damaged" not in e.message


def test_some_rows_of_another_width_is_named_damage():
    e = refused("some_rows_short.bvh")
    assert e.line == 36 and "row has 11 values, expected 12" in e.message
    assert "1 motion row of the 6 has another width" in e.message and "damaged" in e.message
    assert "every" not in e.message


def _trc_rows(name: str) -> np.ndarray:
    lines = (WILD / name).read_text().splitlines()[6:]
    return np.array([[float(v) for v in line.split("\t")] for line in lines])


@pytest.mark.parametrize("name,declared", [("fewer_rows.trc", 8), ("more_rows.trc", 3)])
def test_trc_rows_are_trusted_over_numframes_as_opensim_does(name, declared):
    m = wild(name)
    rows = _trc_rows(name)
    assert m.n_frames == len(rows) == 5
    np.testing.assert_array_equal(m.positions.reshape(5, -1), rows[:, 2:])
    np.testing.assert_array_equal(m.frame_numbers, rows[:, 0])
    (note,) = m.notes
    assert f"NumFrames says {declared} but the file has 5 rows" in note and "OpenSim" in note


def test_trc_without_rows_is_refused(tmp_path):
    text = (WILD / "clean.trc").read_text().splitlines()[:6]
    (tmp_path / "empty.trc").write_text("\n".join(text) + "\n")
    with pytest.raises(FormatError, match="no value rows"):
        load(tmp_path / "empty.trc")
