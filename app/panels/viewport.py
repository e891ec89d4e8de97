"""Viewport: the two actors and the ground, rendered offscreen and shown as an image.
Keys act only while the viewport is hovered or focused and no text field has the keyboard."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from core.clip import Markers

from ..compression import error_colors
from ..footslide_view import slide_color
from ..render.renderer import Figure, Renderer
from ..state import AppState

ACTOR_SPEED = 1.0  # m/s while I J K L are held
ORBIT_PER_PIXEL = 0.008
LIFT = 0.35  # each later actor's depth moves this share of a bone's radius towards the eye


def _bones(motion) -> np.ndarray:
    if isinstance(motion, Markers):
        return np.zeros((0, 2), int)
    p = motion.skeleton.parents
    j = np.flatnonzero(p >= 0)
    return np.c_[p[j], j]


_keys = [False]  # the viewport had the keys in the last frame


def has_keys() -> bool:
    """The viewport is hovered or focused: its keys (I J K L move the actors) are its own."""
    return _keys[0]


def figures(state: AppState) -> list[tuple]:
    """(actor, world positions, Figure) for every actor with a clip, at the current time."""
    out = []
    size = state.view.actor_size
    points = state.view.mode == "points"
    for k, a in enumerate(state.active_actors()):
        f = a.frame_at(state.playback.time)
        pos = a.world_positions(f, size)
        markers = isinstance(a.motion, Markers)
        fig = Figure(
            pos,
            np.zeros((0, 2), int) if (points or markers) else _bones(a.motion),
            a.color,
            joint_radius=(0.018 if points or markers else 0.024) * size,
            bone_radius=0.0 if points or markers else 0.017 * size,
            # B over A wherever they coincide (an overlaid preview, a clip on itself): no
            # depth fighting between them, and B stands where it is everywhere else
            lift=k * LIFT * 0.017 * size,
        )
        errors = state.preview_errors(a)
        if errors is not None:  # the decoded preview: joints coloured by their error now
            fig.joint_colors = error_colors(errors, legend_scale(state))
            fig.joint_radius *= 1.35  # the error colours must read
        out.append((a, pos, fig))
    return out


def handle_keys(state: AppState, dt: float) -> None:
    cam = state.view.camera
    K = imgui.Key
    if imgui.is_key_pressed(K.n, False):
        state.view.mode = "points" if state.view.mode == "stick" else "stick"
        state.status = f"Display: {'numbered points' if state.view.mode == 'points' else 'stick figure'}"
    if imgui.is_key_pressed(K.f, False):
        state.frame_camera()
    fwd, right = cam.forward_ground(), cam.right_ground()
    step = ACTOR_SPEED * dt
    for key, (df, dr) in ((K.i, (1, 0)), (K.k, (-1, 0)), (K.j, (0, -1)), (K.l, (0, 1))):
        if imgui.is_key_down(key):
            d = (fwd * df + right * dr) * step
            state.move_selected(d[0], d[2])
    pan = max(1.0, 0.4 * cam.distance) * dt
    for key, (df, dr) in ((K.w, (1, 0)), (K.s, (-1, 0)), (K.a, (0, -1)), (K.d, (0, 1))):
        if imgui.is_key_down(key):
            cam.pan(df * pan, dr * pan)
    if imgui.is_key_down(K.up_arrow):
        cam.dolly(cam.distance * 1.2 * dt)
    if imgui.is_key_down(K.down_arrow):
        cam.dolly(-cam.distance * 1.2 * dt)
    if imgui.is_key_pressed(K.left_arrow):
        state.step(-1)
    if imgui.is_key_pressed(K.right_arrow):
        state.step(1)


def show(state: AppState, renderer: Renderer) -> None:
    for label in ("A", "B"):
        actor = state.actors[label]
        imgui.push_style_color(imgui.Col_.check_mark, imgui.ImVec4(*actor.color, 1.0))
        _, state.selected[label] = imgui.checkbox(f"Actor {label}", state.selected[label])
        imgui.pop_style_color()
        imgui.same_line()
    imgui.text_disabled(f"| {'stick figure' if state.view.mode == 'stick' else 'numbered points'} (N)")
    imgui.same_line()
    if imgui.small_button("Frame (F)"):
        state.frame_camera()

    avail = imgui.get_content_region_avail()
    w, h = int(max(avail.x, 8)), int(max(avail.y, 8))
    renderer.ensure_size(w, h)
    state.view.aspect = w / h
    if state.frame_camera_pending and state.active_actors():
        state.frame_camera()
    figs = figures(state)
    overlay = slide_overlay(state) if state.footslide.show_overlay else None
    tex = renderer.render(state.view.camera, [f for _, _, f in figs], state.view.floor_size, overlay)
    origin = imgui.get_cursor_screen_pos()
    imgui.image(imgui.ImTextureRef(tex), imgui.ImVec2(w, h), imgui.ImVec2(0, 1), imgui.ImVec2(1, 0))
    hovered = imgui.is_item_hovered()
    io = imgui.get_io()
    _keys[0] = hovered or imgui.is_window_focused()
    if _keys[0] and not io.want_text_input:
        handle_keys(state, io.delta_time)
    if hovered:
        if imgui.is_mouse_dragging(imgui.MouseButton_.right):
            d = io.mouse_delta
            state.view.camera.orbit(-d.x * ORBIT_PER_PIXEL, d.y * ORBIT_PER_PIXEL)
        if io.mouse_wheel:
            state.view.camera.zoom(io.mouse_wheel)
    if state.view.mode == "points" or any(isinstance(a.motion, Markers) for a, _, _ in figs):
        _labels(state, figs, origin, w, h)
    if any(state.preview_errors(a) is not None for a, _, _ in figs):
        _legend(state, origin, w, h)


def _labels(state, figs, origin, w, h) -> None:
    dl = imgui.get_window_draw_list()
    cam = state.view.camera
    for actor, pos, _ in figs:
        if state.view.mode != "points" and not isinstance(actor.motion, Markers):
            continue
        px, front = cam.project(pos, w, h)
        col = imgui.get_color_u32(imgui.ImVec4(*(0.5 + 0.5 * np.asarray(actor.color)), 1.0))
        ok = front & np.isfinite(px).all(axis=1)
        for j in np.flatnonzero(ok):
            x, y = px[j]
            if 0 <= x < w and 0 <= y < h:
                dl.add_text(imgui.ImVec2(origin.x + x + 4, origin.y + y - 6), col, str(j))


def legend_scale(state: AppState) -> float:
    """The error (cm) shown red: the preview's bound, else its measured maximum."""
    r = state.compression.result
    return r.bound_cm or max(r.error.max, 1e-6)


