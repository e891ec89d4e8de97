"""What the viewport draws over its image: joint numbers and marker names (never on top
of each other), the inspected joint's ring, arrows at the edge towards actors out of
view, the error legend, and the tooltip of the joint under the mouse."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from core.clip import Markers

from ..compression import error_colors
from ..state import AppState, joint_names
from .tips import show as show_tip

# the labels drawn in the last frame, (text, x, y, width, height) in view pixels, for tests
drawn_labels: list[tuple[str, float, float, float, float]] = []


def _lighter(color, k: float = 0.5) -> int:
    r, g, b = (1 - k) * np.asarray(color) + k
    return imgui.get_color_u32(imgui.ImVec4(r, g, b, 1.0))


def labels(dl, state: AppState, figs, origin, w: int, h: int) -> None:
    """Joint numbers (numbered points) and marker names (TRC), nearest the eye first; a
    label that would cover one already drawn is left out (hover a point for its name)."""
    cam = state.view.camera
    drawn_labels.clear()
    taken: set[tuple[int, int]] = set()
    line = imgui.get_text_line_height()
    cell = max(line, 8.0)
    for actor, pos, _ in figs:
        markers = isinstance(actor.motion, Markers)
        if state.view.mode != "points" and not markers:
            continue
        names = joint_names(actor.motion) if markers else None
        px, front = cam.project(pos, w, h)
        ok = front & np.isfinite(px).all(axis=1) & (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
        idx = np.flatnonzero(ok)
        if not len(idx):
            continue
        eye = cam.eye()
        idx = idx[np.argsort(np.linalg.norm(pos[idx] - eye, axis=1))]
        col = _lighter(actor.color)
        for j in idx:
            text = names[j] if names is not None else str(j)  # names: the markers'
            x, y = px[j, 0] + 5, px[j, 1] - line / 2
            width = imgui.calc_text_size(text).x
            cells = {
                (cx, cy)
                for cx in range(int(x // cell), int((x + width) // cell) + 1)
                for cy in range(int(y // cell), int((y + line - 1) // cell) + 1)
            }
            if cells & taken:
                continue
            taken |= cells
            dl.add_text(imgui.ImVec2(origin.x + x, origin.y + y), col, text)
            drawn_labels.append((text, x, y, width, line))


def picked_ring(dl, state: AppState, origin, w: int, h: int) -> None:
    """A ring round the inspected joint, in its actor's colour lightened."""
    p = state.current_pick()
    if p is None:
        return
    a = state.actors[p.label]
    pos = a.world_positions(a.frame_at(state.playback.time), state.view.actor_size)[p.joint]
    px, front = state.view.camera.project(pos[None], w, h)
    if front[0] and np.isfinite(px).all():
        c = imgui.ImVec2(origin.x + px[0, 0], origin.y + px[0, 1])
        dl.add_circle(c, 9.0, imgui.get_color_u32(imgui.ImVec4(1, 1, 1, 0.95)), 20, 2.0)
        dl.add_circle(c, 12.0, _lighter(a.color, 0.3), 20, 1.5)


def offscreen_arrows(dl, state: AppState, origin, w: int, h: int) -> None:
    """For each actor out of view, an arrow at the view's edge pointing to it, with its
    letter and how far it is from where the camera looks."""
    cam = state.view.camera
    for a in state.active_actors():
        pos = a.world_positions(a.frame_at(state.playback.time), state.view.actor_size)
        pos = pos[np.isfinite(pos).all(axis=1)]
        if not len(pos):
            continue
        center = pos.mean(axis=0)
        px, front = cam.project(pos, w, h)
        seen = front & (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
        if seen.any():
            continue
        arrow = cam.edge_arrow(center, w, h)
        if arrow is None:
            continue
        tip, d = arrow
        n = np.array([-d[1], d[0]])
        base = tip - d * 16
        pts = [tip, base + n * 9, base - n * 9]
        col = imgui.get_color_u32(imgui.ImVec4(*a.color, 1.0))
        dl.add_triangle_filled(*(imgui.ImVec2(origin.x + p[0], origin.y + p[1]) for p in pts), col)
        dist = float(np.linalg.norm((center - cam.target)[[0, 2]]))
        text = f"{a.label} {dist:.0f} m"
        size = imgui.calc_text_size(text)
        at = base - d * (8 + 0.5 * max(size.x, size.y))
        dl.add_text(imgui.ImVec2(origin.x + at[0] - size.x / 2, origin.y + at[1] - size.y / 2), col, text)


def legend(dl, scale: float, origin, w: int, h: int) -> None:
    """Colour bar of joint error, cm, in the viewport's lower right corner."""
    x0, y1 = origin.x + w - 40, origin.y + h - 20
    steps = 24
    for k in range(steps):
        r, g, b = error_colors(np.array([(k + 0.5) / steps * scale]), scale)[0]
        y = y1 - (k + 1) * 6
        dl.add_rect_filled(
            imgui.ImVec2(x0, y), imgui.ImVec2(x0 + 14, y + 6), imgui.get_color_u32(imgui.ImVec4(r, g, b, 1.0))
        )
    text = imgui.get_color_u32(imgui.Col_.text)
    for frac in (0.0, 0.5, 1.0):
        y = y1 - frac * steps * 6 - 6
        label = f"{frac * scale:.3g} cm"
        dl.add_text(imgui.ImVec2(x0 - 8 - imgui.calc_text_size(label).x, y), text, label)
    dl.add_text(imgui.ImVec2(x0 - 60, y1 - steps * 6 - 26), text, "joint error")


def joint_tooltip(state: AppState, label: str, joint: int) -> None:
    a = state.actors[label]
    name = joint_names(a.motion)[joint]
    kind = "marker" if isinstance(a.motion, Markers) else "joint"
    show_tip(f"{name}  ({kind} {joint} of {label})\nclick: inspect it")
