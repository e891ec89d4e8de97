"""The distance grid of `seam match` as a picture: A's frames down, B's across, dark where
the two clips are close, a colour bar in cm, the minima ringed and numbered. numpy only
(written with app.render.png), with a small bitmap font of its own for the labels."""

from __future__ import annotations

import numpy as np

# inferno-like ramp: dark is close (a valley of good cuts), light is far
_RAMP = np.array(
    [
        (0, 0, 4),
        (40, 11, 84),
        (101, 21, 110),
        (159, 42, 99),
        (212, 72, 66),
        (245, 125, 21),
        (250, 193, 39),
        (252, 255, 164),
    ],
    float,
)

# 5 rows of glyphs (3 dots wide, 'm' 5), top to bottom, '#' lit
_GLYPHS = {
    "0": ("###", "#.#", "#.#", "#.#", "###"),
    "1": (".#.", "##.", ".#.", ".#.", "###"),
    "2": ("###", "..#", "###", "#..", "###"),
    "3": ("###", "..#", ".##", "..#", "###"),
    "4": ("#.#", "#.#", "###", "..#", "..#"),
    "5": ("###", "#..", "###", "..#", "###"),
    "6": ("###", "#..", "###", "#.#", "###"),
    "7": ("###", "..#", ".#.", ".#.", ".#."),
    "8": ("###", "#.#", "###", "#.#", "###"),
    "9": ("###", "#.#", "###", "..#", "###"),
    ".": ("...", "...", "...", "...", ".#."),
    "-": ("...", "...", "###", "...", "..."),
    " ": ("...", "...", "...", "...", "..."),
    "A": (".#.", "#.#", "###", "#.#", "#.#"),
    "B": ("##.", "#.#", "##.", "#.#", "##."),
    "c": ("...", "...", "###", "#..", "###"),
    "m": (".....", ".....", "####.", "#.#.#", "#.#.#"),
}
SCALE = 3  # pixels per glyph dot
BG = (24, 24, 28)
INK = (230, 230, 230)
MARK = (80, 220, 255)  # the minima's rings and numbers
CUT = (255, 255, 255)


