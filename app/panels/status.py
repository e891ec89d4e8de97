"""The status bar: the latest message, and a history of the last ones. An error stays in
the bar, in red with a count, until the Messages list has been opened."""

from __future__ import annotations

from imgui_bundle import imgui

from ..state import AppState
from .tips import tip

ERROR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
TITLE = "Messages"


def jobs(state: AppState) -> None:
    """A progress bar and Cancel for each job running off the UI thread."""
    for k, job in enumerate(state.jobs.running):
        imgui.progress_bar(job.progress, imgui.ImVec2(140, 0), job.label or job.name)
        tip(f"{job.name}: {100 * job.progress:.0f}%")
        imgui.same_line()
        if imgui.small_button(f"Cancel##job{k}"):
            job.cancel()
        tip(f"Stop {job.name}")
        imgui.same_line()


def show(state: AppState) -> None:
    jobs(state)
    errors = state.unread_errors()
    if errors:
        imgui.push_style_color(imgui.Col_.button, imgui.ImVec4(0.55, 0.12, 0.1, 1.0))
        clicked = imgui.small_button(f"{len(errors)} error{'s' if len(errors) > 1 else ''}###messages")
        imgui.pop_style_color()
    else:
        clicked = imgui.small_button("Messages###messages")
    tip("The last messages, errors in red (opening the list marks them read)")
    if clicked:
        imgui.open_popup(TITLE)
    imgui.same_line()
    if errors:
        imgui.text_colored(ERROR, errors[-1].text)
    else:
        imgui.text(state.status)
    if imgui.begin_popup(TITLE):
        imgui.text_disabled(f"The last {len(state.messages)} messages, newest first")
        imgui.separator()
        imgui.push_text_wrap_pos(imgui.get_font_size() * 45)
        for m in reversed(state.messages):
            if m.level == "error":
                imgui.text_colored(ERROR, m.text)
            else:
                imgui.text(m.text)
        imgui.pop_text_wrap_pos()
        imgui.end_popup()
        state.mark_read()
