"""An editor whose window closes leaves nothing of its own running in the process (issue
23, item 2): its render thread ends and its GL objects are freed while their context is
current. A process that goes on, as a test run or a script that opened the editor and then
runs core.batch does, has no editor thread in it and no GL object left for a garbage
collection to free without a context."""

from __future__ import annotations

import threading

from app.main import Editor
from tests.app.drive import native_actions, run, settle


def render_threads() -> list[threading.Thread]:
    return [t for t in threading.enumerate() if t.name == "seam-render"]


def test_a_closed_editor_leaves_no_thread_and_no_gl_object():
    before = render_threads()
    ed = Editor(ini_path=None, config_dir=None)
    seen = {}

    def test(ctx):
        st = ed.state
        settle(ctx, ed)
        st.add_cut(st.bin[0])
        st.add_cut(st.bin[1])
        settle(ctx, ed)
        seen["running"] = [t for t in render_threads() if t not in before]

    run(ed, test)
    assert len(seen["running"]) == 1  # the sequence was rendered in its thread
    assert not seen["running"][0].is_alive()
    assert render_threads() == before
    r = ed.renderer
    assert r is not None and r.fbo is None and r.texture is None  # released in the last frame


def test_the_test_engines_crash_handlers_do_not_outlive_it():
    """The Test Engine takes SIGSEGV, SIGPIPE and four more for a crash handler of its own,
    and leaves it there when it ends. In a test run that goes on in the same process, a
    process pool's thread writing to a worker that had died (a broken pipe, which Python
    ignores) then ran that handler, which read the engine it outlived and crashed: signal 11
    in tests/core/test_batch.py, with faulthandler's trace lost. `drive.run` puts the
    actions back."""
    before = native_actions()
    ed = Editor(ini_path=None, config_dir=None)
    seen = {}

    def test(ctx):
        settle(ctx, ed)
        seen["during"] = native_actions()

    run(ed, test)
    assert seen["during"] != before  # the engine did take them: the check below can fail
    assert native_actions() == before
