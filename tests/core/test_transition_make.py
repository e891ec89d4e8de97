"""One transition as the sequence makes it (core/transition/make.py): the pieces asked for
only where a search is made, a picked piece joined alone, direct without a database, and
the warnings handed back with the join."""

import numpy as np
import pytest

from core.transition import database, join, make
from core.transition.seams import Seams
from core.transition.warnings import check
from tests.core.transition_fixtures import demo_clips, write_demo_folder


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("make")
    write_demo_folder(root / "data")
    db = database.build([root / "data"], cache_dir=root / "cache")
    a, b = demo_clips(root / "data")
    return db, a, b


def counted(db, a, a_out, b, b_in, mode="search"):
    calls = []

    def find():
        calls.append(1)
        return make.find_pieces(a, a_out, b, b_in, mode, db, 30)

    return find, calls


def test_search_is_the_pieces_found_and_the_warnings_of_its_join(data):
    db, a, b = data
    find, calls = counted(db, a, 230, b, 120)
    j, found = make.transition(a, 230, b, 120, "search", 30, database=db, find=find)
    assert calls == [1] and j.mode == "search" and j.length == 30 and j.pieces
    assert found == check(j.clip, j.first, j.length, a, 230, b, 120)


def test_a_picked_piece_is_joined_alone_and_first(data):
    db, a, b = data
    pieces, g, _, _ = make.find_pieces(a, 230, b, 120, "search", db, 30)
    j, _ = make.transition(a, 230, b, 120, "search", 30, database=db, find=lambda: (pieces, g, [], 30), pick=2)
    assert j.mode == "search" and [id(p) for p in j.pieces[:3]] == [id(pieces[2]), id(pieces[0]), id(pieces[1])]
    alone = join.from_pieces(a, 230, b, 120, [pieces[2]], 30, g, Seams(), False, 1)
    np.testing.assert_array_equal(j.clip.rotations, alone.clip.rotations)


def test_direct_and_no_database_ask_for_no_pieces(data):
    db, a, b = data
    find, calls = counted(db, a, 230, b, 120)
    j, _ = make.transition(a, 230, b, 120, "direct", 30, database=db, find=find)
    assert j.mode == "direct" and j.notes == []
    j2, _ = make.transition(a, 230, b, 120, "graph", 30, database=None, find=find)
    assert j2.mode == "direct" and j2.notes == ["no motion database: joined directly"]
    assert calls == []
    np.testing.assert_array_equal(j.clip.rotations, j2.clip.rotations)


def test_an_unknown_mode_is_refused(data):
    _, a, b = data
    with pytest.raises(ValueError, match="mode is one of"):
        make.transition(a, 230, b, 120, "morph", 30)
