"""Learned transitions (issue 25) as the rest of Seam uses them: make.transition's mode
"learned" (what a sequence and `seam transition` call), `seam inbetween --mode learned` and
`seam sequence --model`, on the demo clips with a model made here. A model whose output
layer is zero makes exactly the interpolation baseline (tests/core/test_learn.py), so what
is checked here is the plumbing: B placed as direct places it, A's and B's frames kept, the
feet locked, the warnings made, and every case a model cannot serve joined directly with a
note saying why."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core import demo, quat
from core import project as proj
from core.io import bvh
from core.learn import save
from core.learn.model import Model
from core.learn.windows import Source
from core.sequence import Cut, Renderer, Sequence, Transition
from core.transition import database, make
from core.transition.seams import Seams
from tests.conftest import one_line, seam
from tests.core.learn_fixtures import tiny_model


@pytest.fixture(scope="module")
def clips():
    return [d.clip for d in demo.demos(fps=30.0)]


@pytest.fixture(scope="module")
def model(clips, tmp_path_factory) -> Model:
    db = database.build(clips, cache_dir=tmp_path_factory.mktemp("cache"))
    return tiny_model(Source.of_group(next(iter(db.groups.values()))))


def test_a_learned_transition_keeps_a_and_b_and_is_checked(clips, model):
    a, b = clips
    j, warnings = make.transition(a, 200, b, 100, "learned", 20, Seams(), None, model=model)
    assert j.mode in ("learned", "direct") and j.length == 20 and j.first == 201
    if j.mode == "direct":  # the model's frames popped where direct's did not: said so
        assert any("popped" in n for n in j.notes), j.notes
    assert np.allclose(j.clip.rotations[:201], a.rotations[:201])
    rest = j.clip.rotations[221:]
    assert len(rest) == b.n_frames - 100
    assert np.allclose(rest[:, 1:], b.rotations[100:, 1:]) or np.allclose(rest[:, 1:], -b.rotations[100:, 1:])
    assert np.isfinite(j.clip.rotations).all() and np.allclose(np.linalg.norm(j.clip.rotations, axis=-1), 1.0)
    assert isinstance(warnings, list)


def test_what_a_model_cannot_serve_is_joined_directly_and_said(clips, model):
    a, b = clips
    j, _ = make.transition(a, 200, b, 100, "learned", 20, Seams(), None, model=None)
    assert j.mode == "direct" and any("no in-betweening model" in n for n in j.notes)
    too_long = model.sizes.max_missing + 1
    j, _ = make.transition(a, 200, b, 100, "learned", too_long, Seams(), None, model=model)
    assert j.mode == "direct" and any(f"{too_long} frames" in n for n in j.notes), j.notes
    fast = [d.clip for d in demo.demos(fps=60.0)]
    j, _ = make.transition(fast[0], 400, fast[1], 200, "learned", 40, Seams(), None, model=model)
    assert j.mode == "direct" and any("60 fps" in n for n in j.notes), j.notes


def test_a_sequence_of_learned_transitions(clips, model):
    seq = Sequence((Cut(0, 0, 200), Cut(1, 50, 200)), (Transition("learned", 20),))
    r = Renderer(model=model).render(seq, clips)
    assert r.transitions[0].mode in ("learned", "direct") and r.transitions[0].frames == 20
    plain = Renderer().render(seq, clips)
    assert plain.transitions[0].mode == "direct"


def test_the_commands_take_a_model(clips, model, tmp_path):
    path = tmp_path / "tiny.seamnn"
    save(path, model)
    a, b = tmp_path / "a.bvh", tmp_path / "b.bvh"
    bvh.write(clips[0], a)
    bvh.write(clips[1], b)
    out = tmp_path / "t.bvh"
    r = seam("transition", a, b, "--a-out", 200, "--b-in", 100, "--length", 20, "--model", path, "-o", out, "--json")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["mode"] in ("learned", "direct")
    line = one_line(seam("transition", a, b, "--mode", "learned", "-o", tmp_path / "x.bvh"), 2)
    assert "--mode learned needs --model" in line
    line = one_line(seam("transition", a, b, "--model", tmp_path / "none.seamnn", "-o", tmp_path / "x.bvh"), 1)
    assert "none.seamnn" in line
    # a sequence with a model keeps it in its project, and render-sequence uses it
    project = tmp_path / "s.seamproj"
    r = seam(
        "sequence",
        f"{a}@0:200",
        f"{b}@50:200",
        "--length",
        20,
        "--model",
        path,
        "-o",
        tmp_path / "s.bvh",
        "--project",
        project,
    )
    assert r.returncode == 0, r.stderr
    assert proj.load(project).model == str(path)
    r = seam("render-sequence", project, "-o", tmp_path / "s2.bvh")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "s.bvh").read_bytes() == (tmp_path / "s2.bvh").read_bytes()


def test_inbetween_fills_a_window_with_the_model(clips, model):
    from core.transition import inbetween

    c = clips[0].slice(0, 31)
    w = inbetween.Window("w", 20, 31, 10, 29, 30)  # context 0-9, frames 10-29 to fill, target 30
    rot, tr, j = inbetween.fill(c, w, None, "learned", Seams(foot_lock=False), model=model)
    assert j.mode == "learned" and rot.shape == (20, c.n_joints, 4) and tr.shape == (20, c.n_joints, 3)
    assert np.allclose(j.clip.rotations[:10], c.rotations[:10]) and np.isfinite(rot).all()
    _, _, d = inbetween.fill(c, w, None, "learned", Seams(), model=None)
    assert d.mode == "direct" and any("no in-betweening model" in n for n in d.notes)


def _under_a_reference(clip):
    """The clip with a joint above its hips that never moves (Bandai Namco's joint_Root)."""
    from core.skeleton import Skeleton

    sk = clip.skeleton
    parents = np.r_[-1, sk.parents + 1]
    parents[1] = 0
    channels = [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"), *sk.channels]
    ref = Skeleton(["Reference", *sk.names], parents, np.r_[[[0.0, 0.0, 0.0]], sk.offsets], channels)
    F = clip.n_frames
    rot = np.concatenate([np.tile([1.0, 0, 0, 0], (F, 1, 1)), clip.rotations], axis=1)
    tr = np.concatenate([np.zeros((F, 1, 3)), clip.translations], axis=1)
    return clip.with_motion(rot, tr, skeleton=ref)


def test_a_learned_join_under_a_static_reference_joint_does_not_jump_into_b():
    """On Bandai Namco's rig a learned join popped 694 cm at B's first frame: B's placement
    moves the reference joint, which the model's frames held at A's; and an End Site whose
    offset differs between the two files (10 cm in one, 0 in the other) jumped there too.
    The body now runs on into B as it runs within B."""
    from core import fk
    from core.transition import learned

    a, b = (_under_a_reference(d.clip) for d in demo.demos(fps=30.0))
    ends = b.skeleton.end_sites
    b = b.with_motion(b.rotations, b.translations.copy())
    b.translations[:, ends] = 0.0  # as another file of the rig may hold them
    db = database.build([a], cache_dir=None)
    model = tiny_model(Source.of_group(next(iter(db.groups.values()))))
    j = learned.joined(a, 200, b, 100, model, 20, Seams())
    assert j.mode == "learned" and abs(j.b_move.theta) > 1.0  # B was turned about the reference
    _, p = fk.forward(a.skeleton, j.clip.rotations, j.clip.translations)
    acc = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1)[:, 1:]  # (F - 2, J - 1), frame t + 1
    f, L = j.first, j.length
    seams = np.r_[acc[f - 3 : f + 2], acc[f + L - 3 : f + L + 2]].max(axis=0)  # either seam
    own = np.r_[acc[f - 30 : f - 3], acc[f + L + 2 : f + L + 30]].max(axis=0)  # A's and B's
    assert (seams <= 3.0 * own + 0.5).all(), (seams - 3.0 * own).max()


def test_with_a_database_every_length_is_the_models_frames_moved_towards_the_search(clips, model, tmp_path):
    """Keep what wins at each length (bench/learned.py): the blend beats the search and the
    model alone from 1/6 s to 1.5 s, so mode learned with a database blends at every length
    (it searched gaps under 0.4 s before), the share falling from 0.5 to 0.3 with no jump."""
    from core.transition import learned

    a, b = clips
    db = database.build(clips, cache_dir=tmp_path)
    for L in (6, 20, 40):
        j, _ = make.transition(a, 200, b, 100, "learned", L, Seams(), db, model=model)
        alone, _ = make.transition(a, 200, b, 100, "learned", L, Seams(), None, model=model)
        assert j.mode in ("learned", "direct") and not any("search" in n for n in j.notes), j.notes
        if j.mode == alone.mode == "learned":
            assert not np.allclose(j.clip.rotations[j.transition], alone.clip.rotations[alone.transition])
    w = [learned.piece_weight_for(n, 30.0) for n in range(1, 46)]
    assert w[0] == w[14] == 0.5 and w[29] == w[44] == 0.3
    assert max(abs(np.diff(w))) <= 0.2 / 15 + 1e-12  # linear between 1/2 s and 1 s


def test_with_a_database_the_models_frames_are_moved_towards_the_searched_piece(clips, model, tmp_path):
    """learned.with_piece: no share keeps the model's frames, the whole share gives the
    piece the search finds between the same two frames, and a share between lies between;
    a join with it keeps A's and B's frames as every join does."""
    from core.transition import join, learned

    a, b = clips
    db = database.build(clips, cache_dir=tmp_path)
    g = db.group_for(a.skeleton, like=a)
    rng = np.random.default_rng(0)
    L = 20
    rot = quat.normalize(rng.standard_normal((L, a.n_joints, 4)))
    tr = np.repeat(a.translations[200:201], L, axis=0) + rng.standard_normal((L, a.n_joints, 3))
    s = join.searched(a, 200, b, 100, g, L, Seams(), b_fixed=True)
    assert s.mode == "search"
    pr, pt = s.clip.rotations[s.transition], s.clip.translations[s.transition]
    r0, t0 = learned.with_piece(a, 200, b, 100, g, rot, tr, 0.0)
    assert np.allclose(r0, rot) and np.allclose(t0, tr)
    r1, t1 = learned.with_piece(a, 200, b, 100, g, rot, tr, 1.0)
    assert np.allclose(np.abs(np.sum(r1 * pr, axis=-1)), 1.0, atol=1e-6) and np.allclose(t1, pt)
    rh, th = learned.with_piece(a, 200, b, 100, g, rot, tr, 0.5)
    assert np.allclose(th, 0.5 * (tr + pt))
    d0, d1 = (np.abs(np.sum(rh * q, axis=-1)) for q in (rot, pr))
    assert np.allclose(d0, d1, atol=1e-6)  # halfway along each joint's arc
    plain = learned.joined(a, 200, b, 100, model, L, Seams(), group=g, piece_weight=0.0)
    mixed = learned.joined(a, 200, b, 100, model, L, Seams(), group=g)
    assert mixed.mode == plain.mode == "learned" and mixed.b_move == plain.b_move
    span = plain.transition
    assert not np.allclose(mixed.clip.rotations[span], plain.clip.rotations[span])
    assert np.allclose(mixed.clip.rotations[:201], a.rotations[:201])
    assert np.allclose(np.abs(np.sum(mixed.clip.rotations[221:] * plain.clip.rotations[221:], axis=-1)), 1.0)


def test_a_blended_learned_join_under_a_static_reference_joint_does_not_jump(tmp_path):
    """The searched piece is found on the lifted clips, as the model's frames are made."""
    from core import fk
    from core.transition import learned

    a, b = (_under_a_reference(d.clip) for d in demo.demos(fps=30.0))
    db = database.build([a, b], cache_dir=tmp_path)
    g = db.group_for(a.skeleton, like=a)
    model = tiny_model(Source.of_group(g))
    j = learned.joined(a, 200, b, 100, model, 20, Seams(), group=g)
    assert j.mode == "learned"
    _, p = fk.forward(a.skeleton, j.clip.rotations, j.clip.translations)
    acc = np.linalg.norm(p[2:] - 2 * p[1:-1] + p[:-2], axis=-1)[:, 1:]
    f, L = j.first, j.length
    seams = np.r_[acc[f - 3 : f + 2], acc[f + L - 3 : f + L + 2]].max(axis=0)
    own = np.r_[acc[f - 30 : f - 3], acc[f + L + 2 : f + L + 30]].max(axis=0)
    assert (seams <= 3.0 * own + 0.5).all(), (seams - 3.0 * own).max()
