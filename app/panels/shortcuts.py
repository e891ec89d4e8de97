"""Help > Keyboard shortcuts (F1 or ?): every key and gesture of the editor over the
window, from the one list in tips.py. Esc, F1 or a click outside closes it."""

from __future__ import annotations

from imgui_bundle import imgui

from ..state import AppState
from .tips import GROUPS, SHORTCUTS

TITLE = "Keyboard shortcuts"
KEY_COLOR = imgui.ImVec4(1.0, 0.85, 0.45, 1.0)


def show(state: AppState) -> None:
    v = state.view
    if v.help_open and not imgui.is_popup_open(TITLE):
        imgui.open_popup(TITLE)
    vp = imgui.get_main_viewport()
    imgui.set_next_window_pos(
        imgui.ImVec2(vp.pos.x + vp.size.x / 2, vp.pos.y + vp.size.y / 2), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5)
    )
    imgui.set_next_window_bg_alpha(0.96)
    if not imgui.begin_popup(TITLE, imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_saved_settings):
        v.help_open = False
        return
    imgui.text("Keyboard shortcuts and mouse gestures")
    imgui.same_line(imgui.get_content_region_avail().x - 40)
    if imgui.small_button("Close") or not v.help_open or imgui.is_key_pressed(imgui.Key.escape, False):
        v.help_open = False
        imgui.close_current_popup()
    for group in GROUPS:
        imgui.separator_text(group)
        flags = imgui.TableFlags_.sizing_fixed_fit | imgui.TableFlags_.row_bg
        if imgui.begin_table(f"##keys{group}", 2, flags):
            for s in SHORTCUTS.values():
                if s.where != group:
                    continue
                imgui.table_next_row()
                imgui.table_next_column()
                imgui.text_colored(KEY_COLOR, s.keys)
                imgui.table_next_column()
                imgui.text(s.what)
            imgui.end_table()
    imgui.separator()
    imgui.text_disabled("Every control says what it does, and its key, when you hover it.")
    imgui.end_popup()
