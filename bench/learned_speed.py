"""How long the numpy in-betweening model takes to fill one gap: the median of 50 runs of
core.learn.fill (one window, 30 missing frames at 30 fps: canonical frame, tokens, the
network, the frame undone), as Seam fills (with the window's mirror image, mirrored back
and averaged) and the window alone, and of the network's forward pass alone; and, where torch is
installed, how far the numpy forward pass is from torch's on the same weights.

    .venv/bin/python bench/learned_speed.py [--model MODEL] [--n 30] [--runs 50]

Without --model: the default architecture with random weights, on the demo skeleton at
30 fps (31 moved joints; LAFAN1's has 22).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from core import demo  # noqa: E402
from core.learn import fill, load  # noqa: E402
from core.learn.model import Architecture, Model, initial_weights, tokens  # noqa: E402
from core.learn.windows import Rig, Sizes, model_joints  # noqa: E402


def random_model(fps: float = 30.0, seed: int = 0) -> tuple[Model, object]:
    clip = demo.step_touch(fps).clip
    sk = clip.skeleton
    arch = Architecture()
    rng = np.random.default_rng(seed)
    w = initial_weights(arch, len(model_joints(sk)), rng)
    w["out.weight"] = (rng.standard_normal(w["out.weight"].shape) * 0.02).astype(np.float32)
    return Model(Rig(sk, np.array([0.0, 0.0, 1.0])), Sizes.at(fps), arch, np.array([10.0, 2.0, 10.0]), w), clip


def median_ms(fn, runs: int) -> float:
    fn()
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000.0 * float(np.median(times))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default=None)
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--runs", type=int, default=50)
    args = ap.parse_args(argv)
    if args.model:
        model = load(args.model)
        clip = demo.step_touch(model.sizes.fps).clip
        if clip.skeleton.names != model.rig.skeleton.names:
            # the model's own skeleton at rest, moved a little: timing needs no real motion
            sk = model.rig.skeleton
            F = 60
            rot = np.tile(sk.rest_rotations, (F, 1, 1))
            tr = np.tile(sk.offsets, (F, 1, 1))
            from core.clip import Clip

            clip = Clip(sk, rot, tr, 1.0 / model.sizes.fps)
    else:
        model, clip = random_model()
    C, n = model.sizes.context, args.n
    s = 5
    ctx_r, ctx_t = clip.rotations[s : s + C], clip.translations[s : s + C]
    tgt_r, tgt_t = clip.rotations[s + C + n], clip.translations[s + C + n]
    t_fill = median_ms(lambda: fill(model, ctx_r, ctx_t, tgt_r, tgt_t, n), args.runs)
    t_alone = median_ms(lambda: fill(model, ctx_r, ctx_t, tgt_r, tgt_t, n, mirrored=False), args.runs)
    J = model.n_joints
    rng = np.random.default_rng(1)
    q = rng.standard_normal((1, C + n + 1, J, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    tok = tokens(q, rng.standard_normal((1, C + n + 1, 3)), n, model.sizes, model.pos_scale)
    t_fwd = median_ms(lambda: model.forward(tok.x, tok.key), args.runs)
    print(
        f"model: {model.n_parameters} parameters, {model.arch.layers} layers of width {model.arch.d_model}, "
        f"{J} joints; one window of {C} + {n} + 1 frames at {model.sizes.fps:g} fps"
    )
    mirrors = "with its mirror" if model.symmetry is not None else "no mirror: the skeleton is not symmetric"
    print(f"fill (whole gap):      {t_fill:6.2f} ms  (median of {args.runs}; {mirrors})")
    print(f"fill, the window alone:{t_alone:6.2f} ms")
    print(f"network forward pass:  {t_fwd:6.2f} ms")
    try:
        import torch

        from core.learn.train import net_of
    except ImportError:
        print("torch is not installed: no comparison")
        return 0
    net = net_of(model.weights, model.arch, J)
    with torch.no_grad():
        y32 = net(torch.from_numpy(tok.x.astype(np.float32)), torch.from_numpy(tok.key)).numpy()
        y64 = net.double()(torch.from_numpy(tok.x), torch.from_numpy(tok.key)).numpy()
    y = model.forward(tok.x, tok.key)
    print(f"numpy - torch float32: {np.abs(y - y32).max():.2e} max  (outputs up to {np.abs(y).max():.2f})")
    print(f"numpy - torch float64: {np.abs(y - y64).max():.2e} max")
    return 0


if __name__ == "__main__":
    sys.exit(main())
