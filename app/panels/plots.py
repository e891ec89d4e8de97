"""Per-frame plots that tell the truth: the y axis starts at zero and reaches past the
reference line (a bound, the original's level), which is drawn and labelled; the playhead
is white, a colour no curve uses; a click or a drag in the plot goes to that frame. The
plot sits in a child window whose bottom edge can be dragged to make it taller."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from imgui_bundle import imgui, implot

PLAYHEAD = (1.0, 1.0, 1.0, 0.95)
# each plot as last drawn, for tests: its axes' limits and its plot area on the screen
drawn: dict[str, dict] = {}
FLAGS = implot.Flags_.no_legend | implot.Flags_.no_menus | implot.Flags_.no_box_select


def begin(title: str, plot_id: str, top: float, height: float = 140.0) -> bool:
    """A plot of frames against a value from 0 to `top`; call end(plot_id) when True."""
    still = imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse
    imgui.begin_child(f"##{plot_id}child", imgui.ImVec2(-1, height), imgui.ChildFlags_.resize_y, still)
    if not implot.begin_plot(f"{title}##{plot_id}", imgui.ImVec2(-1, -1), FLAGS):
        imgui.end_child()
        return False
    implot.setup_axes("frame", "", implot.AxisFlags_.auto_fit, implot.AxisFlags_.none)
    implot.setup_axis_limits(implot.ImAxis_.y1, 0.0, max(top, 1e-9), implot.Cond_.always)
    return True


def end(plot_id: str) -> None:
    lim, pos, size = implot.get_plot_limits(), implot.get_plot_pos(), implot.get_plot_size()
    drawn[plot_id] = {
        "x": (lim.x.min, lim.x.max),
        "y": (lim.y.min, lim.y.max),
        "area": (pos.x, pos.y, size.x, size.y),
    }
    implot.end_plot()
    imgui.end_child()


def top_of(*values: float | None) -> float:
    """Room above the highest curve or line."""
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return 1.15 * max(finite) if finite and max(finite) > 0 else 1.0


def _opaque(color: Sequence[float]) -> imgui.ImVec4:
    """The colour's red, green and blue (an alpha it has is left out), fully opaque."""
    r, g, b = color[:3]
    return imgui.ImVec4(r, g, b, 1.0)


def curve(label: str, values: np.ndarray, color: Sequence[float]) -> None:
    spec = implot.Spec()
    spec.line_color = _opaque(color)
    implot.plot_line(label, np.asarray(values, np.float64), spec=spec)


def level(label: str, value: float, color: Sequence[float], text: str) -> None:
    """A horizontal reference line, labelled on the y axis."""
    spec = implot.Spec()
    spec.flags = implot.InfLinesFlags_.horizontal
    spec.line_color = _opaque(color)
    spec.line_weight = 1.5
    implot.plot_inf_lines(label, np.array([float(value)]), spec)
    implot.tag_y(float(value), _opaque(color), text)


def playhead(frame: int) -> None:
    spec = implot.Spec()
    spec.line_color = imgui.ImVec4(*PLAYHEAD)
    spec.line_weight = 2.0
    implot.plot_inf_lines("playhead", np.array([float(frame)]), spec)


def frame_under_mouse(n_frames: int) -> int | None:
    """The frame under the mouse while the left button is down in the plot (click or drag)."""
    if implot.is_plot_hovered() and imgui.is_mouse_down(imgui.MouseButton_.left):
        x = implot.get_plot_mouse_pos().x
        return int(min(max(round(x), 0), n_frames - 1))
    return None
