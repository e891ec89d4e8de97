"""Frame time of the real editor playing two actors, against the floor of the stack.

    xvfb-run -a -s "-screen 0 1920x1080x24 -noreset" .venv/bin/python bench/app_frames.py [--frames 300] [--drag]
        [--learned MODEL]

The editor runs at 1280x720 with fairmotion_01_01 (31 joints) on A and iclonecmu_005_02
(100 joints) on B, playing. In the same process, the floor: a bare hello_imgui window of
the same size showing an empty moderngl framebuffer of the viewport's size. With --drag, a
third run: a 3-cut LAFAN1 sequence with search transitions plays on A (its direct twin on B)
while transition 1's length is dragged a frame every frame, re-blended in the worker as the
timeline's handle does it; with --learned MODEL, a fourth: the same with the transitions in
mode learned. Frame time is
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


DRAG_TAKES = ("walk4_subject1", "multipleActions1_subject2", "dance2_subject3")


def drag_sequence(ed, model: str | None = None) -> None:
    """Three LAFAN1 cuts joined by search transitions, on a database of the other takes (or,
    with `model`, by learned ones: the in-betweening model read as File > In-betweening
    model... reads it)."""
    from core.transition import database

    st = ed.state
    takes = [DATA / "lafan1" / f"{n}.bvh" for n in DRAG_TAKES]
    ed.open_files_now([t for t in takes if t.exists()])
    others = [p for p in sorted((DATA / "lafan1").glob("*.bvh")) if p not in takes]
    st.edit.database = database.build(others)
    st.edit.database_folder = str(DATA / "lafan1")
    for item, (a, b) in zip(st.bin, ((200, 1475), (2293, 3000), (400, 1200))):
        st.edit.marks[id(item)] = [a, b]
        st.add_cut(item)
    if model is not None:
        from core.learn import load

        st.edit.model, st.edit.model_path = load(model), model
        seq = st.edit.sequence
        for i in range(len(seq.transitions)):
            seq = seq.with_transition(i, mode="learned")
        st.edit.apply(seq, "learned transitions")
        st.render_sequence()
    st.edit.worker.wait(120)
    st.poll_jobs()


def editor_run(frames: int, size, drag: bool = False, sequence: bool = False, model: str | None = None):
    from app.main import Editor

    ed = Editor([], size=size, ini_path=None, config_dir=None, demo_clips=False)
    if drag or sequence:
        drag_sequence(ed, model)
    else:
        ed.open_files_now([DATA / "bvh" / "fairmotion_01_01.bvh", DATA / "bvh" / "iclonecmu_005_02.bvh"])
    stamps, python, last = [], [], {"py": 0.0, "gl": 0.0}
    shown = {"results": 0, "base": None}

    def on_frame(e):
        st = e.state
        if e.frames == 3:
            st.playback.playing = True
            st.playback.loop = True
        if drag and e.frames > WARMUP // 2:
            # a hand dragging transition 1's length up and down a frame at a time, as the
            # timeline's handle does it
            if shown["base"] is None:
                shown["base"] = st.edit.rendered.transitions[0].frames
                st.edit.begin_drag("transition length")
            k = e.frames % 40
            length = shown["base"] + (k if k < 20 else 40 - k)
            st.edit.drag_to(st.edit.sequence.with_transition(0, length=length))
            st.render_sequence()
            if st.edit.result is not shown.get("last"):
                shown["last"] = st.edit.result
                shown["results"] += 1
        stamps.append(time.perf_counter())
        py, gl = st.perf["python"], e.renderer.gl_seconds if e.renderer else 0.0
        python.append((py - last["py"]) - (gl - last["gl"]))
        last["py"], last["gl"] = py, gl
        if e.frames >= frames + WARMUP:
            e.params.app_shall_exit = True
            if st.edit.rendered is not None:
                shown["modes"] = sorted({t.mode for t in st.edit.rendered.transitions})

    ed.on_frame = on_frame
    ed.params.fps_idling.enable_idling = False
    ed.run()
    vp = ed.renderer.size
    dt = np.diff(stamps)[WARMUP:]
    modes = "/".join(shown.get("modes", []))
    return dt, np.array(python[WARMUP + 1 :]), vp, ed.state.playback.time, f"{shown['results']} ({modes})"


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
    p.renderer_backend_options.open_gl_options.anti_aliasing_samples = 0  # as the editor's window
    immapp.run(p)
    return np.diff(st["stamps"])[WARMUP:]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--size", default="1280x720")
    ap.add_argument(
        "--drag",
        action="store_true",
        help="also: a 3-cut LAFAN1 search sequence playing while transition 1's length is dragged every frame",
    )
    ap.add_argument(
        "--learned",
        metavar="MODEL",
        help="also: the --drag run with the sequence's transitions in mode learned (a LAFAN1 model)",
    )
    args = ap.parse_args()
    size = tuple(int(v) for v in args.size.split("x"))
    from app.allocator import reuse_freed_memory

    reuse_freed_memory()
    runs = [("editor, two actors playing", editor_run(args.frames, size))]
    if args.drag:
        runs.append(("editor, the sequence playing", editor_run(args.frames, size, sequence=True)))
        runs.append(("editor, sequence playing, a length dragged", editor_run(args.frames, size, drag=True)))
    if args.learned:
        runs.append(
            ("editor, learned sequence, a length dragged", editor_run(args.frames, size, drag=True, model=args.learned))
        )
    fb = runs[0][1][2]
    floor = floor_run(args.frames, size, fb)
    ms = lambda x, q=50: float(np.percentile(x, q) * 1000)
    print(f"{args.frames} frames at {size[0]}x{size[1]}, viewport framebuffer {fb[0]}x{fb[1]}")
    print("| run | median ms | p95 ms | Python ms/frame (median) | Python p95 | x floor | re-blends shown |")
    print("|---|---|---|---|---|---|---|")
    for name, (dt, py, _, _, shown) in runs:
        print(
            f"| {name} | {ms(dt):.1f} | {ms(dt, 95):.1f} | {ms(py):.2f} | {ms(py, 95):.2f} | "
            f"{ms(dt) / ms(floor):.2f} | {shown if 'dragged' in name else '-'} |"
        )
    print(f"| floor: bare window + empty framebuffer | {ms(floor):.1f} | {ms(floor, 95):.1f} | - | - | 1.00 | - |")
    print()
    print("target: every editor run <= 1.3 x the floor (median); Python <= 4 ms per frame")


if __name__ == "__main__":
    main()
