"""Broken, truncated and hostile files: a FormatError naming file, line and what was
expected; never another exception, never a hang."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core.io import FormatError, load, loads
from tests.conftest import source, source_id

GOOD = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Leg
\t{
\t\tOFFSET 0 -10 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -10 0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.033333
0 90 0 0 0 0 10 0 0
0 90 0 0 0 0 20 0 0
0 90 0 0 0 0 30 0 0
"""


def refuse(text, line=None, *words, name="bad.bvh"):
    data = text.encode() if isinstance(text, str) else text
    with pytest.raises(FormatError) as e:
        loads(data, name)
    err = e.value
    assert err.path == name
    if line is not None:
        assert err.line == line, str(err)
    for w in words:
        assert w in err.message, str(err)
    assert str(err).startswith(f"{name}:")
    return err


def test_good_one_loads():
    assert loads(GOOD.encode(), "good.bvh").n_frames == 3


def test_empty_file():
    refuse("", 1, "empty")
    refuse("  \n\n", 1, "empty")


def test_binary_garbage():
    refuse(bytes(range(256)) * 4, 1)
    refuse(b"HIERARCHY\nROOT a\n{\x00\x01\x02", 3, "binary")


def test_truncated_hierarchy():
    text = GOOD[: GOOD.index("\t\tEnd Site")]
    refuse(text, 9, "file ends inside 'Leg'", "opened at line 6")
    refuse(GOOD[: GOOD.index("\t\tEnd Site")] + "MOTION\n", 10, "MOTION comes inside 'Leg'")


def test_truncated_motion():
    text = GOOD[: GOOD.rindex("30 0 0")]
    refuse(text, 21, "row has 6 values, expected 9", "ends inside motion row 3 of the 3 declared (truncated?)")


def test_truncated_in_header():
    refuse(GOOD[: GOOD.index("Frame Time")], 17, "Frame Time")
    refuse(GOOD[: GOOD.index("MOTION")] + "MOTION\n", 16, "file ends where 'Frames:'")
    # with no MOTION at all, the hierarchy is a rest pose (tests/core/test_wild.py)


@pytest.mark.parametrize(
    "row,words",
    [
        ("0 90 0 0 0 0 20 0", ("row has 8 values, expected 9",)),
        ("0 90 0 0 0 0 20 0 0 7", ("row has 10 values, expected 9",)),
        ("0 90 0 0 zero 0 20 0 0", ("value 5 is 'zero', expected a number",)),
        ("0 90 0 0 nan 0 20 0 0", ("value 5 is nan",)),
        ("0 90 0 0 0 0 inf 0 0", ("value 7 is inf",)),
        ("0 90 0 0 0 0 -Infinity 0 0", ("value 7 is -Infinity",)),
        ("0 90 0 0 0 0 1.#QNAN 0 0", ("value 7",)),
    ],
)
def test_bad_row(row, words):
    text = GOOD.replace("0 90 0 0 0 0 20 0 0", row)
    refuse(text, 20, *words)


def test_frames_larger_than_rows():
    refuse(GOOD.replace("Frames: 3", "Frames: 5"), 21, "'Frames: 5' but the file has only 3")
    refuse(GOOD.replace("Frames: 3", "Frames: 1000000000000"), None, "Frames")


def test_more_rows_than_frames_reads_the_declared_frames():
    clip = loads(GOOD.replace("Frames: 3", "Frames: 2").encode(), "more.bvh")
    assert clip.n_frames == 2 and "1 motion row more than 'Frames: 2'" in clip.notes[0]


@pytest.mark.parametrize(
    "bad,line,words",
    [
        ("Frames: three", 17, ("whole number",)),
        ("Frames: -2", 17, ("0 or more",)),
        ("Frame Time: 0", 18, ("positive",)),
        ("Frame Time: nan", 18, ("finite",)),
    ],
)
def test_bad_motion_header(bad, line, words):
    key = bad.split(":")[0] + ":"
    old = next(row for row in GOOD.splitlines() if row.startswith(key))
    refuse(GOOD.replace(old, bad), line, *words)


