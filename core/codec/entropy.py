"""Entropy stage of the Seam codec: integer columns to prediction residuals, and residuals
to Rice codes, both ways vectorised (numpy, no loop over symbols).

Frames are cut into blocks that decode on their own (scrubbing decodes one block). In a
block, sample 0 of each column is coded against the column's base value, sample 1 by a
first difference, the rest by the column's fixed polynomial predictor (order 0, 1 or 2,
as FLAC's). Constant columns are not coded at all.

Rice codes, split in two bit streams so that both decode without a sequential parse:
the quotient of each symbol in unary (zeros, then a one) in one stream, its k low bits in
the other, least significant bit first (a code at bit o is then the little-endian 32-bit
word at byte o // 8, shifted right by o % 8: one unaligned load). Symbols go row by row
(frame by frame), each column with its own k for each of the three positions (sample 0,
sample 1, the rest). A quotient of ESCAPE or more is written
as ESCAPE zeros and a one, its value then raw in RAW_BITS low bits. Chosen over an ANS
coder with Laplace models: barely larger on our clips and several times faster to decode.
"""

from __future__ import annotations

import numpy as np

ESCAPE = 24
RAW_BITS = 25  # an escaped residual: |r| < 2**24
MAX_K = 20


def residuals(n: np.ndarray, base: np.ndarray, orders: np.ndarray, block: int) -> np.ndarray:
    """Residuals (F, C) of integer columns n (F, C): per block, r[0] = n[0] - base,
    r[1] = n[1] - n[0] (or - base for order 0), r[t>=2] = the order's prediction error."""
    F, C = n.shape
    r = np.empty_like(n)
    for b0 in range(0, F, block):
        x = n[b0 : b0 + block]
        out = r[b0 : b0 + block]
        out[0] = x[0] - base
        if len(x) > 1:
            d1 = x[1:] - x[:-1]
            d2 = d1[1:] - d1[:-1]
            for order in (0, 1, 2):
                cols = orders == order
                if not cols.any():
                    continue
                if order == 0:
                    out[1:, cols] = x[1:, cols] - base[cols]
                elif order == 1:
                    out[1:, cols] = d1[:, cols]
                else:
                    out[1, cols] = d1[0, cols]
                    out[2:, cols] = d2[:, cols]
    return r


# From this many values in a frame row (blocks x columns summed), integrate adds row to row
# in a Python loop over a (B, blocks, columns) copy: np.cumsum along the frame axis is a
# serial loop over every column; adding contiguous rows is vectorised, and pays once a row
# holds about this many values (below it the loop's overhead wins).
ROW_LOOP_MIN = 1024


def integrate(r: np.ndarray, base: np.ndarray, order_starts) -> np.ndarray:
    """Inverse of `residuals` for whole blocks stacked as (nb, B, C) (or one block (B, C)),
    in place. Columns must come sorted by order (0s, then 1s, then 2s): each is a slice,
    and order_starts = (first column of order 1, first of order 2)."""
    one = r.ndim == 2
    if one:
        r = r[None]
    a1, a2 = order_starts
    nb, B, C = r.shape
    dt = r.dtype  # summed in the array's own type (int32 in the decoder: less memory traffic)
    if C > a1 and B > 1 and nb * (C - a1) >= ROW_LOOP_MIN:
        t = np.ascontiguousarray(r[:, :, a1:].transpose(1, 0, 2))  # (B, nb, columns of order 1, 2)
        if C > a2:  # order 2: first differences from sample 1 on
            t2 = t[:, :, a2 - a1 :]
            for i in range(2, B):
                np.add(t2[i], t2[i - 1], out=t2[i])
        for i in range(1, B):  # orders 1 and 2: the values (sample 0 holds x0 - base)
            np.add(t[i], t[i - 1], out=t[i])
        r[:, :, a1:] = t.transpose(1, 0, 2)
    else:
        if C > a2 and B > 1:
            np.cumsum(r[:, 1:, a2:], axis=1, out=r[:, 1:, a2:], dtype=dt)
        if C > a1:
            np.cumsum(r[:, :, a1:], axis=1, out=r[:, :, a1:], dtype=dt)
    r += base.astype(dt, copy=False)
    return r[0] if one else r


