"""The View and Help menus. View is ours rather than hello_imgui's (whose menu cannot take
more items without a second "View" appearing): panels, layout, camera, display and the
developer settings."""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from ..state import AppState
from . import viewport
from .tips import keys, tip


def view_menu(state: AppState, params: hello_imgui.RunnerParams) -> None:
    if not imgui.begin_menu("View"):
        return
    v = state.view
    imgui.separator_text("Panels")
    for w in params.docking_params.dockable_windows:
        if imgui.menu_item(w.label, "", w.is_visible)[0]:
            params.docking_params.dockable_window_of_name(w.label).is_visible = not w.is_visible
        tip(f"Show or hide the {w.label} panel")
    if imgui.menu_item("Restore the default layout", "", False)[0]:
        params.docking_params.layout_reset = True
        for w in params.docking_params.dockable_windows:
            params.docking_params.dockable_window_of_name(w.label).is_visible = True
    tip("Every panel back where it was at the first start")
    imgui.separator_text("Camera")
    fo = v.follow
    if imgui.menu_item("Follow the selected actors", keys("follow"), fo.on and not fo.paused)[0]:
        viewport.toggle_follow(state)
    tip("The camera keeps the selected actors' current pose framed as they travel")
    if imgui.menu_item("Frame the selected actors", keys("frame"), False)[0]:
        state.frame_camera()
    tip("Frame their current pose now, and follow them again")
    for name, key in (("front", "front"), ("side", "side"), ("top", "top")):
        if imgui.menu_item(f"{name.capitalize()} view", keys(key), False)[0]:
            viewport.set_view(state, name)
        tip(f"{name.capitalize()} view: {viewport.state_view_text(name)}")
    for name, key in (("back", "Ctrl+1"), ("other side", "Ctrl+3")):
        if imgui.menu_item(f"{name.capitalize()} view", key, False)[0]:
            viewport.set_view(state, name)
    if imgui.menu_item("Floor", keys("floor"), v.show_floor)[0]:
        viewport.toggle_floor(state)
    tip("The floor grid, around where the camera looks, lines on whole metres")
    imgui.separator_text("Display")
    if imgui.menu_item("Numbered points", keys("points"), v.mode == "points")[0]:
        viewport.toggle_mode(state)
    tip("Joints as points with their numbers (hover one for its name)")
    if imgui.menu_item("Trail of the inspected joint", "", v.trail)[0]:
        v.trail = not v.trail
    tip("The path of the joint you clicked, a second before and after now")
    if imgui.menu_item("Contacts and slide trails", "", state.footslide.show_overlay)[0]:
        state.footslide.show_overlay = not state.footslide.show_overlay
    tip("Rings under the planted feet and the trail of how far they slide")
    imgui.separator()
    if imgui.begin_menu("Developer"):
        iw = params.imgui_window_params
        if imgui.menu_item("Frame rate in the status bar", "", iw.show_status_fps)[0]:
            iw.show_status_fps = not iw.show_status_fps
        tip("Frames per second drawn, at the status bar's right")
        if imgui.menu_item("Idle while nothing moves", "", v.idling)[0]:
            v.idling = not v.idling
        tip("Redraw a few times a second while nothing plays and no key or mouse moves (saves power)")
        imgui.end_menu()
    imgui.end_menu()


def help_menu(state: AppState) -> None:
    if not imgui.begin_menu("Help"):
        return
    if imgui.menu_item("Keyboard shortcuts", "F1", state.view.help_open)[0]:
        state.view.help_open = not state.view.help_open
    tip("Every key and mouse gesture, over the window", "help")
    imgui.end_menu()
