"""The `seam` command as a person runs it: a real subprocess, real files."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from core import fk
from core.io import load
from tests.conftest import ROOT, data_file, demo_file, fixture_file, seam


def test_help_lists_every_command():
    r = seam("--help")
    assert r.returncode == 0
    for cmd in ("info", "convert", "compress", "decompress", "codec-stats", "footslide"):
        assert f"  {cmd} " in r.stdout


def test_info_json():
    bvh = data_file("bvh", "fairmotion_01_01.bvh")
    ase = data_file("ase", "assimp_MotionCaptureROM.ase")
    trc = data_file("trc", "osim_subject01_walk1.trc")
    r = seam("info", bvh, ase, trc, "--json")
    assert r.returncode == 0, r.stderr
    a, b, c = json.loads(r.stdout)
    assert (a["format"], a["joints"], a["frames"], a["fps"], a["unit"]) == ("bvh", 38, 2752, 120.0, "CMU")
    assert a["rotation_orders"] == {"ZYX": 31}
    assert a["duration_s"] == pytest.approx(2752 * 0.0083333)
    assert 140 < a["height_cm"] < 200
    assert (b["format"], b["joints"], b["frames"], b["fps"]) == ("ase", 31, 1359, 30.0)
    assert 150 < b["height_cm"] < 200
    assert (c["format"], c["markers"], c["unit"]) == ("trc", 41, "mm")


def test_info_json_on_fixtures():
    r = seam(
        "info",
        fixture_file("bvh", "orders.bvh"),
        fixture_file("ase", "biped.ase"),
        fixture_file("trc", "walk_mm.trc"),
        "--json",
    )
    assert r.returncode == 0, r.stderr
    a, b, c = json.loads(r.stdout)
    assert (a["format"], a["joints"], a["joints_with_channels"], a["end_sites"], a["frames"]) == ("bvh", 7, 5, 2, 160)
    assert a["rotation_orders"] == {"ZXY": 1, "XYZ": 1, "ZYX": 2, "YXZ": 1}
    assert (b["format"], b["joints"], b["frames"], b["fps"]) == ("ase", 5, 41, 30.0)
    assert any("scale tracks" in n for n in b["notes"])
    assert (c["format"], c["markers"], c["unit"], c["frames"]) == ("trc", 3, "mm", 20)


def test_info_text_and_bad_file(tmp_path):
    bad = tmp_path / "broken.bvh"
    bad.write_text("HIERARCHY\nROOT a\n{\n")
    r = seam("info", fixture_file("bvh", "orders.bvh"), bad)
    assert r.returncode == 1
    assert "rotations  XYZ x1, YXZ x1, ZXY x1, ZYX x2" in r.stdout
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"seam: {bad}:3: ")
    assert "Traceback" not in r.stderr


def test_info_notes_what_a_sloppy_file_was_forgiven():
    r = seam("info", fixture_file("wild", "extra_row.bvh"), fixture_file("wild", "fewer_rows.trc"))
    assert r.returncode == 0, r.stderr
    notes = [line for line in r.stdout.splitlines() if line.startswith("  note ")]
    assert len(notes) == 2
    assert "1 motion row more than 'Frames: 5'" in notes[0] and "NumFrames says 8" in notes[1]
    assert "  frames     5" in r.stdout


def test_convert_ase_to_bvh_keeps_positions(tmp_path):
    src = fixture_file("ase", "biped.ase")
    out = tmp_path / "rom.bvh"
    r = seam("convert", src, out)
    assert r.returncode == 0, r.stderr
    a, b = load(src), load(out)
    assert b.n_frames == a.n_frames
    assert list(b.skeleton.parents) == list(a.skeleton.parents)  # the same joints in the same order
    ends = set(a.skeleton.end_sites)  # BVH End Sites have no names of their own
    assert [n for j, n in enumerate(a.skeleton.names) if j not in ends] == [
        n for j, n in enumerate(b.skeleton.names) if j not in ends
    ]
    pa, pb = fk.positions(a), fk.positions(b)
    assert np.abs(pa - pb).max() < 1e-6 * np.abs(pa).max()


def test_convert_to_npy_and_csv(tmp_path):
    src = demo_file("demo_box_turn")
    clip = load(src)
    expected = fk.positions(clip)
    r = seam("convert", src, tmp_path / "p.npy")
    assert r.returncode == 0, r.stderr
    arr = np.load(tmp_path / "p.npy")
    assert arr.dtype == np.float64 and arr.shape == (clip.n_frames, clip.n_joints, 3)
    np.testing.assert_allclose(arr, expected)
    r = seam("convert", src, tmp_path / "p.csv")
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "p.csv") as f:
        rows = list(csv.reader(f))
    names = clip.skeleton.names
    assert rows[0][:5] == ["frame", "time", f"{names[0]}.x", f"{names[0]}.y", f"{names[0]}.z"]
    assert len(rows[0]) == 2 + 3 * clip.n_joints and len(rows) == clip.n_frames + 1
    last = np.array(rows[-1], float)
    assert last[0] == clip.n_frames - 1 and last[1] == pytest.approx((clip.n_frames - 1) * clip.frame_time)
    np.testing.assert_allclose(last[2:].reshape(-1, 3), expected[-1], rtol=1e-8, atol=1e-7)


def test_convert_trc_positions(tmp_path):
    src = fixture_file("trc", "walk_mm.trc")
    r = seam("convert", src, tmp_path / "m.npy")
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(np.load(tmp_path / "m.npy"), load(src).positions)  # NaN where missing
    r = seam("convert", src, tmp_path / "m.bvh")
    assert r.returncode == 1 and "markers, not a skeleton" in r.stderr


def test_convert_refuses_bad_targets_and_keeps_existing_files(tmp_path):
    src = fixture_file("bvh", "orders.bvh")
    assert seam("convert", src, tmp_path / "x.txt").returncode == 2
    bad = tmp_path / "bad.bvh"
    bad.write_text("garbage")
    keep = tmp_path / "keep.npy"
    keep.write_bytes(b"precious")
    r = seam("convert", bad, keep)
    assert r.returncode == 1 and keep.read_bytes() == b"precious"


def test_compress_decompress_and_stats(tmp_path):
    from core.codec import metrics

    src = demo_file("demo_box_turn")
    out = tmp_path / "dme.seamz"
    r = seam("compress", src, "-o", out, "--max-error-cm", "0.02")
    assert r.returncode == 0, r.stderr
    assert "bits per joint-sample" in r.stdout
    back = tmp_path / "dme.bvh"
    r = seam("decompress", out, "-o", back)
    assert r.returncode == 0, r.stderr
    assert metrics.error(load(src), load(back)).max <= 0.02
    # several inputs into a folder, with the seed's codec
    folder = tmp_path / "many"
    r = seam("compress", src, fixture_file("bvh", "sine.bvh"), "-o", folder, "--codec", "seed")
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in folder.iterdir()) == ["demo_box_turn.seamz", "sine.seamz"]
    r = seam("codec-stats", src, "--max-error-cm", "0.05", "--runs", "1", "--json")
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)[0]
    assert row["max_cm"] <= 0.05 and row["bytes"] > 0 and row["ratio"] > 1


def test_codec_stats_refuses_markers_and_goes_on():
    # a TRC file has no skeleton: one line, as seam compress says, not a traceback
    trc = fixture_file("trc", "walk_mm.trc")
    r = seam("codec-stats", trc, fixture_file("bvh", "sine.bvh"), "--runs", "1", "--json")
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    assert "has markers, no skeleton to compress" in r.stderr
    assert [row["clip"] for row in json.loads(r.stdout)] == ["sine"]


def test_decompress_refuses_a_damaged_file_and_keeps_the_target(tmp_path):
    src = fixture_file("bvh", "sine.bvh")
    out = tmp_path / "s.seamz"
    assert seam("compress", src, "-o", out).returncode == 0
    data = bytearray(out.read_bytes())
    data[-20] ^= 0xFF  # inside the payload
    bad = tmp_path / "bad.seamz"
    bad.write_bytes(bytes(data))
    keep = tmp_path / "keep.bvh"
    keep.write_text("mine")
    r = seam("decompress", bad, "-o", keep)
    assert r.returncode == 1 and "checksum" in r.stderr and "Traceback" not in r.stderr
    assert keep.read_text() == "mine"


def test_footslide_and_decompress_with_ik(tmp_path):
    from core import contact
    from core.footslide import foot_slide

    src = demo_file("demo_box_turn")
    r = seam("footslide", src, "--json")
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)[0]
    clip = load(src)
    expect = foot_slide(clip, contact.detect(clip))
    assert row["cm_per_contact_frame"] == pytest.approx(expect.cm_per_contact_frame)
    assert row["contacts"] == len(expect.contacts) and len(row["worst_contacts"]) == 3
    out = tmp_path / "d.seamz"
    assert seam("compress", src, "-o", out, "--max-error-cm", "1").returncode == 0
    plain, fixed = tmp_path / "plain.bvh", tmp_path / "fixed.bvh"
    assert seam("decompress", out, "-o", plain).returncode == 0
    r = seam("decompress", out, "-o", fixed, "--ik")
    assert r.returncode == 0 and "IK:" in r.stdout, r.stderr
    c = contact.detect(clip)
    before = foot_slide(load(plain), c).cm_per_contact_frame
    after = foot_slide(load(fixed), c).cm_per_contact_frame
    assert after < before and after <= expect.cm_per_contact_frame + 0.05


def test_output_into_a_closed_pipe_is_no_traceback():
    p = subprocess.Popen(
        [sys.executable, "-m", "app.cli", "info", fixture_file("bvh", "orders.bvh"), fixture_file("ase", "biped.ase")],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    p.stdout.close()  # the reader is gone before seam writes
    err = p.stderr.read().decode()
    p.wait(timeout=120)
    assert "Traceback" not in err and p.returncode in (0, 1)