def best_orders(n: np.ndarray) -> np.ndarray:
    """Per column, the predictor order (0, 1, 2) with the smallest sum of log-magnitudes."""
    if n.shape[0] < 3:
        return np.ones(n.shape[1], dtype=np.int64)
    c0 = n - np.round(np.median(n, axis=0))
    c1 = np.diff(n, axis=0)
    c2 = np.diff(n, 2, axis=0)
    cost = np.stack([np.log2(1 + np.abs(c)).mean(axis=0) for c in (c0, c1, c2)])
    return np.argmin(cost, axis=0).astype(np.int64)


def positions(F: int, block: int) -> np.ndarray:
    """Position class (0, 1 or 2) of every frame within its block."""
    return np.minimum(np.arange(F) % block, 2)


def _zigzag(r: np.ndarray) -> np.ndarray:
    return np.where(r >= 0, 2 * r, -2 * r - 1)


def rice_parameters(r: np.ndarray, block: int) -> np.ndarray:
    """(3, C) the k that makes each column's codes shortest, per position class."""
    u = _zigzag(r)
    cls = positions(r.shape[0], block)
    ks = np.arange(MAX_K + 1)
    out = np.zeros((3, r.shape[1]), dtype=np.int64)
    for c in range(3):
        uc = u[cls == c]
        if not len(uc):
            continue
        # bits(k) = sum(q + 1) + n k, the quotient capped at the escape's cost
        q = uc[None, :, :] >> ks[:, None, None]
        cost = np.minimum(q, ESCAPE + RAW_BITS).sum(axis=1) + len(uc) * (1 + ks)[:, None]
        out[c] = np.argmin(cost, axis=0)
    return out


def _k_table(k3: np.ndarray, rows: np.ndarray, block: int) -> np.ndarray:
    """k of every symbol of the given rows (frame indices), row by row."""
    return k3[np.minimum(rows % block, 2)]  # (rows, C)


