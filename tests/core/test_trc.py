"""TRC: markers in mm or m, empty fields are missing markers (NaN)."""

import numpy as np
import pytest

from core.io import FormatError, load, trc
from tests.conftest import FIX_TRC, TRC_FILES, fixture_file, ids

ALL_TRC = FIX_TRC + TRC_FILES


@pytest.mark.parametrize("path", ALL_TRC, ids=ids(ALL_TRC))
def test_trc_loads(path):
    m = load(path)
    lines = path.read_text().splitlines()
    header = dict(zip(lines[1].split(), lines[2].split()))
    assert m.format == "trc"
    assert m.n_frames == int(header["NumFrames"])
    assert m.n_joints == int(header["NumMarkers"])
    assert m.fps == pytest.approx(float(header["DataRate"]))
    assert m.meters_per_unit == {"mm": 0.001, "m": 1.0}[header["Units"]]
    # spot check the first value against the text
    first = next(row for row in lines[5:] if row.strip())
    assert m.positions[0, 0, 0] == pytest.approx(float(first.split()[2]))


def test_fixture_gaps_are_nan_in_either_style():
    mm = load(fixture_file("trc", "walk_mm.trc"))
    m = load(fixture_file("trc", "balance_m.trc"))
    assert (mm.unit, m.unit) == ("mm", "m") and mm.names == ["LASI", "RASI", "LHEE"]
    for markers in (mm, m):
        assert np.isnan(markers.positions[5:9, 2]).all()
        assert np.isfinite(markers.positions[:5]).all() and np.isfinite(markers.positions[9:]).all()
    np.testing.assert_allclose(m.positions * 1000.0, mm.positions, rtol=1e-5, atol=1e-3)


def _trc(rows, n_markers=2, units="mm", frames=None):
    names = "\t".join(f"M{k}\t\t" for k in range(n_markers))
    axes = "\t".join(f"X{k}\tY{k}\tZ{k}" for k in range(1, n_markers + 1))
    frames = len(rows) if frames is None else frames
    head = (
        f"PathFileType\t4\t(X/Y/Z)\tt.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
        f"100\t100\t{frames}\t{n_markers}\t{units}\nFrame#\tTime\t{names}\n\t\t{axes}\n\n"
    )
    return (head + "\n".join(rows) + "\n").encode()


def test_empty_fields_are_nan_and_trailing_tab_is_fine():
    data = _trc(["1\t0\t1\t2\t3\t\t\t\t", "2\t0.01\t4\t5\t6\t7\t8\t9\t"])
    m = trc.parse(data, "t.trc")
    assert np.isnan(m.positions[0, 1]).all()
    np.testing.assert_allclose(m.positions[1], [[4, 5, 6], [7, 8, 9]])


def test_double_tab_separators():
    m = trc.parse(_trc(["1\t\t0\t\t1\t\t2\t\t3\t\t4\t\t5\t\t6"]), "t.trc")
    np.testing.assert_allclose(m.positions[0], [[1, 2, 3], [4, 5, 6]])


def test_metres():
    assert trc.parse(_trc(["1\t0\t1\t2\t3\t4\t5\t6"], units="m"), "t.trc").meters_per_unit == 1.0


@pytest.mark.parametrize(
    "rows,frames,line,what",
    [
        (["1\t0\t1\t2\t3"], None, 7, "expected 8"),  # fewer columns than markers
        (["1\t0\t1\t2\t3\t4\t5\tx"], None, 7, "number"),
    ],
)
def test_bad_rows(rows, frames, line, what):
    with pytest.raises(FormatError) as e:
        trc.parse(_trc(rows, frames=frames), "bad.trc")
    assert e.value.line == line and what in str(e.value)


def test_marker_count_mismatch():
    data = _trc(["1\t0\t1\t2\t3\t4\t5\t6"]).replace(b"\t2\tmm", b"\t3\tmm")
    with pytest.raises(FormatError, match="NumMarkers says 3 but 2"):
        trc.parse(data, "bad.trc")
