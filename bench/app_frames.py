"""Frame time of the real editor playing two actors, against the floor of the stack.

    xvfb-run -a -s "-screen 0 1920x1080x24 -noreset" .venv/bin/python bench/app_frames.py [--frames 300]

The editor runs at 1280x720 with fairmotion_01_01 (31 joints) on A and iclonecmu_005_02
(100 joints) on B, playing. In the same process, the floor: a bare hello_imgui window of
the same size showing an empty moderngl framebuffer of the viewport's size. Frame time is
the wall time between frames; Python time is the time in Seam's callbacks (core and GUI
code) minus the time in the renderer's GL calls.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
DATA = ROOT.parent / "shared" / "data"

WARMUP = 30


def editor_run(frames: int, size):
    from app.main import Editor

    ed = Editor(
        [DATA / "bvh" / "fairmotion_01_01.bvh", DATA / "bvh" / "iclonecmu_005_02.bvh"], size=size, ini_path=None
    )
    stamps, python, last = [], [], {"py": 0.0, "gl": 0.0}

    def on_frame(e):
        st = e.state
        if e.frames == 3:
            st.playback.playing = True
            st.playback.loop = True
        stamps.append(time.perf_counter())
        py, gl = st.perf["python"], e.renderer.gl_seconds if e.renderer else 0.0
        python.append((py - last["py"]) - (gl - last["gl"]))
        last["py"], last["gl"] = py, gl
        if e.frames >= frames + WARMUP:
            e.params.app_shall_exit = True

    ed.on_frame = on_frame
    ed.params.fps_idling.enable_idling = False
    ed.run()
    vp = ed.renderer.size
    dt = np.diff(stamps)[WARMUP:]
    return dt, np.array(python[WARMUP + 1 :]), vp, ed.state.playback.time


def floor_run(frames: int, size, fb_size):
    import moderngl
    from imgui_bundle import hello_imgui, imgui, immapp

    st = {"ctx": None, "tex": None, "fbo": None, "n": 0, "stamps": []}

    def post_init():
        st["ctx"] = moderngl.create_context()
        st["tex"] = st["ctx"].texture(fb_size, 4)
        st["fbo"] = st["ctx"].framebuffer([st["tex"]], st["ctx"].depth_renderbuffer(fb_size))

    def gui():
        st["stamps"].append(time.perf_counter())
        st["fbo"].use()
        st["fbo"].clear(0.1, 0.1, 0.1, 1.0, depth=1.0)
        st["ctx"].screen.use()
        imgui.image(imgui.ImTextureRef(st["tex"].glo), imgui.ImVec2(*fb_size), imgui.ImVec2(0, 1), imgui.ImVec2(1, 0))
        st["n"] += 1
        if st["n"] >= frames + WARMUP:
            hello_imgui.get_runner_params().app_shall_exit = True

    p = hello_imgui.RunnerParams()
    p.app_window_params.window_geometry.size = size
    p.app_window_params.window_title = "floor"
    p.imgui_window_params.default_imgui_window_type = hello_imgui.DefaultImGuiWindowType.provide_full_screen_window
    p.callbacks.post_init = post_init
    p.callbacks.show_gui = gui
    p.fps_idling.enable_idling = False
    p.ini_disable = True
    immapp.run(p)
    return np.diff(st["stamps"])[WARMUP:]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="1280x720")
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    from app.allocator import reuse_freed_memory

    reuse_freed_memory()
    dt, py, fb, played = editor_run(args.frames, size)
    floor = floor_run(args.frames, size, fb)
    ms = lambda x, q=50: float(np.percentile(x, q) * 1000)
    print(
        f"{len(dt)} frames at {size[0]}x{size[1]}, viewport framebuffer {fb[0]}x{fb[1]}, "
        f"{played:.2f} s of motion played"
    )
    print("| run | median ms | p95 ms | Python ms/frame (median) | Python p95 |")
    print("|---|---|---|---|---|")
    print(f"| editor, two actors playing | {ms(dt):.1f} | {ms(dt, 95):.1f} | {ms(py):.2f} | {ms(py, 95):.2f} |")
    print(f"| floor: bare window + empty framebuffer | {ms(floor):.1f} | {ms(floor, 95):.1f} | - | - |")
    print()
    print(
        f"editor / floor (median): {ms(dt) / ms(floor):.2f} (target <= 1.3); "
        f"Python {ms(py):.2f} ms per frame (target <= 4)"
    )


if __name__ == "__main__":
    main()
