"""What the editor shows of rigs (issue 24): a clip's rig family and the body-part map
core.parts finds for it (the Clip Bin), and the frames of each rig family a motion
database holds (the Sequence panel). Each is found once, when the clip or the database
arrives, and kept: never in the frame loop."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from typing import NamedTuple

from core import parts
from core.clip import Clip


@dataclass(frozen=True)
class Rig:
    """A clip's rig family (core.parts.family) and its body-part map: (bone, joint, how)
    rows of Parts.table(), none when the map was not found (`problem` says why)."""

    family: str
    table: tuple[tuple[str, str, str], ...] = ()
    problem: str | None = None

    @property
    def label(self) -> str:
        """The family and how much of the body the map covers, short enough for the bin."""
        return f"{self.family} ({len(self.table)} bones)" if self.table else f"{self.family}, no map"

    def tooltip(self) -> str:
        if not self.table:
            return f"rig family {self.family}\nno body-part map: {self.problem}"
        rows = "\n".join(f"{b}: {j} ({how})" for b, j, how in self.table)
        return f"rig family {self.family}; its body-part map, VRM bone: joint (found by)\n{rows}"


def rig_of(motion) -> Rig | None:
    """The Rig of a clip (None for markers, which have no skeleton). A rig no rule of
    core.parts foresaw is a Rig with its problem: the bin says so and goes on."""
    if not isinstance(motion, Clip):
        return None
    try:
        family = parts.family(motion.skeleton)
    except Exception as e:  # the editor must survive any rig a file brings
        return Rig("other", (), f"{type(e).__name__}: {e}")
    try:
        return Rig(family, tuple(parts.of_clip(motion).table()))
    except parts.PartsError as e:
        return Rig(family, (), str(e))
    except Exception as e:
        return Rig(family, (), f"{type(e).__name__}: {e}")


class Held(NamedTuple):
    """What a motion database holds of one rig family: its frames (the left/right mirrors
    of its clips included, `mirrored` of them) and its clips (read from files)."""

    family: str
    frames: int
    clips: int
    mirrored: int


def database_families(database) -> list[Held]:
    """What a motion database holds of each rig family, most frames first. A database
    group holds the clips of one skeleton; its family is read from that skeleton's names."""
    held: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0])
    for group in database.groups.values():
        try:
            family = parts.family(group.skeleton)
        except Exception:  # as rig_of: any rig a file brings
            family = "other"
        h = held[family]
        h[0] += int(group.n_frames)
        for e in group.entries:
            h[1] += not e.mirrored
            h[2] += e.n if e.mirrored else 0
    return sorted((Held(f, *h) for f, h in held.items()), key=lambda r: (-r.frames, r.family))
