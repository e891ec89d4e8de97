"""core.transition.warnings on joins of the project's own demo phrases: what an ordinary
join says (nothing of floors or flights), a B standing on a box, a forced pop, and the same
joins at 30, 60 and 120 fps saying the same things."""

import pytest

from core import demo
from core.transition import join
from core.transition.warnings import KINDS, Warning, check


def lifted(clip, cm: float):
    """The clip with its root `cm` higher (a box under B's feet)."""
    tr = clip.translations.copy()
    tr[:, 0, 1] += cm / clip.cm_per_unit
    return clip.with_motion(clip.rotations, tr)


def joined(fps: float, b_lift_cm: float = 0.0, length_s: float = 0.5):
    """A direct join of step-touch at 3.3 s into box-turn at 0.8 s, length in seconds."""
    a, b = demo.step_touch(fps).clip, demo.box_turn(fps).clip
    if b_lift_cm:
        b = lifted(b, b_lift_cm)
    a_out, b_in = int(3.3 * fps), int(0.8 * fps)
    j = join.direct(a, a_out, b, b_in, max(1, int(round(length_s * fps))))
    return j, check(j.clip, j.first, j.length, a, a_out, b, b_in)


def kinds(ws) -> list[str]:
    return [w.kind for w in ws]


def test_an_ordinary_flat_join_has_no_floor_and_no_flight():
    j, ws = joined(60)
    assert "floor" not in kinds(ws) and "flight" not in kinds(ws), ws
    for w in ws:  # whatever else it says is about the transition, in the joined numbering
        assert j.first - 1 <= w.frames[0] <= w.frames[1] <= j.first + j.length


def test_b_on_a_box_is_a_floor_warning():
    j, ws = joined(60, b_lift_cm=30.0)
    floor = [w for w in ws if w.kind == "floor"]
    assert len(floor) == 1, ws
    assert "30 cm above" in floor[0].detail
    assert floor[0].frames == (j.first, j.first + j.length - 1)
    _, ws = joined(60, b_lift_cm=-12.0)  # and a floor lower than A's
    assert any(w.kind == "floor" and "12 cm below" in w.detail for w in ws), ws
    _, ws = joined(60, b_lift_cm=2.0)  # a floor a capture's error away is the same floor
    assert "floor" not in kinds(ws)


def test_a_forced_velocity_jump_pops_and_names_the_joint():
    j, ws = joined(60, length_s=1 / 60)  # one frame between two far-apart poses
    pops = [w for w in ws if w.kind == "pop"]
    assert len(pops) == 1, ws
    p = pops[0]
    assert p.joint in j.clip.skeleton.names and p.joint in p.detail
    assert j.first - 1 <= p.frames[0] <= p.frames[1] <= j.first + j.length
    _, calm = joined(60, length_s=1.2)  # the same cut given time: no pop
    assert "pop" not in kinds(calm), calm


@pytest.mark.parametrize(
    "lift, length_s, want",
    [(0.0, 0.5, set()), (30.0, 0.5, {"floor"}), (0.0, 1 / 30, {"pop"})],
    ids=["flat", "box", "pop"],
)
def test_the_same_join_at_30_60_and_120_fps_says_the_same(lift, length_s, want):
    seen = {}
    for fps in (30, 60, 120):
        j, ws = joined(fps, lift, length_s)
        seen[fps] = kinds(ws)
        for w in ws:  # frames are the joined clip's, at its own rate
            assert 0 <= w.frames[0] <= w.frames[1] < j.clip.n_frames
    assert seen[30] == seen[60] == seen[120], seen
    assert want <= set(seen[60]) and "flight" not in seen[60]


def test_warnings_print_as_json_and_shift():
    w = Warning("pop", (10, 12), "Head accelerates 3.0x", "Head")
    assert w.as_json() == {"kind": "pop", "frames": [10, 12], "detail": "Head accelerates 3.0x"}
    assert w.shifted(5).frames == (15, 17) and w.shifted(5).joint == "Head"
    _, ws = joined(60, b_lift_cm=30.0)
    assert [w.kind for w in ws] == sorted((w.kind for w in ws), key=KINDS.index)


def test_an_inbetweening_target_of_one_frame_tells_no_floor():
    """A one-frame B (an in-betweening target) has no floor of its own to compare."""
    clip = demo.walk(12, 60).clip
    a, b = clip.slice(0, 200), lifted(clip.slice(230, 231), 30.0)
    j = join.direct(a, 199, b, 0, 30, b_fixed=True)
    ws = check(j.clip, j.first, j.length, a, 199, b, 0)
    assert "floor" not in kinds(ws)
