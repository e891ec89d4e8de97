"""The editor's window. (The full editor is built on this in the next step.)"""
from __future__ import annotations


def run(files, screenshot=None, frame=0, size=(1280, 720)) -> int:
    from imgui_bundle import hello_imgui, imgui, immapp

    params = hello_imgui.RunnerParams()
    params.app_window_params.window_title = "Seam"
    params.app_window_params.window_geometry.size = size
    params.callbacks.show_gui = lambda: imgui.text("Seam: the editor is being built.")
    immapp.run(params)
    return 0
