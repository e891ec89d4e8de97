"""Learned in-betweening (core.learn): windows, the numpy network against torch's, fill(),
the model file, a few training steps on the demo clips, and `seam train-inbetween`.
Training here is a few steps of a tiny network: the real training is a bench."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from core import demo, quat
from core.clip import Clip
from core.io import FormatError
from core.learn import Mismatch, check, fill, load, modelfile, save
from core.learn.model import Architecture, Model, initial_weights, tokens
from core.learn.windows import Rig, Sizes, Source, canonical_frame, model_joints
from core.transition import database, protocol
from tests.conftest import ROOT, one_line, seam
from tests.core.learn_fixtures import TINY, tiny_model
from tests.core.transition_fixtures import write_demo_folder


@pytest.fixture(scope="module")
def group(tmp_path_factory):
    clips = [d.clip for d in demo.demos(fps=30.0)]
    db = database.build(clips, cache_dir=tmp_path_factory.mktemp("cache"))
    return next(iter(db.groups.values()))


@pytest.fixture(scope="module")
def source(group):
    return Source.of_group(group)


def _model(source, arch=TINY, out_scale=0.0, seed=0) -> Model:
    return tiny_model(source, arch, out_scale, seed)


def test_window_sizes_are_seconds():
    assert Sizes.at(30.0) == Sizes(30.0, 10, 5, 45)
    assert Sizes.at(60.0) == Sizes(60.0, 20, 10, 90)
    assert Sizes.at(120.0).max_missing == 180 and Sizes.at(30.0).tokens == 56


def test_training_windows_are_canonical_on_their_last_context_frame(source):
    sizes = Sizes.at(source.fps)
    rot, root, n = source.sample(np.random.default_rng(1), 16, sizes)
    C = sizes.context
    assert rot.shape == (16, sizes.tokens, len(source.rig.joints), 4) and root.shape == (16, sizes.tokens, 3)
    assert ((n >= sizes.min_missing) & (n <= sizes.max_missing)).all()
    np.testing.assert_allclose(root[:, C - 1, [0, 2]], 0.0, atol=1e-9)
    face = quat.mul_vec(rot[:, C - 1, 0], source.rig.facing) * [1, 0, 1]
    face /= np.linalg.norm(face, axis=-1, keepdims=True)
    np.testing.assert_allclose(face, np.tile([1.0, 0.0, 0.0], (16, 1)), atol=1e-6)
    yaw, origin = canonical_frame(source.rig, rot[:, C - 1, 0], root[:, C - 1])
    np.testing.assert_allclose(np.abs(yaw[:, 0]), 1.0, atol=1e-9)  # already there: no turn left
    # the demo rig faces +Z, its End Sites are not moved
    np.testing.assert_allclose(source.rig.facing, [0.0, 0.0, 1.0], atol=1e-6)
    assert not set(model_joints(source.rig.skeleton)) & set(source.rig.skeleton.end_sites.tolist())


def test_numpy_forward_equals_torch(source):
    torch = pytest.importorskip("torch")
    from core.learn.train import net_of

    arch = Architecture(d_model=64, layers=2, heads=4, ff=128)
    model = _model(source, arch, out_scale=0.05, seed=3)
    sizes = model.sizes
    rot, root, n = source.sample(np.random.default_rng(2), 6, sizes)  # mixed lengths: padding masked
    t = tokens(rot, root, n, sizes, model.pos_scale)
    assert not t.key.all()
    net = net_of(model.weights, arch, model.n_joints)
    x32, key = torch.from_numpy(t.x.astype(np.float32)), torch.from_numpy(t.key)
    with torch.no_grad():
        y32 = net(x32, key).numpy()
        # training's form: the missing frames' outputs only (the last layer run for them alone)
        np.testing.assert_allclose(net(x32, key, rows=torch.from_numpy(t.missing)).numpy(), y32[t.missing], atol=1e-6)
        # padding (not keys) is left out of every layer: what it holds changes nothing
        noisy = x32.clone()
        noisy[~key] = 5.0
        np.testing.assert_allclose(net(noisy, key).numpy()[t.key], y32[t.key], atol=1e-6)
        y64 = net.double()(torch.from_numpy(t.x), key).numpy()
    y = model.forward(t.x, t.key)
    k = t.key
    assert np.abs(y[k]).max() > 0.1
    np.testing.assert_allclose(y[k], y32[k], atol=2e-6)
    np.testing.assert_allclose(y[k], y64[k], atol=2e-5)
    # only some tokens' output (the last layer run for them alone): the same rows
    rows = slice(sizes.context, sizes.context + 5)
    np.testing.assert_allclose(model.forward(t.x, t.key, rows=rows), y[:, rows], atol=1e-6)


def test_a_zero_output_layer_fills_with_the_interpolation_baseline(source):
    model = _model(source)
    clip = demo.box_turn(30.0).clip
    C, n, s = model.sizes.context, 30, 40
    r, t = fill(model, clip.rotations[s : s + C], clip.translations[s : s + C], clip.rotations[s + C + n],
                clip.translations[s + C + n], n)  # fmt: skip
    rot = quat.unroll(clip.rotations[s : s + C + n + 1])[None]
    br, bt = protocol.interpolation(rot, clip.translations[None, s : s + C + n + 1], n, C)
    np.testing.assert_allclose(quat.canonical(r), quat.canonical(br[0]), atol=1e-9)
    np.testing.assert_allclose(t, bt[0], atol=1e-9)


def test_a_given_baseline_is_refined_as_the_interpolation_is(source):
    """Learned refining a searched piece: the gap's frames given as the baseline. A zero
    output layer returns them as they are (every joint); the interpolation given as the
    baseline fills as no baseline does; and another baseline changes what the model makes."""
    clip = demo.box_turn(30.0).clip
    C, n, s = 10, 24, 40
    ctx = (clip.rotations[s : s + C], clip.translations[s : s + C])
    tgt = (clip.rotations[s + C + n], clip.translations[s + C + n])
    truth = (clip.rotations[s + C : s + C + n], clip.translations[s + C : s + C + n])
    r, t = fill(_model(source), *ctx, *tgt, n, baseline=truth)
    np.testing.assert_allclose(quat.canonical(r), quat.canonical(truth[0]), atol=1e-9)
    np.testing.assert_allclose(t, truth[1], atol=1e-9)
    model = _model(source, out_scale=0.05, seed=4)
    rot = quat.unroll(clip.rotations[s : s + C + n + 1])[None]
    br, bt = protocol.interpolation(rot, clip.translations[None, s : s + C + n + 1], n, C)
    plain = fill(model, *ctx, *tgt, n)
    given = fill(model, *ctx, *tgt, n, baseline=(br[0], bt[0]))
    np.testing.assert_allclose(quat.canonical(given[0]), quat.canonical(plain[0]), atol=1e-6)
    np.testing.assert_allclose(given[1], plain[1], atol=1e-6)
    other = fill(model, *ctx, *tgt, n, baseline=truth)
    assert np.abs(other[1] - plain[1]).max() > 0.5
    with pytest.raises(ValueError, match="baseline of 3 frames"):
        fill(model, *ctx, *tgt, n, baseline=(br[0, :3], bt[0, :3]))


def test_fill_keeps_shapes_unit_quaternions_and_batches(source):
    model = _model(source, out_scale=0.02, seed=5)
    clip = demo.step_touch(30.0).clip
    sk = clip.skeleton
    C, n = model.sizes.context, 12
    starts = [10, 60, 120]
    ctx_r = np.stack([clip.rotations[s : s + C] for s in starts])
    ctx_t = np.stack([clip.translations[s : s + C] for s in starts])
    tgt_r = np.stack([clip.rotations[s + C + n] for s in starts])
    tgt_t = np.stack([clip.translations[s + C + n] for s in starts])
    r, t = fill(model, ctx_r, ctx_t, tgt_r, tgt_t, n)
    assert r.shape == (3, n, sk.n_joints, 4) and t.shape == (3, n, sk.n_joints, 3)
    np.testing.assert_allclose(np.linalg.norm(r, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(
        r[:, :, sk.end_sites], np.broadcast_to(sk.rest_rotations[sk.end_sites], r[:, :, sk.end_sites].shape)
    )
    one_r, one_t = fill(model, ctx_r[1], ctx_t[1], tgt_r[1], tgt_t[1], n)
    np.testing.assert_allclose(one_r, r[1], atol=1e-6)
    np.testing.assert_allclose(one_t, t[1], atol=1e-6)
    # the frames run from the context to the target: the first near the last context frame
    step = np.linalg.norm(t[:, 0, 0] - ctx_t[:, -1, 0], axis=-1)
    assert (step < 10.0).all()
    # fewer context frames than the model reads: the first is held before them
    r2, _ = fill(model, ctx_r[0, -3:], ctx_t[0, -3:], tgt_r[0], tgt_t[0], n)
    assert r2.shape == (n, sk.n_joints, 4)
    with pytest.raises(ValueError, match="missing frames"):
        fill(model, ctx_r[0], ctx_t[0], tgt_r[0], tgt_t[0], model.sizes.max_missing + 1)


def test_the_model_file_round_trips(source, tmp_path):
    model = _model(source, out_scale=0.02)
    path = tmp_path / "m.seamnn"
    save(path, model)
    back = load(path)
    assert back.weights.keys() == model.weights.keys()
    for k in model.weights:
        np.testing.assert_array_equal(back.weights[k], model.weights[k])
    assert back.sizes == model.sizes and back.arch == model.arch and back.info == {"note": "test"}
    np.testing.assert_array_equal(back.rig.facing, model.rig.facing)
    assert back.rig.skeleton.names == model.rig.skeleton.names
    np.testing.assert_array_equal(back.rig.skeleton.offsets, model.rig.skeleton.offsets)
    head, _ = modelfile.loads(path.read_bytes(), path)
    assert head["sizes"]["seconds"]["max_missing"] == pytest.approx(1.5)
    assert head["skeleton"]["hash"] == modelfile.skeleton_hash(model.rig.skeleton)


@pytest.mark.parametrize("damage", ["byte", "truncated", "magic", "empty"])
def test_a_damaged_model_file_is_refused_in_one_line(source, tmp_path, damage):
    path = tmp_path / "m.seamnn"
    save(path, _model(source))
    data = bytearray(path.read_bytes())
    if damage == "byte":
        data[len(data) // 2] ^= 0x40
    elif damage == "truncated":
        data = data[: len(data) - 1000]
    elif damage == "magic":
        data[:8] = b"SEAMZ\r\n\x1a"
    else:
        data = bytearray()
    path.write_bytes(bytes(data))
    with pytest.raises(FormatError) as e:
        load(path)
    msg = str(e.value)
    assert msg.startswith(str(path)) and "\n" not in msg


def test_a_clip_of_another_skeleton_or_rate_is_refused_in_one_line(source):
    model = _model(source)
    check(model, demo.step_touch(30.0).clip)  # its own: no complaint
    with pytest.raises(Mismatch, match="fps") as e:
        check(model, demo.step_touch(60.0).clip)
    assert "\n" not in str(e.value)
    sk = model.rig.skeleton
    other = Clip(sk.__class__(sk.names[:3], sk.parents[:3], sk.offsets[:3], sk.channels[:3]),
                 np.tile([1.0, 0, 0, 0], (4, 3, 1)), np.zeros((4, 3, 3)), 1 / 30.0, name="three")  # fmt: skip
    with pytest.raises(Mismatch, match="skeleton") as e:
        check(model, other)
    assert "\n" not in str(e.value) and str(e.value).startswith("three:")


def _trainer(source, seed=0, total=40, lr=3e-3):
    from core.learn import train

    settings = train.Settings(arch=TINY, batch=8, lr=lr, warmup=5, seed=seed, std_windows=256)
    return train.Trainer(source, Sizes.at(source.fps), settings, total)


def test_a_few_training_steps_make_the_loss_fall(source):
    """Sixty steps on one batch of demo windows: the loss on it falls (the losses, FK and
    gradients work together; whether a model generalises is the bench's question)."""
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    tr = _trainer(source, total=60, lr=3e-3)
    fixed = tr.batch(0)
    tr.batch = lambda k: fixed

    def loss() -> float:
        with torch.no_grad():
            return float(tr.losses_of(fixed)["total"])

    before = loss()
    for _ in range(60):
        tr.train_step()
    after = loss()
    assert after < 0.95 * before, (before, after)
    assert tr.model().n_parameters == sum(p.numel() for p in tr.net.parameters())


def test_weight_decay_shrinks_the_matrices_only(source):
    """AdamW's decoupled decay: each step multiplies every weight matrix by 1 - lr * decay
    before Adam's update; biases and layer norms are not decayed."""
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    from core.learn import train

    tr = train.Trainer(
        source, Sizes.at(source.fps), train.Settings(arch=TINY, batch=4, lr=0.1, warmup=5, weight_decay=0.5), 40
    )
    before = {k: v.detach().clone() for k, v in tr.net.named_parameters()}
    tr.opt.step = lambda *a, **k: None  # the decay alone
    tr.train_step()
    f = 1.0 - tr.lr(0) * 0.5
    assert f < 0.999
    for k, v in tr.net.named_parameters():
        want = before[k] * f if v.ndim == 2 else before[k]
        torch.testing.assert_close(v.detach(), want)
    assert tr.settings.as_json()["weight_decay"] == 0.5


def test_the_same_seed_and_steps_give_the_same_weights_and_resuming_too(source, tmp_path):
    torch = pytest.importorskip("torch")
    torch.set_num_threads(1)
    from core.learn import train

    a, b, c = _trainer(source, seed=7, total=6), _trainer(source, seed=7, total=6), _trainer(source, seed=8, total=6)
    for t in (a, b, c):
        for _ in range(6):
            t.train_step()
    wa, wb, wc = a.model().weights, b.model().weights, c.model().weights
    assert all(np.array_equal(wa[k], wb[k]) for k in wa)
    assert not all(np.array_equal(wa[k], wc[k]) for k in wa)
    # three steps, a checkpoint through the files, three more: the same as six at once
    d = _trainer(source, seed=7, total=6)
    for _ in range(3):
        d.train_step()
    save(tmp_path / "d.seamnn", d.model())
    head, arrays = d.optimiser_state()
    modelfile.save_checkpoint(tmp_path / "d.ckpt", head, arrays)
    head, arrays = modelfile.load_checkpoint(tmp_path / "d.ckpt")
    e = train.Trainer(source, d.sizes, d.settings, 6, load(tmp_path / "d.seamnn"), dict(head, arrays=arrays))
    assert e.step == 3
    for _ in range(3):
        e.train_step()
    we = e.model().weights
    assert all(np.array_equal(wa[k], we[k]) for k in wa)


def test_the_training_command_writes_a_model_that_loads_and_resumes(tmp_path):
    pytest.importorskip("torch")
    folder = tmp_path / "db"
    write_demo_folder(folder)
    out = tmp_path / "demo.seamnn"
    common = ["--db", folder, "-o", out, "--size", "32,1,2,64", "--batch", "8", "--threads", "1"]
    r = seam("train-inbetween", *common, "--steps", "5", "--json", cache=tmp_path / "cache")
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["training"]["steps"] == 5 and report["data"]["clips"] == 2 and report["data"]["fps"] == 60.0
    model = load(out)
    assert model.sizes == Sizes.at(60.0) and model.info["training"]["steps"] == 5
    assert model.info["data"]["hash"] == report["data"]["hash"]
    r = seam("train-inbetween", *common, "--steps", "7", "--resume", "--val", folder, cache=tmp_path / "cache")
    assert r.returncode == 0, r.stderr
    assert "7 steps" in r.stdout and "L2P(60 frames)" in r.stdout
    assert load(out).info["training"]["steps"] == 7
    ckpt = tmp_path / "demo.seamnn.ckpt"
    head, arrays = modelfile.load_checkpoint(ckpt)
    head["settings"]["gaps"] = "sometimes"  # whole and checksummed, but no Seam's settings
    modelfile.save_checkpoint(ckpt, head, arrays)
    r = seam("train-inbetween", *common, "--steps", "9", "--resume", cache=tmp_path / "cache")
    assert "not a checkpoint this Seam can resume" in one_line(r, 1) and "sometimes" in r.stderr
    ckpt.write_bytes(b"nonsense")
    r = seam("train-inbetween", *common, "--steps", "9", "--resume", cache=tmp_path / "cache")
    assert "demo.seamnn.ckpt" in one_line(r, 1)


def test_a_time_budget_is_planned_again_from_the_pace_of_the_first_steps(tmp_path, monkeypatch, capsys):
    """The start's timing came out 30% slow on LAFAN1 (each gap length's first step is
    slower), so a 39-minute budget trained 30. The plan is made again from the steps the
    first REPLAN_S seconds took: here from the first step, the start's plan made absurd."""
    pytest.importorskip("torch")
    from app.cli import learn
    from core.learn import train

    folder = tmp_path / "db"
    write_demo_folder(folder)
    out = tmp_path / "demo.seamnn"
    monkeypatch.setattr(learn, "REPLAN_S", 0.0)
    monkeypatch.setattr(train, "steps_for", lambda trainer, seconds: 10**6)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    argv = ["--db", str(folder), "-o", str(out), "--size", "32,1,2,64", "--batch", "8", "--threads", "1"]
    assert learn.cmd_train_inbetween([*argv, "--minutes", "0.02", "--json"]) == 0
    tr = json.loads(capsys.readouterr().out)["training"]
    assert 1 <= tr["steps"] == tr["planned_steps"] < 10**6


def test_without_torch_the_command_says_how_to_get_it(tmp_path):
    code = (
        "import sys; sys.modules['torch'] = None\n"
        "from app.cli import main\n"
        f"sys.exit(main(['train-inbetween', '--db', {str(tmp_path)!r}, '-o', {str(tmp_path / 'm.seamnn')!r}]))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert "pip install seam[train]" in one_line(r, 1)


def test_core_learn_runs_without_importing_torch():
    code = (
        "import sys\n"
        "import core.learn, core.learn.evaluate, core.learn.infill, core.learn.modelfile\n"
        "assert 'torch' not in sys.modules, 'torch was imported'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_a_rig_under_a_static_reference_joint(source):
    """A joint above the hips that never moves (Bandai's joint_Root): the model works on the
    lifted motion, and a zero output layer still gives the baseline."""
    from core.skeleton import Skeleton

    clip = demo.box_turn(30.0).clip
    sk = clip.skeleton
    names = ["Reference", *sk.names]
    parents = np.r_[-1, sk.parents + 1]
    parents[1] = 0
    channels = [("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"), *sk.channels]
    ref = Skeleton(names, parents, np.r_[[[0.0, 0.0, 0.0]], sk.offsets], channels)
    F = clip.n_frames
    rot = np.concatenate([np.tile([1.0, 0, 0, 0], (F, 1, 1)), clip.rotations], axis=1)
    tr = np.concatenate([np.zeros((F, 1, 3)), clip.translations], axis=1)
    rig = Rig(ref, source.rig.facing)
    assert rig.joints[0] == 1 and 0 not in rig.joints
    model = Model(
        rig,
        Sizes.at(30.0),
        TINY,
        np.array([10.0, 2.0, 10.0]),
        initial_weights(TINY, len(rig.joints), np.random.default_rng(0)),
    )
    C, n, s = 10, 20, 50
    r, t = fill(model, rot[s : s + C], tr[s : s + C], rot[s + C + n], tr[s + C + n], n)
    br, bt = protocol.interpolation(quat.unroll(rot[s : s + C + n + 1])[None], tr[None, s : s + C + n + 1], n, C)
    np.testing.assert_allclose(quat.canonical(r), quat.canonical(br[0]), atol=1e-9)
    np.testing.assert_allclose(t, bt[0], atol=1e-9)


def test_torch_forward_kinematics_by_level_equals_numpys(source):
    """The loss's FK (one hierarchy level at a time) against windows.positions (joint by joint)."""
    torch = pytest.importorskip("torch")
    from core.learn import train
    from core.learn.windows import positions

    rot, root, _ = source.sample(np.random.default_rng(3), 4, Sizes.at(source.fps))
    want_r, want_p = positions(source.rig, rot, root)
    f = lambda a: torch.from_numpy(np.ascontiguousarray(a, np.float32))
    got_r, got_p = train.forward_kinematics(source.rig.parents, f(source.rig.offsets), f(rot), f(root))
    assert np.abs(got_p.numpy() - want_p).max() < 1e-3  # cm, float32
    assert np.abs(got_r.numpy() - want_r).max() < 1e-5


def test_gaps_drawn_by_length_are_as_likely_as_they_are_long(source):
    sizes = Sizes.at(source.fps)
    _, _, n = source.sample(np.random.default_rng(0), 4000, sizes, by_length=True)
    assert n.min() >= sizes.min_missing and n.max() <= sizes.max_missing
    lo, hi = sizes.min_missing, sizes.max_missing
    short, long_ = (n < (lo + hi) / 2).mean(), (n >= (lo + hi) / 2).mean()
    assert long_ > 1.5 * short  # uniform: about equal
    _, _, u = source.sample(np.random.default_rng(0), 4000, sizes)
    assert abs((u < (lo + hi) / 2).mean() - 0.5) < 0.05


def test_a_mirrored_fill_is_the_mirror_of_the_fill_of_the_mirror(source):
    """fill() averages the model's guess with its guess for the mirror image, mirrored
    back: so the window's mirror is filled with the mirror of its frames (what the network
    alone, trained on both but not symmetric, does not do)."""
    from core.transition import mirror

    model = _model(source, out_scale=0.05, seed=3)
    sym = model.symmetry
    assert sym is not None
    clip = demo.step_touch(30.0).clip
    C, n, s = model.sizes.context, 18, 30
    win = (
        clip.rotations[s : s + C],
        clip.translations[s : s + C],
        clip.rotations[s + C + n],
        clip.translations[s + C + n],
    )
    mirrored = [(mirror.rotations if a.shape[-1] == 4 else mirror.vectors)(a, sym) for a in win]
    r, t = fill(model, *win, n)
    mr, mt = fill(model, *mirrored, n)
    np.testing.assert_allclose(quat.canonical(mirror.rotations(mr, sym)), quat.canonical(r), atol=1e-6)
    np.testing.assert_allclose(mirror.vectors(mt, sym), t, atol=1e-6)
    # one guess alone is not symmetric, and the average is not either guess
    pr, pt = fill(model, *win, n, mirrored=False)
    qr, qt = fill(model, *mirrored, n, mirrored=False)
    assert np.abs(mirror.vectors(qt, sym) - pt).max() > 1e-3
    assert np.abs(t - pt).max() > 1e-4
    np.testing.assert_allclose(t, 0.5 * (pt + mirror.vectors(qt, sym)), atol=1e-5)  # float32 network