def test_unknown_channel():
    refuse(
        GOOD.replace("CHANNELS 3 Zrotation Xrotation Yrotation", "CHANNELS 3 Zrotation Xrotation Wrotation"),
        9,
        "unknown channel 'Wrotation'",
    )


def test_channel_count_mismatch():
    refuse(GOOD.replace("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"), 9, "says 4 but lists 3")


def test_duplicate_joint_name():
    refuse(GOOD.replace("JOINT Leg", "JOINT Hips"), 6, "duplicate joint name 'Hips'", "line 2")


def test_unbalanced_braces():
    refuse(GOOD.replace("\t\t}\n\t}\n}\n", "\t\t}\n}\n"), 15, "MOTION comes inside 'Hips'")  # one too few
    refuse(GOOD.replace("MOTION", "}\nMOTION"), 16, "expected ROOT or MOTION, got '}'")  # one too many
    refuse(
        GOOD.replace("\t{\n\t\tOFFSET 0 -10 0\n\t\tCHANNELS", "\t\tOFFSET 0 -10 0\n\t\tCHANNELS"),
        7,
        "expected '{' after JOINT Leg",
    )


def test_bad_offset():
    refuse(GOOD.replace("OFFSET 0 -10 0\n\t\tCHANNELS", "OFFSET 0 -10\n\t\tCHANNELS"), 8, "OFFSET with 3 numbers")
    refuse(GOOD.replace("OFFSET 0 -10 0\n\t\tCHANNELS", "OFFSET 0 x 0\n\t\tCHANNELS"), 8, "number")


def test_not_a_capture_file():
    refuse("hello world\n", 1, "not a BVH, ASE, TRC or C3D", name="notes.txt")
    refuse("hello world\n", 1, "expected HIERARCHY, got 'hello'", name="notes.bvh")


def test_missing_file(tmp_path):
    with pytest.raises(FormatError, match="cannot open"):
        load(tmp_path / "nothing.bvh")


def test_deep_nesting_is_not_a_crash():
    depth = 5000
    text = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    for k in range(depth):
        text += f"JOINT j{k}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
    text += "}\n" * (depth + 1) + f"MOTION\nFrames: 1\nFrame Time: 1\n{' '.join(['0'] * 3 * (depth + 1))}\n"
    clip = loads(text.encode(), "deep.bvh")
    assert clip.n_joints == depth + 1
    from core.io import bvh

    assert bvh.dumps(clip).count("JOINT") == depth


def test_ase_bad_input():
    ase_head = "*3DSMAX_ASCIIEXPORT\t200\n"
    refuse(ase_head + "*SCENE {\n*SCENE_FIRSTFRAME 0\n", None, "file ends inside", name="a.ase")
    refuse(ase_head + "}\n", 2, "without a matching", name="a.ase")
    refuse(ase_head + "*SCENE {\n*SCENE_LASTFRAME x\n}\n", 3, "expected a number", name="a.ase")
    refuse(ase_head + '*GEOMOBJECT {\n*NODE_NAME "a"\n}\n', 2, "no *NODE_TM", name="a.ase")
    refuse(
        ase_head
        + "*SCENE {\n*SCENE_FIRSTFRAME 0\n*SCENE_LASTFRAME 1000000000\n}\n"
        + '*HELPEROBJECT {\n*NODE_NAME "a"\n*NODE_TM {\n*TM_ROW0 1 0 0\n*TM_ROW1 0 1 0\n'
        "*TM_ROW2 0 0 1\n*TM_ROW3 0 0 0\n}\n}\n",
        None,
        "too large",
        name="a.ase",
    )
    refuse(ase_head + "plain text\n", 2, "*KEYWORD", name="a.ase")


# --- mutations of whole files: a clean load or a FormatError, nothing else -------------

