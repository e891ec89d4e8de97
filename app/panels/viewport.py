"""Viewport: the two actors and the ground, rendered offscreen and shown as an image, with
its toolbar. Its keys (camera, actors, display) act while the viewport is hovered or
focused and no text field has the keyboard; transport keys are the editor's (main.py)."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from core.clip import Markers

from .. import follow
from ..compression import error_colors
from ..footslide_view import slide_colors
from ..render.renderer import Figure, Renderer
from ..state import Actor, AppState, BinItem
from . import viewport_marks as marks
from .tips import tip

ACTOR_SPEED = 1.0  # m/s while I J K L are held
ORBIT_PER_PIXEL = 0.0039  # rad: a 200-pixel drag turns the view about 45 degrees
LIFT = 0.35  # each later actor's depth moves this share of a bone's radius towards the eye
PICK_RADIUS = 12.0  # pixels from a joint's centre that hover and click find it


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
    """(actor, world positions, Figure) for every actor with a clip, at the current time;
    while the mouse is over the Match view, A and B in the poses of the cell under it."""
    out = []
    size = state.view.actor_size
    points = state.view.mode == "points"
    poses = state.match_poses(imgui.get_frame_count())
    actors = [a for a in state.actors.values() if a.motion is not None or a.label in poses]
    for k, a in enumerate(actors):
        if a.label in poses:  # the actor as it stands, in a pose of a clip of the cut
            clip, pos = poses[a.label]
            a = Actor(a.label, a.color, BinItem(clip.name, motion=clip, derived=True))
        else:
            pos = a.world_positions(a.frame_at(state.playback.time), size)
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
        shown = state.shown_result(a) if a.label not in poses else None
        if shown is not None:  # the decoded preview: joints coloured by their error now
            errors = shown.joint_errors(a.frame_at(state.playback.time))  # as state.preview_errors(a)
            fig.joint_colors = error_colors(errors, shown.legend_scale)
            fig.joint_radius *= 1.35  # the error colours must read
        out.append((a, pos, fig))
    return out


def toggle_mode(state: AppState) -> None:
    state.view.mode = "points" if state.view.mode == "stick" else "stick"
    state.status = f"Display: {'numbered points' if state.view.mode == 'points' else 'stick figure'}"


def toggle_follow(state: AppState) -> None:
    fo = state.view.follow
    fo.on = not fo.on or fo.paused
    fo.paused = False
    state.status = "Camera follows the selected actors" if fo.on else "Camera stays where it is"


def set_view(state: AppState, name: str) -> None:
    state.view.camera.set_view(name)
    state.status = f"{name.capitalize()} view"


def toggle_floor(state: AppState) -> None:
    state.view.show_floor = not state.view.show_floor


def _pan_pauses(state: AppState) -> None:
    fo = state.view.follow
    if fo.active:
        fo.paused = True
        state.status = "Following paused by the pan: F frames and follows again, C turns it off"


def handle_keys(state: AppState, dt: float) -> None:
    cam = state.view.camera
    K = imgui.Key
    io = imgui.get_io()
    pressed = lambda k: imgui.is_key_pressed(k, False)
    if pressed(K.n):
        toggle_mode(state)
    if pressed(K.f):
        state.frame_camera()
    if pressed(K.c):
        toggle_follow(state)
    if pressed(K.g):
        toggle_floor(state)
    if pressed(K.escape):
        state.pick(None)
    for keys, (plain, ctrl) in (
        ((K._1, K.keypad1), ("front", "back")),
        ((K._3, K.keypad3), ("side", "other side")),
        ((K._7, K.keypad7), ("top", "top")),
    ):
        if any(pressed(k) for k in keys):
            set_view(state, ctrl if io.key_ctrl else plain)
    fwd, right = cam.forward_ground(), cam.right_ground()
    step = ACTOR_SPEED * dt
    for key, (df, dr) in ((K.i, (1, 0)), (K.k, (-1, 0)), (K.j, (0, -1)), (K.l, (0, 1))):
        if imgui.is_key_down(key):
            d = (fwd * df + right * dr) * step
            state.move_selected(d[0], d[2])
    pan = max(1.0, 0.4 * cam.distance) * dt
    for key, (df, dr) in ((K.w, (1, 0)), (K.s, (-1, 0)), (K.a, (0, -1)), (K.d, (0, 1))):
        if imgui.is_key_down(key):
            _pan_pauses(state)
            cam.pan(df * pan, dr * pan)
    for key, sign in ((K.up_arrow, 1.0), (K.down_arrow, -1.0)):
        if imgui.is_key_down(key):
            factor = float(np.exp(-sign * 1.2 * dt))
            cam.distance = float(np.clip(cam.distance * factor, 0.3, 200.0))
            state.view.follow.scale = float(np.clip(state.view.follow.scale * factor, 0.05, 50.0))


def handle_mouse(state: AppState, w: int, h: int) -> None:
    """Right- or middle-drag orbits, with Shift pans; the wheel zooms. The drag started on
    the view (the invisible button over it is active) and goes on outside it."""
    io = imgui.get_io()
    cam = state.view.camera
    if imgui.is_item_active():
        d = io.mouse_delta
        if (io.mouse_down[1] or io.mouse_down[2]) and (d.x or d.y):
            if io.key_shift:
                _pan_pauses(state)
                cam.pan_screen(d.x, d.y, h)
            else:
                cam.orbit(-d.x * ORBIT_PER_PIXEL, d.y * ORBIT_PER_PIXEL)
    if imgui.is_item_hovered() and io.mouse_wheel:
        cam.zoom(io.mouse_wheel)


def toolbar(state: AppState) -> None:
    v = state.view
    for label in ("A", "B"):
        actor = state.actors[label]
        imgui.push_style_color(imgui.Col_.check_mark, imgui.ImVec4(*actor.color, 1.0))
        _, state.selected[label] = imgui.checkbox(f"Actor {label}", state.selected[label])
        imgui.pop_style_color()
        tip(f"Select actor {label}: the camera follows the selected actors, I J K L move them")
        imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    fo = v.follow
    if imgui.checkbox("Follow (C)", fo.on)[0]:
        toggle_follow(state)
    tip("Follow the selected actors: the camera keeps their current pose framed as they travel", "follow")
    if fo.on and fo.paused:
        imgui.same_line()
        imgui.text_colored(imgui.ImVec4(1.0, 0.8, 0.35, 1.0), "paused")
        tip("You moved the camera: following waits. F frames the actors and follows again.", "frame")
    imgui.same_line()
    if imgui.small_button("Frame (F)"):
        state.frame_camera()
    tip("Frame the selected actors' current pose, and follow them again", "frame")
    imgui.same_line()
    imgui.text_disabled("|")
    for name, key in (("front", "front"), ("side", "side"), ("top", "top")):
        imgui.same_line()
        if imgui.small_button(name.capitalize()):
            set_view(state, name)
        tip(f"{name.capitalize()} view: {state_view_text(name)}", key)
    imgui.same_line()
    imgui.text_disabled("|")
    imgui.same_line()
    if imgui.checkbox("Floor", v.show_floor)[0]:
        toggle_floor(state)
    tip("Show the floor grid (it goes where the camera looks, lines on whole metres)", "floor")
    imgui.same_line()
    if imgui.checkbox("Points", v.mode == "points")[0]:
        toggle_mode(state)
    tip("Numbered points instead of the stick figure; hover a point for its joint's name", "points")


def state_view_text(name: str) -> str:
    return {
        "front": "looking along -Z, at the front of a figure facing +Z",
        "side": "looking along -X",
        "top": "looking straight down",
    }[name]


def show(state: AppState, renderer: Renderer) -> None:
    toolbar(state)
    avail = imgui.get_content_region_avail()
    w, h = int(max(avail.x, 8)), int(max(avail.y, 8))
    renderer.ensure_size(w, h)
    v = state.view
    v.aspect = w / h
    if state.frame_camera_pending and state.active_actors():
        state.frame_camera()
    io = imgui.get_io()
    follow.update(v.follow, v.camera, state.pose_points(), v.aspect, io.delta_time)
    figs = figures(state)
    overlay = _overlay(state)
    tex = renderer.render(v.camera, [f for _, _, f in figs], v.floor_size, overlay, floor=v.show_floor)
    origin = imgui.get_cursor_screen_pos()
    # the view is a button for every mouse button (drags, clicks), the image drawn on it
    buttons = imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right
    imgui.invisible_button("##view", imgui.ImVec2(w, h), buttons | imgui.ButtonFlags_.mouse_button_middle)
    far = imgui.ImVec2(origin.x + w, origin.y + h)
    dl = imgui.get_window_draw_list()
    dl.add_image(imgui.ImTextureRef(tex), origin, far, imgui.ImVec2(0, 1), imgui.ImVec2(1, 0))
    hovered = imgui.is_item_hovered()
    handle_mouse(state, w, h)
    mouse = io.mouse_pos
    under = _joint_under(state, figs, mouse.x - origin.x, mouse.y - origin.y, w, h) if hovered else None
    if imgui.is_item_clicked(imgui.MouseButton_.left):
        state.pick(*(under if under is not None else (None, None)))
    _keys[0] = hovered or imgui.is_window_focused()
    if _keys[0] and not io.want_text_input:
        handle_keys(state, io.delta_time)
    dl.push_clip_rect(origin, far, True)
    if v.mode == "points" or any(isinstance(a.motion, Markers) for a, _, _ in figs):
        marks.labels(dl, state, figs, origin, w, h)
    marks.picked_ring(dl, state, origin, w, h)
    marks.offscreen_arrows(dl, state, origin, w, h)
    shown = [r for r in (state.shown_result(a) for a, _, _ in figs) if r is not None]
    if shown:
        marks.legend(dl, shown[0].legend_scale, origin, w, h)
    dl.pop_clip_rect()
    if under is not None and not imgui.is_item_active():
        marks.joint_tooltip(state, *under)


def _joint_under(state: AppState, figs, x: float, y: float, w: int, h: int):
    """(actor label, joint) drawn nearest the mouse, if one is within PICK_RADIUS."""
    if not figs:
        return None
    pos = np.concatenate([p for _, p, _ in figs])
    owner = np.concatenate([np.full(len(p), k) for k, (_, p, _) in enumerate(figs)])
    start = np.cumsum([0] + [len(p) for _, p, _ in figs])
    i = state.view.camera.nearest(pos, x, y, w, h, PICK_RADIUS)
    if i is None:
        return None
    k = int(owner[i])
    return figs[k][0].label, int(i - start[k])


def _overlay(state: AppState) -> np.ndarray | None:
    parts = []
    if state.footslide.show_overlay:
        parts.append(slide_overlay(state))
    if state.view.trail:
        parts.append(trail_overlay(state))
    parts = [p for p in parts if len(p)]
    return np.concatenate(parts) if parts else None


def trail_overlay(state: AppState) -> np.ndarray:
    """Line segments (2n, 7) of the inspected joint's path: bright behind it, faint ahead."""
    t = state.joint_trail()
    if t is None or len(t[0]) < 2:
        return np.zeros((0, 7))
    p, now = t
    assert state.picked is not None  # joint_trail() found the pick
    a = state.actors[state.picked.label]
    n = len(p) - 1
    k = np.arange(n)
    past = k < now
    fade = np.where(past, 0.35 + 0.65 * (k + 1) / max(now, 1), 0.55 - 0.4 * (k - now) / max(n - now, 1))
    col = np.c_[np.tile(0.55 + 0.45 * np.asarray(a.color), (n, 1)), fade]
    v = np.empty((2 * n, 7))
    v[0::2, :3], v[1::2, :3] = p[:-1], p[1:]
    v[0::2, 3:], v[1::2, 3:] = col, col
    return v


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
            s = int(an.run_start[k][f])  # the start of this contact
            base = an.cumulative[k][s]
            p = a.to_world(an.positions[s : f + 1, j], size)
            p[:, 1] = floor_y + 0.002
            slid = an.cumulative[k][s : f + 1] - base
            col = slide_colors(slid, fs.trail_scale_cm)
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
