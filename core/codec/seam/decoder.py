"""The Seam decoder: a payload parsed once, then every frame, or one frame (its block
only): lean, for scrubbing."""

from __future__ import annotations

import math

import numpy as np

from .. import entropy
from ..deflate import inflate
from .layout import _HEAD, _SIDE, CONSTANT, ROTVEC, _Layout, parse_side, side_bound

CHUNK_BLOCKS = 32  # blocks decoded together: bounds the temporaries of long clips, at no cost
# fixed tracks are set apart when their values (columns x frames) reach this: setting them
# apart has a fixed cost that only clips this large win back
FIXED_TRACKS_PAY = 32768


class Decoder:
    """A Seam payload: parsed once; then every frame, or one frame (its block only)."""

    # Whatever the payload, every decoded value is finite: the integers have 32 bits, the
    # steps are finite float32 (checked below), so values stay under 2**31 * 3.4e38; the
    # references are unit quaternions (checked) and rotations are rebuilt by sqrt of a
    # clamped value, sin, and a normalisation that maps zero to the identity. (The tests
    # corrupt payloads and check it.) So the container skips its finiteness pass.
    finite = True

    def __init__(self, payload: bytes, params: dict, skeleton):
        pv = memoryview(payload)
        tag, self.block, nt, self.n = _HEAD.unpack_from(pv, 0)
        if tag != b"SEAM" or self.block < 1:
            raise ValueError("not a Seam payload")
        flag, stored = _SIDE.unpack_from(pv, _HEAD.size)
        s0 = _HEAD.size + _SIDE.size
        if flag not in (0, 1) or s0 + stored > len(payload):
            raise ValueError("the side information is damaged")
        mv = pv[s0 : s0 + stored]
        if flag:  # inflated no further than the most that nt tracks and n frames can need
            mv = memoryview(inflate(mv, side_bound(nt, self.n, self.block)))
        nb = (self.n + self.block - 1) // self.block
        sizes = {"tracks": nt, "blocks": nb}
        self.skeleton_like = skeleton
        side = parse_side(mv, sizes, self._derive)
        kinds, joints, steps, refs = self._kinds, self._joints, side["steps"], side["refs"].reshape(-1, 4)
        C = self.columns = self.layout.columns
        code = side["code"]
        # the stream's columns sorted by predictor order, the constant ones (code 3) last
        order = np.argsort(code, kind="stable")
        a1, a2, cc, bad = np.searchsorted(code[order], [1, 2, CONSTANT, CONSTANT + 1]).tolist()
        if bad != C:
            raise ValueError("bad coding parameters")
        self.order_starts = a1, a2
        self.coded, self.const_cols = order[:cc], order[cc:]
        self.source = np.argsort(order)  # layout column -> its place in [coded..., constant...]
        self.base = side["base"]
        self.coded_base = self.base[self.coded]
        self.k3 = side["k3"].reshape(3, cc).astype(np.int32)
        starts = side["starts"].reshape(nb + 1, 2)
        nu, nl, ne = side["lengths"].tolist()
        off = s0 + stored
        if off + nu + nl + ne != len(payload) or ne % 4:
            raise ValueError("the streams do not fill the payload")
        self.ubytes = np.frombuffer(pv, np.uint8, nu, off)
        self.lbytes = np.frombuffer(pv, np.uint8, nl, off + nu)
        self.escaped = np.frombuffer(pv, "<u4", ne // 4, off + nu + nl)
        self.starts = starts.tolist()  # [first unary bit, first escape] of each block
        if not (starts[1:] >= starts[:-1]).all() or self.starts[-1][0] > 8 * nu or self.starts[-1][1] > ne // 4:
            raise ValueError("the block table does not match the streams")
        if cc and int(self.k3.max()) > entropy.MAX_K:
            raise ValueError("bad coding parameters")
        self.tables = entropy.block_tables(self.k3, self.block)
        self.row_widths = self.k3.sum(axis=1).tolist()
        self._split_fixed_tracks(skeleton, kinds, joints, steps, refs, code == CONSTANT)

    def _derive(self, name: str, value: np.ndarray, sizes: dict) -> None:
        """What the side information's later fields need from the earlier ones, checked as
        they come: the layout is made once the references are in."""
        if name == "kinds":
            self._kinds = value.tolist()  # (a few dozen tracks: plain lists, faster than numpy calls)
            sizes["refs"] = sum(k <= ROTVEC for k in self._kinds)
        elif name == "joints":
            self._joints = value.tolist()
            if self._joints and max(self._joints) >= self.skeleton_like.n_joints:
                raise ValueError("a track is on a joint the skeleton lacks")
        elif name == "steps":
            if not all(map(math.isfinite, value.tolist())):
                raise ValueError("a track's step is not finite")
            self._steps = value
        elif name == "refs":
            refs = value.reshape(-1, 4)
            if not all(abs(w * w + x * x + y * y + z * z - 1.0) < 2e-3 for w, x, y, z in refs.tolist()):
                raise ValueError("a track's reference is not a unit quaternion")
            self.layout = _Layout(self.skeleton_like, self._kinds, self._joints, self._steps, refs)
            sizes["columns"] = self.layout.columns
        elif name == "code":
            sizes["coded"] = int((value != CONSTANT).sum())

    def _split_fixed_tracks(self, skeleton, kinds, joints, steps, refs, constant):
        """A track whose every column is constant (a joint that never moves, or the offset
        that every joint of some BVH files carries as channels) is decoded once, into the
        pose the other tracks are written over; the rest go through `varying`, a layout of
        theirs alone (beemsoft_60: 26 of 44 tracks fixed). Where that would save less than
        it costs, `varying` is the whole layout and the pose the rest pose."""
        full = self.layout
        steps_c = full.column_steps
        self.coded_steps = steps_c[self.coded]
        fixed_columns = 0
        if len(self.const_cols) * self.n >= FIXED_TRACKS_PAY:  # (else too few, whichever they are)
            moving = np.zeros(len(kinds), bool)
            moving[full.column_keys[~constant] >> 2] = True
            fixed_columns = full.columns - int(np.count_nonzero(moving[full.column_keys >> 2]))
        if fixed_columns * self.n < FIXED_TRACKS_PAY:
            self.varying, self.pose = full, None
            self.coded_rows, self.const_rows = self.coded, self.const_cols
            self.const_values = (self.base[self.const_cols] * steps_c[self.const_cols])[:, None]
            self.var_source, self.var_steps = self.source, steps_c
            return
        keep = np.flatnonzero(moving)
        self.varying = _Layout(
            skeleton, [kinds[t] for t in keep], [joints[t] for t in keep], steps[keep], refs[keep[keep < len(refs)]]
        )
        # each varying column's place in the full layout, by its key (4 track + component)
        var_keys = keep[self.varying.column_keys >> 2] * 4 + (self.varying.column_keys & 3)
        where = np.empty(4 * len(kinds), np.int64)
        where[full.column_keys] = np.arange(full.columns)
        var_columns = where[var_keys]
        self.var_source = self.source[var_columns]  # (frame(): each varying column in its x)
        self.var_steps = steps_c[var_columns]
        row = np.full(full.columns, -1, np.int64)
        row[var_columns] = np.arange(len(var_keys))
        self.coded_rows = row[self.coded]  # (a coded column is never on a fixed track)
        held = self.const_cols[row[self.const_cols] >= 0]  # constant columns of varying tracks
        self.const_rows = row[held]
        self.const_values = (self.base[held] * steps_c[held])[:, None]
        # the pose: every track at its base value (the varying ones are written over it)
        rot, tr = np.empty((1, skeleton.n_joints, 4)), np.empty((1, skeleton.n_joints, 3))
        full.motion_of_rows((self.base * steps_c)[:, None], rot, tr)
        self.pose = rot[0], tr[0]

    def _low_start(self, f: int) -> int:
        """The first bit of frame f's low bits: rows have a fixed width per position class."""
        b, t = divmod(f, self.block)
        w0, w1, w2 = self.row_widths
        return b * self.tables[4] + (0 if t == 0 else w0 + w1 * (t > 1) + w2 * max(t - 2, 0))

    def _residuals(self, f0: int, f1: int, whole_blocks: bool = False) -> np.ndarray:
        """Residuals of the coded columns for frames f0..f1-1, f0 on a block start (with
        `whole_blocks`, padded to a whole number of blocks)."""
        b0, b1 = f0 // self.block, (f1 + self.block - 1) // self.block
        u0, e0 = self.starts[b0]
        u1, e1 = self.starts[b1]
        l0, l1 = self._low_start(f0), self._low_start(f1)
        ub = self.ubytes[u0 >> 3 : (u1 + 7) >> 3]
        lb = self.lbytes[l0 >> 3 : (l1 + 7) >> 3]
        return entropy.decode(
            ub,
            lb,
            self.escaped[e0:e1],
            int(u0 & 7),
            l0 & 7,
            f0,
            f1 - f0,
            self.k3,
            len(self.coded),
            self.block,
            self.tables,
            whole_blocks,
        )

    def _rows(self, f0: int, f1: int) -> np.ndarray:
        """Values (columns, f1 - f0) of the varying tracks in their layout's order, integers
        times their steps, one row a column (each group's components are then contiguous,
        faster than frames as rows); f0 on a block start."""
        v = np.empty((self.varying.columns, f1 - f0))
        if len(self.coded):
            r = self._residuals(f0, f1, whole_blocks=True)  # one (blocks, B, coded) array
            entropy.integrate(r.reshape(-1, self.block, r.shape[1]), self.coded_base, self.order_starts)
            v[self.coded_rows] = (r[: f1 - f0] * self.coded_steps).T
        if len(self.const_rows):
            v[self.const_rows] = self.const_values
        return v

    def all(self):
        """Local rotations (F, J, 4) and translations (F, J, 3) of every frame, decoded
        CHUNK_BLOCKS blocks at a time (the temporaries stay small on long clips)."""
        J = self.skeleton_like.n_joints
        rot, tr = np.empty((self.n, J, 4)), np.empty((self.n, J, 3))
        rows = CHUNK_BLOCKS * self.block
        for f0 in range(0, self.n, rows):
            f1 = min(self.n, f0 + rows)
            self.varying.motion_of_rows(self._rows(f0, f1), rot[f0:f1], tr[f0:f1], self.pose)
        return rot, tr

    def frame(self, f: int):
        b0 = (f // self.block) * self.block
        r = self._residuals(b0, f + 1)  # (t + 1, coded) for the frame's block, up to it
        t = f - b0
        # the integration's last row alone: order 1 sums, order 2 weighs r_u by t - u + 1
        a1, a2 = self.order_starts
        x = np.empty(len(self.coded) + len(self.const_cols), np.int64)
        cc = len(self.coded)
        x[:a1] = r[t, :a1]
        x[a1:a2] = r[:, a1:a2].sum(axis=0)
        x[a2:cc] = r[0, a2:] + (np.arange(t, 0, -1) @ r[1:, a2:] if t else 0)
        x[:cc] += self.coded_base
        x[cc:] = self.base[self.const_cols]
        J = self.skeleton_like.n_joints
        rot, tr = np.empty((1, J, 4)), np.empty((1, J, 3))
        self.varying.motion_of_rows((x[self.var_source] * self.var_steps)[:, None], rot, tr, self.pose)
        return rot[0], tr[0]
