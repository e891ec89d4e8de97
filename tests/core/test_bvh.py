"""BVH: every fixture and corpus file loads, and read -> write -> read keeps the motion."""

import numpy as np
import pytest

from core import quat
from core.io import FormatError, bvh, load
from tests.conftest import BVH_FILES, FIX_BVH, LAFAN_FILES, data_file, fixture_file, ids, through_bvh

LOADS = FIX_BVH + BVH_FILES + LAFAN_FILES[:1]


@pytest.mark.parametrize("path", LOADS, ids=ids(LOADS))
def test_bvh_loads(path):
    clip = load(path)
    assert clip.format == "bvh"
    assert clip.n_frames >= 1 and clip.n_joints >= 1
    assert np.isfinite(clip.rotations).all() and np.isfinite(clip.translations).all()
    np.testing.assert_allclose(np.linalg.norm(clip.rotations, axis=-1), 1.0, atol=1e-12)
    text = path.read_text(errors="replace")
    assert clip.n_frames == int(text.split("Frames:")[1].split()[0])
    assert clip.skeleton.n_channels == sum(
        int(line.split()[1]) for line in text.splitlines() if line.strip().startswith("CHANNELS")
    )


@pytest.mark.parametrize("path", FIX_BVH + BVH_FILES, ids=ids(FIX_BVH + BVH_FILES))
def test_round_trip(path, tmp_path):
    a = load(path)
    b = through_bvh(a, tmp_path)
    assert b.skeleton.names == a.skeleton.names
    assert list(b.skeleton.parents) == list(a.skeleton.parents)
    assert b.skeleton.channels == a.skeleton.channels  # same per-joint channel orders
    assert b.frame_time == a.frame_time  # written back as read
    rot_err = quat.angle_between(a.rotations, b.rotations).max()
    assert rot_err < 1e-6, f"rotations differ by {rot_err} rad"
    scale = max(1.0, np.abs(a.skeleton.offsets).max())
    np.testing.assert_allclose(b.skeleton.offsets, a.skeleton.offsets, rtol=1e-6, atol=1e-6 * scale)
    np.testing.assert_allclose(
        b.translations, a.translations, rtol=1e-6, atol=1e-6 * max(1.0, np.abs(a.translations).max())
    )


def test_frame_time_text_forms_are_kept():
    src = (
        "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n End Site\n {\n OFFSET 0 1 0\n }\n}\nMOTION\n"
        "Frames: 1\nFrame Time: .0083333\n0 0 0 0 0 0\n"
    )
    clip = bvh.parse(src.encode(), "x.bvh")
    assert clip.frame_time == 0.0083333
    assert clip.display_fps == 120.0 and clip.fps != 120.0
    assert "Frame Time: 0.0083333" in bvh.dumps(clip)


def test_six_channel_joints_mixed_orders_and_no_end_site():
    # position channels after rotations, different orders per joint, a leaf with channels
    src = """HIERARCHY
ROOT Hips
{
\tOFFSET 1 2 3
\tCHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition
\tJOINT Leg
\t{
\t\tOFFSET 0 -10 0
\t\tCHANNELS 6 Yposition Xposition Zposition Xrotation Yrotation Zrotation
\t}
}
MOTION
Frames: 2
Frame Time: 0.5
10 20 30 1 2 3 4 5 6 7 8 9
0 0 0 0 0 0 0 0 0 0 0 0
"""
    clip = bvh.parse(src.replace("\n", "\r\n").encode(), "mixed.bvh")
    np.testing.assert_allclose(clip.translations[0, 0], [1, 2, 3])
    np.testing.assert_allclose(clip.translations[0, 1], [5, 4, 6])  # Y X Z order in the file
    expect = quat.from_euler(np.array([7.0, 8.0, 9.0]), "XYZ", degrees=True)
    assert abs(abs(np.dot(clip.rotations[0, 1], expect)) - 1) < 1e-12
    assert clip.skeleton.channels[1] == ("Yposition", "Xposition", "Zposition", "Xrotation", "Yrotation", "Zrotation")
    assert len(clip.skeleton.end_sites) == 0
    again = bvh.parse(bvh.dumps(clip).encode(), "again.bvh")
    np.testing.assert_allclose(again.translations, clip.translations)