def colours(values: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """RGB uint8 (..., 3) of values on the ramp from lo (dark) to hi (light)."""
    t = np.clip((np.asarray(values, float) - lo) / max(hi - lo, 1e-9), 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(t.astype(int), len(_RAMP) - 2)
    f = (t - i)[..., None]
    return (_RAMP[i] * (1 - f) + _RAMP[i + 1] * f).round().astype(np.uint8)


def scale_of(cm: np.ndarray) -> tuple[float, float]:
    """The colour scale (cm) of a grid: from its least to its 95th percentile, so that a
    few far frames do not wash the valleys out."""
    finite = cm[np.isfinite(cm)]
    if not len(finite):
        return 0.0, 1.0
    lo = float(finite.min())
    return lo, max(float(np.percentile(finite, 95)), lo + 1e-3)


def text(img: np.ndarray, s: str, x: int, y: int, colour=INK) -> None:
    """Draw s with its top-left corner at (x, y), clipped to the image."""
    h, w = img.shape[:2]
    for ch in s:
        glyph = _GLYPHS.get(ch, _GLYPHS[" "])
        for r, row in enumerate(glyph):
            for c, dot in enumerate(row):
                if dot == "#":
                    y0, x0 = y + r * SCALE, x + c * SCALE
                    if 0 <= y0 and y0 + SCALE <= h and 0 <= x0 and x0 + SCALE <= w:
                        img[y0 : y0 + SCALE, x0 : x0 + SCALE] = colour
        x += (len(glyph[0]) + 1) * SCALE


def text_width(s: str) -> int:
    return sum(len(_GLYPHS.get(ch, _GLYPHS[" "])[0]) + 1 for ch in s) * SCALE - SCALE


def _ring(img: np.ndarray, cy: float, cx: float, r: float, colour) -> None:
    h, w = img.shape[:2]
    y0, y1 = max(0, int(cy - r - 2)), min(h, int(cy + r + 3))
    x0, x1 = max(0, int(cx - r - 2)), min(w, int(cx + r + 3))
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(yy - cy, xx - cx)
    img[y0:y1, x0:x1][np.abs(d - r) <= 0.9] = colour


def _ticks(lo: float, hi: float, n: int = 5) -> list[float]:
    """About n round values from lo to hi."""
    raw = (hi - lo) / max(n - 1, 1)
    mag = 10 ** np.floor(np.log10(max(raw, 1e-9)))
    step = min((s * mag for s in (1, 2, 5, 10) if s * mag >= raw), default=raw)
    first = np.ceil(lo / step) * step
    return [float(v) for v in np.arange(first, hi + step * 1e-6, step)]


def _fmt(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 10 or v == int(v) else f"{v:.1f}"


def render(result, cut: tuple[int, int] | None = None, size: int = 720) -> np.ndarray:
    """The picture (H, W, 3) of a match.Result: the grid scaled to about `size` pixels on its
    longer side (whole pixels per cell where it is small), A's frames down and B's across
    with their first and last frame, a colour bar in cm, the minima ringed and numbered
    best first, and `cut` (a_out, b_in) as a cross."""
    cm = result.cm
    n, m = cm.shape
    zoom = max(1, size // max(n, m))
    gh, gw = (
        (n * zoom, m * zoom) if zoom > 1 else (max(1, round(n * size / max(n, m))), max(1, round(m * size / max(n, m))))
    )
    ri = np.minimum((np.arange(gh) * n) // gh, n - 1)
    ci = np.minimum((np.arange(gw) * m) // gw, m - 1)
    lo, hi = scale_of(cm)
    grid = colours(cm[ri][:, ci], lo, hi)
    left, top, bar_w, right = 96, 56, 18, 96
    H, W = top + gh + 40, left + gw + 24 + bar_w + right
    img = np.empty((H, W, 3), np.uint8)
    img[:] = BG
    img[top : top + gh, left : left + gw] = grid
    # axes: A down the left, B across the top, first and last frames
    text(img, "A", left - 40, top + gh // 2 - 7)
    text(img, "B", left + gw // 2 - 5, top - 44)
    a0, a1 = int(result.a_frames[0]), int(result.a_frames[-1])
    b0, b1 = int(result.b_frames[0]), int(result.b_frames[-1])
    text(img, str(a0), left - 6 - text_width(str(a0)), top)
    text(img, str(a1), left - 6 - text_width(str(a1)), top + gh - 15)
    text(img, str(b0), left, top - 20)
    text(img, str(b1), left + gw - text_width(str(b1)), top - 20)

    def at(a_out: int, b_in: int) -> tuple[float, float]:
        y = np.interp(a_out, result.a_frames, np.arange(n)) if n > 1 else 0.0
        x = np.interp(b_in, result.b_frames, np.arange(m)) if m > 1 else 0.0
        return top + (y + 0.5) * gh / n, left + (x + 0.5) * gw / m

    if cut is not None:
        cy, cx = at(*cut)
        img[int(cy), left : left + gw] = CUT
        img[top : top + gh, int(cx)] = CUT
    for k, mt in enumerate(result.matches, 1):
        cy, cx = at(mt.a_out, mt.b_in)
        _ring(img, cy, cx, 6.0, MARK)
        label = str(k)
        tx = int(cx + 8) if cx + 8 + text_width(label) < left + gw else int(cx - 8 - text_width(label))
        text(img, label, tx, int(cy - 17), MARK)
    # the colour bar and its scale in cm
    bx = left + gw + 24
    ramp = np.linspace(hi, lo, gh)
    img[top : top + gh, bx : bx + bar_w] = colours(ramp, lo, hi)[:, None, :]
    for v in _ticks(lo, hi, 7):
        y = int(top + (hi - v) / max(hi - lo, 1e-9) * (gh - 1))
        img[y, bx + bar_w : bx + bar_w + 4] = INK
        text(img, _fmt(v), bx + bar_w + 7, y - 7)
    text(img, "cm", bx, top + gh + 14)
    return img
