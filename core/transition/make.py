"""One transition of a sequence, from the cut points to the joined frames: the entry point
core/sequence.py calls once per transition. Takes A up to its out-point and B from its
in-point, the mode asked for, the length, the seams, the database and the pieces found for
the cut (`find`, which the caller may cache); hands back the Join (assembly.py) and its
warnings (warnings.py).

search, graph  the pieces found (find_pieces: join.find or graph.find), the `pick`-th alone
               where one is picked, else the best averaged; joined through them
               (join.from_pieces) unless they are not usable (piece.usable) or pop where
               the direct join pops less (join.unless_it_pops)
learned        the frames a model trained on the user's clips makes (learned.joined,
               core.learn), unless the model is not for this clip or this length, or its
               frames pop where the direct join pops less; with a database, its frames
               moved part of the way to the searched piece (learned.piece_weight_for)
direct         join.direct; also what the others fall back to, and what a transition is
               without a motion database (search, graph) or a model (learned)
"""

from __future__ import annotations

from collections.abc import Callable

from ..clip import Clip
from ..learn.model import Model
from . import graph, join, learned
from .assembly import Join
from .database import Database, Group
from .ends import Ends
from .piece import usable
from .seams import Seams
from .warnings import Warning, check

MODES = ("direct", "search", "graph", "learned")

# what a search finds: the pieces (best first), the group searched, notes, the length
Found = tuple[list, Group | None, list[str], int]


def find_pieces(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    mode: str,
    database: Database | Group,
    length: int | None = None,
    top_k: int = join.TOP_K,
) -> Found:
    """The pieces of a transition of `mode` from A's frame a_out to B's frame b_in, searched
    for `length` frames (None: the best piece chooses): the database's pieces for "search"
    (join.find), the motion graph's paths for "graph" (graph.find)."""
    finder = join.find if mode == "search" else graph.find
    return finder(a, a_out, b, b_in, database, length, top_k=top_k)


def transition(
    a: Clip,
    a_out: int,
    b: Clip,
    b_in: int,
    mode: str = "search",
    length: int | None = None,
    seams: Seams = Seams(),
    database: Database | None = None,
    find: Callable[[], Found] | None = None,
    pick: int | None = None,
    average_k: int = join.AVERAGE,
    ends: Ends | None = None,
    held_to: tuple[Clip, int, Clip, int] | None = None,
    top_k: int = join.TOP_K,
    model: Model | None = None,
) -> tuple[Join, list[Warning]]:
    """The transition from A's frame a_out to B's frame b_in in `mode` ("direct", "search" or
    "graph"), `length` frames long (None: chosen, by the best piece or by join.direct), and
    its warnings. `find()` gives the pieces (Found), called only where a search is made;
    by default find_pieces() for `length` (the best `top_k`). `pick`: the rank of the one piece to join
    through alone (None: the first `average_k` are averaged). `ends`: ends.ends_of() the
    same cut points, if known. `held_to`: the clips and cut points the join's pops and
    warnings are held to, where A and B are the context cut from them (default: A and B).
    `model`: the in-betweening model of mode "learned" (core.learn). B is never fixed here
    (an in-betweening target is join.searched's)."""
    if mode not in MODES:
        raise ValueError(f"a transition's mode is one of {', '.join(MODES)}, not {mode!r}")
    held = held_to if held_to is not None else (a, a_out, b, b_in)
    notes: list[str] = []
    result: Join | None = None
    warnings: list[Warning] | None = None
    group = database.group_for(a.skeleton, a) if database is not None else None
    if mode == "learned":
        if model is None:
            notes.append("no in-betweening model: joined directly")
        elif not learned.usable(model, a, length, notes):
            pass
        else:
            L = learned.length_of(model, length)
            result = learned.joined(a, a_out, b, b_in, model, L, seams, group=group, notes=notes, ends=ends)
            result, warnings = join.unless_it_pops(
                result,
                *held,
                lambda: join.direct(a, a_out, b, b_in, length, seams, group=group, notes=list(notes), ends=ends),
                "the model's frames",
            )
    if mode in ("search", "graph") and database is None:
        notes.append("no motion database: joined directly")
    elif mode in ("search", "graph"):
        assert database is not None
        found = find() if find is not None else find_pieces(a, a_out, b, b_in, mode, database, length, top_k)
        pieces, g, found_notes, found_length = found
        notes += found_notes
        if g is not None and usable(pieces, notes):
            use = list(pieces)
            average = average_k
            if pick is not None and pick < len(use):
                use = [use[pick]] + use[:pick] + use[pick + 1 :]
                average = 1
            L = length if length is not None else found_length
            result = join.from_pieces(a, a_out, b, b_in, use, L, g, seams, False, average, mode, notes, ends)
            result, warnings = join.unless_it_pops(
                result,
                *held,
                lambda: join.direct(a, a_out, b, b_in, length, seams, group=g, notes=list(notes), ends=ends),
            )
    if result is None:
        result = join.direct(a, a_out, b, b_in, length, seams, group=group, notes=notes, ends=ends)
    if warnings is None:
        warnings = check(result.clip, result.first, result.length, *held)
    return result, warnings
