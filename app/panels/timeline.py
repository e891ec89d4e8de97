"""Timeline: play/pause, step, loop, and a frame-accurate scrub bar. Both actors play in
sync by time, each at its own frame rate."""

from __future__ import annotations

from imgui_bundle import imgui

from ..state import SPEED_RANGE, AppState


def _readout(state: AppState) -> str:
    t = state.playback.time
    parts = [f"{int(t // 60)}:{t % 60:06.3f}"]
    for a in state.active_actors():
        f = a.frame_at(t)
        parts.append(f"{a.label}: frame {f} / {a.motion.n_frames - 1} @ {a.motion.display_fps:g} fps")
    return "   ".join(parts)


def show(state: AppState) -> None:
    pb = state.playback
    ref = state.reference_actor()
    if imgui.button("|<"):
        pb.time = 0.0
    imgui.same_line()
    if imgui.button("-1"):
        state.step(-1)
    imgui.same_line()
    if imgui.button("Pause###play" if pb.playing else "Play###play", imgui.ImVec2(60, 0)):
        pb.playing = not pb.playing
    imgui.same_line()
    if imgui.button("+1"):
        state.step(1)
    imgui.same_line()
    if imgui.button(">|"):
        pb.time = state.end_time
    imgui.same_line()
    _, pb.loop = imgui.checkbox("Loop", pb.loop)
    imgui.same_line()
    imgui.set_next_item_width(120)
    changed, v = imgui.slider_float("Speed", pb.speed, *SPEED_RANGE, "%.2fx")
    if changed:
        pb.speed = v
    imgui.same_line()
    imgui.text(_readout(state))

    # scrub bar: one tick per frame of the reference clip when they fit, else per second
    width = max(imgui.get_content_region_avail().x, 50)
    height = 36
    pos = imgui.get_cursor_screen_pos()
    imgui.invisible_button("scrub", imgui.ImVec2(width, height))
    dl = imgui.get_window_draw_list()
    dl.add_rect_filled(pos, imgui.ImVec2(pos.x + width, pos.y + height), imgui.get_color_u32(imgui.Col_.frame_bg))
    if ref is None:
        return
    n = ref.motion.n_frames
    last = max(n - 1, 1)
    if imgui.is_item_active():
        frac = min(max((imgui.get_io().mouse_pos.x - pos.x) / width, 0.0), 1.0)
        state.set_frame(int(round(frac * last)), ref)
        pb.playing = False
    fps = ref.motion.fps
    step = 1 if width / last >= 4 else max(1, int(round(fps)))
    tick = imgui.get_color_u32(imgui.Col_.text_disabled)
    for f in range(0, n, step):
        x = pos.x + width * f / last
        long = f % max(1, int(round(fps))) == 0
        dl.add_line(imgui.ImVec2(x, pos.y + (4 if long else height * 0.6)), imgui.ImVec2(x, pos.y + height), tick)
    f = ref.frame_at(pb.time)
    x = pos.x + width * f / last
    col = imgui.get_color_u32(imgui.ImVec4(*state.actors[ref.label].color, 1.0))
    dl.add_line(imgui.ImVec2(x, pos.y), imgui.ImVec2(x, pos.y + height), col, 2.5)
