"""A tiny in-betweening model for the tests: its output layer zero, so it makes exactly the
interpolation baseline (core.learn's oracle); what uses it tests the plumbing, not learning."""

from __future__ import annotations

import numpy as np

from core.learn.model import Architecture, Model, initial_weights
from core.learn.windows import Sizes, Source

TINY = Architecture(d_model=32, layers=1, heads=2, ff=64)


def tiny_model(source: Source, arch: Architecture = TINY, out_scale: float = 0.0, seed: int = 0) -> Model:
    """A model of `source`'s rig at its rate; `out_scale` > 0: a random output layer."""
    rng = np.random.default_rng(seed)
    w = initial_weights(arch, len(source.rig.joints), rng)
    if out_scale:
        w["out.weight"] = (rng.standard_normal(w["out.weight"].shape) * out_scale).astype(np.float32)
    return Model(
        source.rig, Sizes.at(source.fps), arch, np.array([10.0, 2.0, 10.0]), w, {"note": "test"}, "test.seamnn"
    )
