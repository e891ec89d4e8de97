"""A learned transition in the editor (issue 25): the model chosen with File > In-betweening
model..., a transition switched to mode learned in the Sequence panel, rendered, and the
model kept in the project saved."""

from __future__ import annotations

from imgui_bundle.immapp import testing

from app.main import Editor
from core import project as proj
from core.learn import save
from core.learn.model import Model
from core.learn.windows import Source
from core.sequence import Cut, Sequence, Transition
from core.transition import database
from tests.app.drive import answer_path, run, settle
from tests.core.learn_fixtures import tiny_model
from tests.core.transition_fixtures import demo_clips, write_demo_folder


def model_of(clips, cache) -> Model:
    """The tests' tiny model (its output layer zero: the interpolation baseline) of the demo
    skeleton at the demo's rate."""
    return tiny_model(Source.of_group(next(iter(database.build(clips, cache_dir=cache).groups.values()))))


def test_a_learned_transition_in_the_editor(shots, tmp_path):
    files = write_demo_folder(tmp_path / "takes")
    model_path = tmp_path / "tiny.seamnn"
    save(model_path, model_of(demo_clips(tmp_path / "takes"), tmp_path / "cache"))
    p = proj.Project([str(f) for f in files], Sequence((Cut(0, 0, 300), Cut(1, 100, 400)), (Transition("direct", 30),)))
    proj.save(p, tmp_path / "learned.seamproj")
    ed = Editor(project=str(tmp_path / "learned.seamproj"), ini_path=None, config_dir=None)
    st = ed.state
    seen: dict = {}

    def test(ctx):
        settle(ctx, ed)
        answer_path(ctx, "File/In-betweening model...", "In-betweening model", model_path)
        settle(ctx, ed)
        seen["model"] = st.edit.model is not None
        ctx.set_ref("Timeline")
        ctx.item_click("transition0")
        ctx.yield_(2)
        ctx.window_focus("//Sequence")
        ctx.yield_(3)
        ctx.set_ref("//Sequence")
        ctx.item_click("**/learned")
        settle(ctx, ed)
        seen["mode"] = st.edit.sequence.transitions[0].mode
        t = st.edit.rendered.transitions[0]
        seen["rendered"] = (t.mode, t.frames, list(t.notes))
        testing.capture(ctx, str(shots / "80_learned_transition.png"))
        ed.save_project_to(str(tmp_path / "saved.seamproj"))
        settle(ctx, ed)

    run(ed, test)
    assert seen["model"] and seen["mode"] == "learned"
    mode, frames, notes = seen["rendered"]
    assert frames == 30 and (mode == "learned" or any("popped" in n for n in notes)), seen
    assert proj.load(tmp_path / "saved.seamproj").model == str(model_path)
