"""Undo and redo of every kind of edit restore the sequence exactly (app/edit.py, through
the state's edit methods, as the panels call them; no window needed)."""

from __future__ import annotations

from app.edit import HISTORY, Edit
from app.state import AppState
from core.sequence import Cut, Sequence, Transition
from tests.conftest import demo_file


def state_with_clips() -> AppState:
    st = AppState()
    st.open_files([demo_file("demo_step_touch"), demo_file("demo_box_turn")])
    return st


def test_undo_and_redo_of_every_kind_of_edit(tmp_path):
    st = state_with_clips()
    a, b = st.bin
    states = [st.edit.sequence]

    def did(label):
        assert st.edit.undo_stack[-1][0] == label
        states.append(st.edit.sequence)

    st.add_cut(a)
    did("add demo_step_touch.bvh")
    st.add_cut(b)
    did("add demo_box_turn.bvh")
    st.add_cut(a, at=1)
    did("add demo_step_touch.bvh")
    edits = [
        ("cut in", lambda s: s.with_cut(0, start=20)),
        ("cut out", lambda s: s.with_cut(2, end=300)),
        ("transition length", lambda s: s.with_transition(0, length=45, searched=45)),
        ("transition mode direct", lambda s: s.with_transition(1, mode="direct")),
        ("seam shape", lambda s: s.with_transition(0, shape="smooth")),
        ("foot lock", lambda s: s.with_transition(1, foot_lock=False)),
        ("foot alternation", lambda s: s.with_transition(0, foot_alternating=False)),
        ("use piece 3", lambda s: s.with_transition(1, pick=2)),
        ("move cut", lambda s: s.move(2, 0)),
        ("delete cut", lambda s: s.remove(1)),
    ]
    for label, edit in edits:
        st.edit_sequence(edit(st.edit.sequence), label)
        did(label)
    # a drag: many intermediate sequences, one step
    st.edit.begin_drag("transition length")
    for L in range(10, 30):
        st.edit.drag_to(st.edit.sequence.with_transition(0, length=L))
    st.edit.end_drag()
    did("transition length")
    n = len(states)
    assert len(st.edit.undo_stack) == n - 1
    for k in range(n - 1, 0, -1):  # every undo restores the state before exactly
        assert st.edit.sequence == states[k]
        st.edit.undo()
    assert st.edit.sequence == states[0] == Sequence()
    assert st.edit.undo() is None
    for k in range(1, n):  # and every redo the state after
        st.edit.redo()
        assert st.edit.sequence == states[k]
    assert st.edit.redo() is None
    st.edit.undo()
    st.edit_sequence(st.edit.sequence.with_cut(0, end=100), "cut out")
    assert st.edit.redo_stack == []  # a new edit after an undo drops what could be redone


def test_history_is_bounded():
    ed = Edit()
    for k in range(HISTORY + 50):
        ed.apply(Sequence((Cut(0, 0, k + 1),)), "cut out")
    assert len(ed.undo_stack) == HISTORY
    for _ in range(HISTORY):
        ed.undo()
    assert ed.sequence == Sequence((Cut(0, 0, 50),))


def test_removing_a_bin_clip_renumbers_the_sequence_and_its_history():
    st = state_with_clips()
    a, b = st.bin
    extra = st.open_files([demo_file("demo_step_touch")])[0]  # clip 2
    st.add_cut(b)
    st.add_cut(extra)
    st.remove(extra)  # in the sequence: refused
    assert extra in st.bin and "delete those cuts first" in st.status
    st.edit_sequence(st.edit.sequence.remove(1), "delete cut")
    st.remove(a)  # clip 0, not in the sequence: gone, the others move down
    assert st.bin == [b, extra]
    assert st.edit.sequence.cuts == (Cut(0, 0, 485),)
    st.edit.undo()  # the cut of `extra` comes back, as clip 1 now
    assert st.edit.sequence.cuts == (Cut(0, 0, 485), Cut(1, 0, 539))
    assert st.edit.sequence.transitions == (Transition(),)