def encode(r: np.ndarray, k3: np.ndarray, block: int):
    """Rice codes of residuals r (F, C), row by row. Returns the unary bytes, the low-bit
    bytes (every row's k low bits of each column: a fixed width per position class), the
    escaped values (in order), and each block's first bit in the unary stream and first
    escape."""
    F, C = r.shape
    u = _zigzag(r).astype(np.int64)
    k = _k_table(k3, np.arange(F), block)
    q = u >> k
    esc = q >= ESCAPE
    if esc.any() and int(u[esc].max()) >= (1 << RAW_BITS):
        raise ValueError("a residual is too large for the Rice escape")
    qq = np.where(esc, ESCAPE, q).ravel()
    low = (u & ((1 << k) - 1)).ravel()
    kk = k.ravel()
    ones = np.cumsum(qq + 1) - 1
    ubits = np.zeros(int(ones[-1]) + 1 if len(ones) else 0, np.uint8)
    ubits[ones] = 1
    lbits = np.zeros(int(kk.sum()), np.uint8)
    start = np.cumsum(kk) - kk
    for b in range(int(kk.max(initial=0))):  # a loop over bit positions, not symbols
        has = kk > b
        lbits[start[has] + b] = (low[has] >> b) & 1
    escaped = u[esc].astype("<u4")  # row-major order, as the symbols
    per_row = (qq + 1).reshape(F, C).sum(axis=1)
    rows_u = np.concatenate([[0], np.cumsum(per_row)])
    rows_e = np.concatenate([[0], np.cumsum(esc.sum(axis=1))])
    blk = np.minimum(np.arange(0, (F + block - 1) // block + 1) * block, F)
    starts = np.stack([rows_u[blk], rows_e[blk]], axis=1).astype(np.int64)
    return (np.packbits(ubits).tobytes(), np.packbits(lbits, bitorder="little").tobytes(), escaped.tobytes(), starts)


def _windows(data: np.ndarray) -> np.ndarray:
    """The little-endian 32-bit word starting at every byte of the stream (padded with
    zeros): a view with a stride of one byte, nothing computed."""
    b = np.concatenate([data, np.zeros(4, np.uint8)])
    return np.ndarray((len(data) + 1,), "<u4", b, 0, (1,))  # one past the end: k = 0 codes there


def block_tables(k3: np.ndarray, block: int):
    """What decoding needs of k3 for a whole block, made once per payload: each code's k,
    its mask 2**k - 1, each code's first bit in the block, the block's low bits."""
    k3 = k3.astype(np.int32)
    cls = np.minimum(np.arange(block), 2)
    k_t = k3[cls]
    row_w = k3.sum(axis=1, dtype=np.int32)[cls]
    col_off = np.concatenate([np.zeros((3, 1), np.int32), np.cumsum(k3, axis=1, dtype=np.int32)[:, :-1]], axis=1)
    off_t = (np.cumsum(row_w, dtype=np.int32) - row_w)[:, None] + col_off[cls]
    return k_t, ((1 << k_t) - 1).astype(np.uint32), row_w, off_t, int(row_w.sum())


def decode(
    ubytes,
    lbytes,
    escaped,
    ubit0: int,
    lbit0: int,
    first: int,
    n_rows: int,
    k3: np.ndarray,
    C: int,
    block: int,
    tables=None,
    whole_blocks: bool = False,
) -> np.ndarray:
    """Residuals (n_rows, C) of the consecutive frames from `first`, a block start.
    Their unary codes start at bit ubit0 of `ubytes`, their low bits at bit lbit0 of
    `lbytes`; `escaped` holds their escaped values in order. With `whole_blocks`, the rows
    are padded to whole blocks (the padding holds arbitrary values), ready for `integrate`.
    Worked in 32-bit integers (half the memory traffic of 64; every
    code fits them, k <= MAX_K and quotients <= ESCAPE), and by whole blocks, a last partial
    one padded: every block has the same layout of low bits, so the per-symbol tables are
    one block's, broadcast, and there is one pass however the rows end."""
    n = n_rows * C
    nb = -(-n_rows // block)
    if n == 0:
        return np.zeros((nb * block if whole_blocks else n_rows, C), np.int32)
    if first % block:
        raise ValueError("decoding starts inside a block")
    if 8 * len(lbytes) + 64 >= 2**31:
        raise ValueError("the low-bit stream is too long")
    bits = np.unpackbits(ubytes).view(bool)  # nonzero on bools is much faster than on bytes
    ones = np.flatnonzero(bits[ubit0:] if ubit0 else bits)
    if len(ones) < n:
        raise ValueError("the unary stream ends early")
    # one block's tables (`tables`: made by block_tables once for every call)
    k_t, mask_t, row_w, off_t, block_bits = block_tables(k3, block) if tables is None else tables
    full, tail = divmod(n_rows, block)
    if (lbit0 + full * block_bits + int(row_w[:tail].sum()) + 7) // 8 > len(lbytes):
        raise ValueError("the low-bit stream ends early")
    qp = np.empty((nb, block, C), np.int32)  # the quotients: the zeros before each one
    q = qp.reshape(-1)
    q[0] = ones[0]
    np.subtract(ones[1:n], ones[: n - 1], out=q[1:n], casting="unsafe")
    q[1:n] -= 1
    q[n:] = 0
    q_max = int(q.max())
    if q_max > ESCAPE or (q_max == ESCAPE and not len(escaped)):
        raise ValueError("a unary code is longer than the escape, or escapes a value the list lacks")
    esc = q >= ESCAPE if len(escaped) else None
    # low bits: the word at each code's byte (the padding's lie past the stream: clipped)
    off = (lbit0 + np.arange(nb, dtype=np.int32) * block_bits)[:, None, None] + off_t
    w = np.take(_windows(lbytes), off >> 3, mode="clip")
    off &= 7  # the code's first bit in its word
    w >>= off.view(np.uint32)
    w &= mask_t
    qp <<= k_t
    qp |= w.view(np.int32)
    if esc is not None:
        m = int(esc.sum())
        if len(escaped) < m:
            raise ValueError("the escape list ends early")
        q[esc] = escaped[:m]
    r = q >> 1  # zigzag undone in 32 bits
    q &= 1
    np.negative(q, out=q)
    r ^= q
    r = r.reshape(nb * block, C)
    return r if whole_blocks else r[:n_rows]