def test_units_are_guessed_from_height_on_fixtures():
    assert load(fixture_file("bvh", "dancer_m.bvh")).unit == "m"
    assert load(fixture_file("bvh", "dancer_cmu.bvh")).unit == "CMU"
    from core import demo

    assert bvh.parse(bvh.dumps(demo.step_touch().clip).encode(), "d.bvh").unit == "cm"


def test_units_are_guessed_from_height():
    assert load(data_file("bvh", "fairmotion_01_01.bvh")).unit == "CMU"
    assert load(data_file("bvh", "beemsoft_60_05_scaled.bvh")).unit == "m"
    assert load(data_file("bvh", "iclonecmu_005_02.bvh")).unit == "cm"
    assert load(data_file("lafan1", "walk4_subject1.bvh")).unit == "cm"


def test_fixture_reader_paths():
    """What the fixtures were made to show: mixed orders, a 6-channel joint with positions
    after rotations, a leaf with channels, End Sites; CRLF, tabs and E notation read the same;
    two roots."""
    a = load(fixture_file("bvh", "orders.bvh"))
    b = load(fixture_file("bvh", "crlf_tabs.bvh"))
    sk = a.skeleton
    assert [sk.rotation_order(j) for j in range(sk.n_joints) if sk.channels[j]] == ["ZXY", "XYZ", "ZYX", "YXZ", "ZYX"]
    assert sk.channels[sk.index("Tail")][3:] == ("Yposition", "Xposition", "Zposition")
    assert len(sk.end_sites) == 2 and not sk.children(sk.index("Tail"))
    assert b.frame_time == 0.0333333 and a.frame_time == 0.0333333
    np.testing.assert_allclose(b.rotations, a.rotations, atol=1e-6)
    np.testing.assert_allclose(b.translations, a.translations, atol=1e-4)
    two = load(fixture_file("bvh", "two_roots.bvh"))
    assert two.skeleton.roots == [0, 3] and two.fps == pytest.approx(25.0)  # End Sites are joints


def test_write_is_atomic(tmp_path, monkeypatch):
    clip = load(fixture_file("bvh", "orders.bvh"))
    out = tmp_path / "mine.bvh"
    out.write_text("a person's work")
    monkeypatch.setattr(bvh, "dumps", lambda c: (_ for _ in ()).throw(RuntimeError("disk full")))
    with pytest.raises(RuntimeError):
        bvh.write(clip, out)
    assert out.read_text() == "a person's work"
    assert list(tmp_path.iterdir()) == [out]


def test_saved_files_get_the_usual_mode(tmp_path):
    # a new file: 0666 less the umask (not the temporary file's private 0600); an
    # overwritten file keeps the mode its owner gave it
    import os

    from core.io.atomic import write_bytes

    umask = os.umask(0o022)
    os.umask(umask)
    write_bytes(tmp_path / "new.bvh", b"x")
    assert (tmp_path / "new.bvh").stat().st_mode & 0o777 == 0o666 & ~umask
    mine = tmp_path / "mine.bvh"
    mine.write_bytes(b"a person's work")
    mine.chmod(0o640)
    write_bytes(mine, b"y")
    assert mine.stat().st_mode & 0o777 == 0o640 and mine.read_bytes() == b"y"


def test_error_names_file_and_line():
    with pytest.raises(FormatError) as e:
        bvh.parse(b"HIERARCHY\nROOT a\n{\n OFFSET 0 0\n", "broken.bvh")
    assert e.value.path == "broken.bvh" and e.value.line == 4
    assert str(e.value).startswith("broken.bvh:4: ")
