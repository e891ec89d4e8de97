"""C3D: markers through the c3d package, checked against the package's own frame-by-frame
reader and against the positions tests/fixtures/make.py wrote; bad files refused in one line."""

import numpy as np
import pytest

from core.io import FormatError, c3d, load, loads, sniff
from tests.conftest import data_file, fixture_file
from tests.fixtures import make

FIXTURES = ["markers.c3d", "markers_int.c3d"]
# the lab's Z up becomes Y up: Seam's (x, y, z) = lab (x, z, -y)
Z_UP = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


def package_frames(path):
    """Points (F, P, 3) and the invalid mask (F, P) as the c3d package's reader gives them."""
    import warnings

    import c3d as package

    with open(path, "rb") as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # 'No analog data found in file.'
        frames = [p for _, p, _ in package.Reader(f).read_frames()]
    pts = np.stack(frames)
    return pts[..., :3].astype(float), pts[..., 3] < 0


@pytest.mark.parametrize("name", FIXTURES)
def test_fixture_reads_what_was_written(name):
    spec = make.C3D_MARKERS[name]
    path = fixture_file("c3d", name)
    m = load(path)
    assert (m.format, m.names, m.n_frames, m.fps, m.unit) == ("c3d", spec["names"], spec["frames"], spec["rate"], "mm")
    assert m.meters_per_unit == 0.001
    first = 1 if name == "markers.c3d" else 5
    np.testing.assert_array_equal(m.frame_numbers, first + np.arange(spec["frames"]))
    np.testing.assert_allclose(m.times, np.arange(spec["frames"]) / spec["rate"])
    truth = make.c3d_points(**spec) @ Z_UP.T
    gap = np.zeros(truth.shape[:2], bool)
    if name == "markers.c3d":
        gap[list(make.C3D_GAP[1]), make.C3D_GAP[0]] = True
        assert m.notes == []
    else:  # no screen axes in the file: Z up is assumed, and said
        assert m.notes == ["no usable POINT:X_SCREEN / Y_SCREEN: the lab's Z is taken as up"]
    np.testing.assert_array_equal(np.isnan(m.positions).any(-1), gap)
    assert np.isnan(m.positions[gap]).all()
    # floats keep float32 precision; 16-bit integers are truncated to the 0.05 mm scale by the writer
    tol = 1e-3 if spec["scale"] < 0 else abs(spec["scale"]) * 1.001
    np.testing.assert_allclose(m.positions[~gap], truth[~gap], atol=tol, rtol=0)


@pytest.mark.parametrize("path", [fixture_file("c3d", n) for n in FIXTURES] + ["corpus"], ids=FIXTURES + ["corpus"])
def test_same_points_as_the_packages_own_reader(path):
    if path == "corpus":
        path = data_file("c3d", "pyc3d_my-looped-motion.c3d")
    m = load(path)
    pts, invalid = package_frames(path)
    assert m.positions.shape == pts.shape
    np.testing.assert_array_equal(np.isnan(m.positions[..., 0]), invalid)
    if "looped" in str(path):  # the corpus file says X_SCREEN +Y, Y_SCREEN +Z: x, y, z = lab y, z, x
        lab_to_seam = np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]])
    else:
        lab_to_seam = Z_UP
    want = pts @ lab_to_seam.T
    ok = ~invalid
    scale = np.abs(want[ok]).max()
    np.testing.assert_allclose(m.positions[ok], want[ok], rtol=0, atol=scale * 2e-7)  # float32 vs float64


def test_corpus_file():
    m = load(data_file("c3d", "pyc3d_my-looped-motion.c3d"))
    assert (m.n_frames, m.n_joints, m.fps, m.unit) == (900, 26, 50.0, "mm")
    assert m.names[:3] == ["RFT1", "RFT2", "RFT3"] and m.names[-1] == "pv4"
    floor = np.nanmin(m.positions[..., 1])
    assert -5 < floor < 50 and np.nanmax(m.positions[..., 1]) < 1200  # Y is up: lower-body markers, mm


def test_c3d_is_known_by_its_content():
    data = fixture_file("c3d", "markers.c3d").read_bytes()
    assert sniff(data, "take.dat") == "c3d"
    assert loads(data, "take.dat").format == "c3d"
    assert sniff(b"SPAM and eggs" * 100, "x.txt") is None  # a 'P' second is no C3D


def refused(data: bytes, name="bad.c3d") -> FormatError:
    with pytest.raises(FormatError) as e:
        loads(data, name)
    assert e.value.path == name and "\n" not in str(e.value)
    return e.value


def test_bad_c3d_is_one_clear_line():
    good = fixture_file("c3d", "markers.c3d").read_bytes()
    assert "no 3D points" in refused(fixture_file("c3d", "tiny.c3d").read_bytes()).message
    assert "truncated" in refused(good[: len(good) - 2000]).message
    # a header that points past the file; a parameter section of noise
    e = refused(bytes([2, 0x50]) + good[2:600])
    assert e.message
    noise = bytearray(good)
    noise[516:1024] = bytes((k * 37) % 251 for k in range(508))
    assert refused(bytes(noise)).message


def test_a_missing_package_is_one_clear_line(monkeypatch):
    monkeypatch.setattr(c3d, "_package", lambda: None)
    e = refused(fixture_file("c3d", "markers.c3d").read_bytes())
    assert "needs the c3d package" in e.message


def test_info_and_convert(tmp_path):
    from tests.core.test_cli import seam

    src = fixture_file("c3d", "markers.c3d")
    r = seam("info", src, "--json")
    assert r.returncode == 0, r.stderr
    (d,) = __import__("json").loads(r.stdout)
    assert (d["format"], d["markers"], d["frames"], d["fps"], d["unit"]) == ("c3d", 4, 50, 100.0, "mm")
    assert d["missing_values"] == 3 * len(make.C3D_GAP[1])
    r = seam("convert", src, tmp_path / "m.npy")
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "m.npy"), load(src).positions)  # NaN where invalid
    r = seam("convert", src, tmp_path / "m.csv")
    assert r.returncode == 0, r.stderr
    head = (tmp_path / "m.csv").read_text().splitlines()[0]
    assert head.startswith("frame,time,LASI.x,LASI.y,LASI.z,RASI.x")
    r = seam("convert", src, tmp_path / "m.bvh")
    assert r.returncode == 1 and not (tmp_path / "m.bvh").exists()
    (line,) = r.stderr.strip().splitlines()
    assert "a C3D file has markers, not a skeleton, so no BVH" in line
    r = seam("info", fixture_file("c3d", "tiny.c3d"))
    assert r.returncode == 1 and len(r.stderr.strip().splitlines()) == 1 and "no 3D points" in r.stderr


def test_info_on_the_corpus_file():
    from tests.core.test_cli import seam

    r = seam("info", data_file("c3d", "pyc3d_my-looped-motion.c3d"))
    assert r.returncode == 0, r.stderr
    assert "  format     c3d" in r.stdout and "  joints     26 markers" in r.stdout and "  frames     900" in r.stdout
