"""Learned in-betweening (issue 25): a small transformer trained on the user's own clips,
run in numpy.

windows    window sizes in seconds, the joints a model moves, the canonical frame, the
           training windows of a database group
model      the network (Δ-interpolator style) and its numpy forward pass
infill     fill(): the missing frames of a clip's own skeleton from its context and target
modelfile  the model file (.seamnn) and training checkpoints, checked; check(model, clip)
evaluate   the in-betweening protocol's L2P of a model on windows of clips
train      the same network in torch, its losses and its training loop (the `train`
           extra: imported only by `seam train-inbetween`, never by the rest of core)
"""

from .infill import fill
from .model import Model
from .modelfile import Mismatch, check, load, save

__all__ = ["Mismatch", "Model", "check", "fill", "load", "save"]
