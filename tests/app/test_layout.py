"""The default layout at 1280x720 and at 1920x1080 (issue 22, item 3), with a five-cut
sequence, a transition inspected and every panel brought forward in turn: no panel's content
is wider than the panel, no item leaves its panel or lies over another, the track's labels
fit their blocks (in full where there is room) and do not overlap, and the Sequence panel's
plots have room for their legends and for y tick labels that say different things."""

from __future__ import annotations

import pytest
from imgui_bundle import imgui
from imgui_bundle.immapp import testing

from app.main import Editor
from app.panels import sequence as sequence_panel
from app.panels import timeline
from tests.app.drive import run, settle

PANELS = ("Clip Bin", "Viewport", "Timeline", "Inspector", "Match", "Compression", "Foot slide", "Sequence")
SIZES = ((1280, 720), (1920, 1080))
FIT = ("Timeline", "Clip Bin", "Viewport", "Compression")  # panels whose rows fit at both sizes: no scroll bar
SLACK = 1.0  # pixels: rounding
OVERLAP = int(imgui.internal.ItemFlagsPrivate_.allow_overlap)  # items meant to lie under others (the track's)


def _box(r) -> tuple[float, float, float, float]:
    return (r.min.x, r.min.y, r.max.x, r.max.y)


def _inside(a, b) -> bool:
    """Box a within box b, or b within a: a part of a whole (a plot's axis, a legend entry)."""
    return all(a[k] >= b[k] - SLACK for k in (0, 1)) and all(a[k] <= b[k] + SLACK for k in (2, 3))


def _overlap(a, b) -> float:
    """The area two boxes (x0, y0, x1, y1) share, shrunk by SLACK on every side; 0 where one
    holds the other."""
    if _inside(a, b) or _inside(b, a):
        return 0.0
    w = min(a[2], b[2]) - max(a[0], b[0]) - 2 * SLACK
    h = min(a[3], b[3]) - max(a[1], b[1]) - 2 * SLACK
    return max(w, 0.0) * max(h, 0.0)


def panel_faults(ctx, name: str) -> list[str]:
    """What does not fit in panel `name`, which is in front: its content wider than it,
    items out of it sideways, and items of one scope drawn over each other."""
    w = ctx.window_info(f"//{name}").window
    assert w is not None and w.active and not w.hidden, name
    out = []
    inner = w.inner_rect
    room = inner.max.x - inner.min.x - 2 * imgui.get_style().window_padding.x
    if w.content_size_ideal.x > room + SLACK:
        out.append(f"{name}: content {w.content_size_ideal.x:.0f} px wide in {room:.0f} px, from x {inner.min.x:.0f}")
    if name in FIT and (w.scrollbar_x or w.scrollbar_y):
        out.append(
            f"{name}: a scroll bar where its rows should fit (scroll max {w.scroll_max.x:.0f}, {w.scroll_max.y:.0f})"
        )
    items = imgui.test_engine.TestItemList()
    ctx.gather_items(items, f"//{name}", -1)
    boxes = []
    for k in range(items.get_size()):
        it = items.get_by_index(k)
        if it.window is None or it.window.id_ != w.id_:  # a child window's own items: its own rect
            continue
        b = _box(it.rect_full)
        if b[2] - b[0] < 2 or b[3] - b[1] < 2:  # a scroll bar's or a table's own item
            continue
        if b[0] < inner.min.x - SLACK or b[2] > inner.max.x + SLACK:
            out.append(
                f"{name}: item {it.id_:#x} at x {b[0]:.0f}-{b[2]:.0f} leaves the panel "
                f"({inner.min.x:.0f}-{inner.max.x:.0f})"
            )
        boxes.append((it, b))
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1 :]:
            if a.parent_id == b.parent_id and not (a.item_flags | b.item_flags) & OVERLAP and _overlap(ba, bb) > 0:
                out.append(f"{name}: items {a.id_:#x} {ba} and {b.id_:#x} {bb} overlap")
    return out


def track_faults() -> list[str]:
    """The track's labels: inside their blocks, in full where the full label fits, apart."""
    out = []
    labels = list(timeline.drawn_labels)
    if not labels:
        return ["the track drew no label"]
    for text, full, _x, _y, width, room in labels:
        if width > room + SLACK:
            out.append(f"track: {text!r} is {width:.0f} px in a block of {room:.0f}")
        if text != full and imgui.calc_text_size(full).x <= room:
            out.append(f"track: {full!r} shortened to {text!r} where it fits")
    h = imgui.get_text_line_height()
    for i, (t1, _, x1, y1, w1, _) in enumerate(labels):
        for t2, _, x2, y2, w2, _ in labels[i + 1 :]:
            if _overlap((x1, y1, x1 + w1, y1 + h), (x2, y2, x2 + w2, y2 + h)) > 0:
                out.append(f"track: {t1!r} and {t2!r} overlap")
    return out


def plot_faults() -> list[str]:
    out = []
    plots = dict(sequence_panel.drawn_plots)
    if len(plots) != 2:
        return [f"the Sequence panel drew the plots {sorted(plots)}, not 2"]
    for title, (frame, area, legend, ticks) in plots.items():
        if legend[0] < frame[0] - SLACK or legend[2] > frame[2] + SLACK:
            out.append(
                f"{title}: legend {legend[0]:.0f}-{legend[2]:.0f} wider than the plot {frame[0]:.0f}-{frame[2]:.0f}"
            )
        if area[3] - area[1] < 4 * imgui.get_text_line_height():
            out.append(f"{title}: plot area {area[3] - area[1]:.0f} px tall")
        if len(ticks) < 2 or len(set(ticks)) < len(ticks):
            out.append(f"{title}: y ticks {ticks}")
    return out


@pytest.mark.parametrize("size", SIZES, ids=[f"{w}x{h}" for w, h in SIZES])
def test_the_default_layout_fits(size, shots):
    w, h = size
    ed = Editor(size=size, ini_path=None, config_dir=None)
    seen: dict = {"faults": []}

    def test(ctx):
        st = ed.state
        settle(ctx, ed)
        for k in (0, 1, 0, 1, 0):
            st.add_cut(st.bin[k])
        settle(ctx, ed)
        ctx.yield_(5)
        seen["cuts"] = len(st.edit.sequence.cuts)
        seen["faults"] += track_faults()
        testing.capture(ctx, str(shots / f"70_layout_{w}x{h}.png"))
        st.edit.selection = ("transition", 1)
        for name in PANELS:
            ctx.set_ref(name)
            ctx.window_focus("")
            ctx.yield_(4)
            seen["faults"] += panel_faults(ctx, name)
            if name == "Sequence":  # its plots, drawn as each is scrolled into view
                sequence_panel.drawn_plots.clear()
                for k in range(6):
                    ctx.scroll_to_y("", k * 120.0)
                    ctx.yield_(2)
                seen["faults"] += plot_faults()
                ctx.scroll_to_bottom("")
                ctx.yield_(2)
                testing.capture(ctx, str(shots / f"71_layout_{w}x{h}_sequence.png"))
                ctx.scroll_to_top("")

    run(ed, test)
    assert seen["cuts"] == 5
    assert not seen["faults"], "\n".join(seen["faults"])