SMALL = [
    "fixture:bvh/two_roots.bvh",
    "fixture:bvh/sine.bvh",
    "fixture:ase/biped.ase",
    "fixture:trc/walk_mm.trc",
    "fixture:trc/balance_m.trc",
    "fixture:c3d/markers.c3d",
    "fixture:c3d/markers_int.c3d",
    "corpus:bvh/bvhio_example.bvh",
    "corpus:bvh/fairmotion_sinusoidal.bvh",
    "corpus:ase/assimp_anim2.ASE",
    "corpus:ase/assimp_CameraRollAnim.ase",
    "corpus:trc/osim_leg39_swing_short.trc",
]


def _mutate(data: bytes, ops) -> bytes:
    for kind, a, b in ops:
        if not data:
            break
        i = a % len(data)
        if kind == "flip":
            data = data[:i] + bytes([data[i] ^ (1 << (b % 8))]) + data[i + 1 :]
        elif kind == "byte":
            data = data[:i] + bytes([b % 256]) + data[i + 1 :]
        elif kind == "truncate":
            data = data[:i]
        else:
            lines = data.split(b"\n")
            k = a % len(lines)
            if kind == "delete_line":
                del lines[k]
            else:
                lines.insert(k, lines[(k + b) % len(lines)])
            data = b"\n".join(lines)
    return data


ops = st.lists(
    st.tuples(
        st.sampled_from(["flip", "byte", "truncate", "delete_line", "dup_line"]),
        st.integers(0, 10**9),
        st.integers(0, 10**6),
    ),
    min_size=1,
    max_size=4,
)


@pytest.mark.parametrize("name", SMALL, ids=[source_id(n) for n in SMALL])
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(ops=ops)
def test_mutated_file_loads_or_is_refused(name, ops):
    path = source(name)
    name = path.name
    data = _mutate(path.read_bytes(), ops)
    _loads_or_refused(data, name)


# a refusal is the reader's judgement of the file; one of these behind it is a reader bug
INTERNAL = (IndexError, KeyError, TypeError, AttributeError, ArithmeticError, AssertionError, NameError)


def _declared_frames(data: bytes, motion) -> int | None:
    """How many frames the file says it has (BVH Frames:, TRC rows as OpenSim counts them,
    ASE's scene range), or None where it does not say."""
    import re

    if motion.format == "bvh":  # no MOTION, or Frames: 0: the rest pose, one frame
        # as the reader takes it: the key in any case ('frames:' is forgiven), at a line's start
        m = re.search(rb"(?im)^[ \t]*frames[ \t]*:[ \t]*(\d+)", data)
        return max(int(m.group(1)), 1) if m else 1
    if motion.format == "ase":
        from core.io import ase

        text = ase.decode(data)
        a = re.search(r"\*SCENE_FIRSTFRAME\s+(-?\d+)", text)
        b = re.search(r"\*SCENE_LASTFRAME\s+(-?\d+)", text)
        return int(b.group(1)) - int(a.group(1)) + 1 if a and b else None
    return None


def _loads_or_refused(data: bytes, name: str) -> None:
    """Either a FormatError naming the file that is no reader bug dressed up, or a motion
    that is whole: finite, its frame count the file's own, its FK finite."""
    from core import fk

    try:
        motion = loads(data, name)
    except FormatError as e:
        assert e.path == name and e.message
        assert not isinstance(e.__cause__, INTERNAL), f"a reader bug behind the refusal: {e.__cause__!r}"
        return
    declared = _declared_frames(data, motion)
    if declared is not None:
        assert motion.n_frames == declared
    if hasattr(motion, "names") and not hasattr(motion, "skeleton"):  # markers
        assert motion.positions.ndim == 3 and motion.positions.shape[0] == motion.n_frames
        return
    assert np.isfinite(motion.rotations).all() and np.isfinite(motion.translations).all()
    assert np.isfinite(fk.positions(motion)).all()