def _legend(state: AppState, origin, w, h) -> None:
    """Colour bar of joint error, cm, in the viewport's lower right corner."""
    dl = imgui.get_window_draw_list()
    scale = legend_scale(state)
    x0, y1 = origin.x + w - 40, origin.y + h - 20
    steps = 24
    for k in range(steps):
        c = error_colors(np.array([(k + 0.5) / steps * scale]), scale)[0]
        y = y1 - (k + 1) * 6
        dl.add_rect_filled(
            imgui.ImVec2(x0, y), imgui.ImVec2(x0 + 14, y + 6), imgui.get_color_u32(imgui.ImVec4(*c, 1.0))
        )
    text = imgui.get_color_u32(imgui.Col_.text)
    for frac in (0.0, 0.5, 1.0):
        y = y1 - frac * steps * 6 - 6
        label = f"{frac * scale:.3g} cm"
        dl.add_text(imgui.ImVec2(x0 - 8 - imgui.calc_text_size(label).x, y), text, label)
    dl.add_text(imgui.ImVec2(x0 - 60, y1 - steps * 6 - 26), text, "joint error")


def slide_overlay(state: AppState) -> np.ndarray:
    """Line segments (2n, 7): a ring on the floor under every joint in contact now, and the
    trail of its contact so far on the floor, coloured by how far it has slid (cm)."""
    segs = []
    size = state.view.actor_size
    ring = np.linspace(0, 2 * np.pi, 17)
    fs = state.footslide
    for a in state.active_actors():
        an = state.slide_analysis(a)
        if an is None:
            continue
        f = a.frame_at(state.playback.time)
        c = an.contacts
        floor_y = a.to_world(np.array([0.0, c.floor, 0.0]), size)[1]
        for k in c.of_parts(("foot", "toe")):
            j = int(c.joints[k])
            if not c.mask[f, k]:
                continue
            s = f
            while s > 0 and c.mask[s - 1, k]:  # the start of this contact (a short walk back)
                s -= 1
            base = an.cumulative[k][s]
            p = a.to_world(an.positions[s : f + 1, j], size)
            p[:, 1] = floor_y + 0.002
            slid = an.cumulative[k][s : f + 1] - base
            col = np.array([slide_color(v, fs.trail_scale_cm) for v in slid])
            if len(p) > 1:
                v = np.empty((2 * (len(p) - 1), 7))
                v[0::2, :3], v[1::2, :3] = p[:-1], p[1:]
                v[0::2, 3:], v[1::2, 3:] = col[:-1], col[1:]
                segs.append(v)
            center = p[-1]
            r = 0.06 * size
            circle = np.c_[
                center[0] + r * np.cos(ring), np.full(len(ring), floor_y + 0.003), center[2] + r * np.sin(ring)
            ]
            v = np.empty((2 * (len(ring) - 1), 7))
            v[0::2, :3], v[1::2, :3] = circle[:-1], circle[1:]
            v[:, 3:] = (*a.color, 1.0)
            segs.append(v)
    return np.concatenate(segs) if segs else np.zeros((0, 7))
