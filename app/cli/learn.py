"""`seam train-inbetween`: train a learned in-betweening model on the clips of a database
folder (core.learn; the training framework is the `train` extra, PyTorch on the CPU)."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from collections.abc import Callable

from app.cli.common import COMMANDS, _at, _bar, _fail, _open_db

INSTALL = "training needs PyTorch, which is not installed: pip install seam[train]"


REPLAN_S = 120.0  # a --minutes budget is planned again after every REPLAN_S seconds of training


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="seam train-inbetween",
        description=COMMANDS["train-inbetween"]
        + ". One model per skeleton: the database's largest group, or the one --skeleton names. "
        "The same data, --seed and --steps give the same model; --minutes turns a time budget "
        "into a number of steps from a short timing at the start, planned again every 2 minutes "
        "from the pace so far (the file records the steps).",
    )
    p.add_argument("--db", metavar="DIR", required=True, help="folder of capture files to train on (as `seam index`)")
    p.add_argument("-o", "--output", metavar="MODEL", required=True, help="the model file to write (.seamnn)")
    p.add_argument("--minutes", type=float, default=None, help="training time (default 30; ignored with --steps)")
    p.add_argument("--steps", type=int, default=None, help="train this many steps (instead of --minutes)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--resume", action="store_true", help="continue from MODEL and its checkpoint (MODEL.ckpt)")
    p.add_argument("--skeleton", metavar="CLIP", help="train for the skeleton of this clip (a file name without .bvh)")
    p.add_argument("--val", metavar="DIR", help="clips the learning curve is measured on (L2P of 1 s gaps)")
    p.add_argument("--checkpoint-minutes", type=float, default=5.0, help="how often MODEL is written (default 5)")
    p.add_argument("--curve-minutes", type=float, default=2.0, help="how often the curve is measured (default 2)")
    p.add_argument("--threads", type=int, default=2, help="CPU threads torch uses (default 2)")
    p.add_argument("--batch", type=int, default=32, help="windows per step (default 32)")
    p.add_argument("--lr", type=float, default=2e-3, help="peak learning rate (default 0.002)")
    p.add_argument(
        "--weight-decay",
        type=float,
        default=0.1,
        help="decoupled weight decay of the matrices, per unit of learning rate (AdamW's; default 0.1)",
    )
    p.add_argument(
        "--size",
        default="128,3,4,512",
        metavar="D,L,H,F",
        help="the network: model width, layers, heads, feed-forward width (default 128,3,4,512)",
    )
    p.add_argument(
        "--gaps",
        choices=["by-length", "uniform"],
        default="by-length",
        help="the gap lengths trained on: as likely as they are long (default), or uniform",
    )
    p.add_argument("--cache", metavar="DIR", help="where the database cache goes (default: $XDG_CACHE_HOME/seam/db)")
    p.add_argument("--no-mirror", action="store_true", help="do not add the mirror image of each clip")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    p.add_argument("--json", action="store_true", help="print the training figures as JSON")
    return p


def _group(db, name: str | None):
    """The group to train for: the one holding clip `name`, else the largest; or a message."""
    groups = list(db.groups.values())
    if name is None:
        return max(groups, key=lambda g: g.n_frames), None
    for g in groups:
        if any(e.name == name and not e.mirrored for e in g.entries):
            return g, None
    return None, f"--skeleton {name}: no clip of that name in the database"


class _Interrupt:
    """Ctrl+C asks the loop to stop after the step it is in (then a checkpoint is written);
    a second Ctrl+C stops at once."""

    def __init__(self):
        self.asked = False
        self._old = signal.getsignal(signal.SIGINT)
        signal.signal(signal.SIGINT, self._handle)

    def _handle(self, signum, frame):
        if self.asked:
            raise KeyboardInterrupt
        self.asked = True

    def restore(self) -> None:
        signal.signal(signal.SIGINT, self._old)


def cmd_train_inbetween(argv) -> int:
    args = _parser().parse_args(argv)
    try:
        return _train(args)
    except KeyboardInterrupt:  # before the training loop (reading the clips, timing a step)
        _fail("interrupted before training began: nothing was written")
        return 130


def _train(args) -> int:
    try:
        import torch
    except ImportError:
        _fail(INSTALL)
        return 1
    from core import io
    from core.clip import Markers
    from core.learn import evaluate, modelfile, train
    from core.learn.model import Architecture
    from core.learn.windows import Sizes, Source, frames

    if args.steps is not None and args.steps < 1:
        _fail(f"--steps must be 1 or more, got {args.steps}")
        return 2
    if args.minutes is not None and not args.minutes > 0:
        _fail(f"--minutes must be more than 0, got {args.minutes}")
        return 2
    try:
        d, layers, heads, ff = (int(x) for x in args.size.split(","))
        arch = Architecture(d, layers, heads, ff)
        if min(d, layers, heads, ff) < 1 or d % heads:
            raise ValueError
    except ValueError:
        _fail(f"--size {args.size}: four positive numbers D,L,H,F with D a multiple of H")
        return 2
    torch.set_num_threads(max(1, args.threads))
    out = args.output
    ckpt_path = modelfile.checkpoint_path(out)
    if not os.path.isdir(os.path.dirname(os.path.abspath(out))):
        _fail(f"{out}: its folder does not exist")
        return 2

    db, problem = _open_db(args)
    if db is None:
        _fail(problem)
        return 1
    group, problem = _group(db, args.skeleton)
    if group is None:
        _fail(problem)
        return 2
    source = Source.of_group(group)
    sizes = Sizes.at(group.fps)
    data = {
        "hash": source.digest(),
        "folder": os.path.abspath(args.db),
        "clips": sum(not e.mirrored for e in group.entries),
        "mirrored": group.symmetry is not None,
        "frames": source.n_frames,
        "fps": group.fps,
        "other_skeletons": len(db.groups) - 1,
    }

    settings = train.Settings(
        arch=arch,
        batch=args.batch,
        lr=args.lr,
        seed=args.seed,
        gaps=args.gaps.replace("-", "_"),
        weight_decay=args.weight_decay,
    )
    done_minutes, curve = 0.0, []
    if args.resume:
        try:
            model = modelfile.load(out)
            head, arrays = modelfile.load_checkpoint(ckpt_path)
        except io.FormatError as e:
            _fail(f"{e} (--resume needs the model and its checkpoint {os.path.basename(ckpt_path)})")
            return 1
        if head.get("weights") != modelfile.weights_hash(model.weights):
            _fail(f"{ckpt_path}: the checkpoint is not of {out}'s weights (written by another run)")
            return 1
        if model.info.get("data", {}).get("hash") != data["hash"]:
            _fail(f"{out}: trained on other data than {args.db} holds now (the data hash differs)")
            return 1
        try:
            s = head["settings"]
            settings = train.Settings(
                Architecture(**s["architecture"]),
                s["batch"],
                s["lr"],
                s["warmup"],
                s["final_lr"],
                s["clip"],
                s["seed"],
                gaps=s.get("gaps", "uniform"),
                weight_decay=s.get("weight_decay", 0.0),
            )
            trainer = train.Trainer(source, sizes, settings, int(head["total"]), model, dict(head, arrays=arrays))
        except (KeyError, TypeError, ValueError) as e:  # a checkpoint written by no Seam
            _fail(f"{ckpt_path}: not a checkpoint this Seam can resume ({type(e).__name__}: {e})")
            return 1
        done_minutes = float(model.info.get("training", {}).get("minutes", 0.0))
        curve = list(model.info.get("training", {}).get("curve", []))
        if args.steps is not None:
            trainer.total = args.steps
        elif args.minutes is not None:
            trainer.total = trainer.step + train.steps_for(trainer, 60.0 * args.minutes)
        if trainer.step >= trainer.total:
            _fail(f"{out} is trained for {trainer.step} steps already; --steps more than that trains on")
            return 2
    else:
        trainer = train.Trainer(source, sizes, settings, 1)
        trainer.total = args.steps or train.steps_for(trainer, 60.0 * (args.minutes or 30.0))

    measure: Callable[[train.Trainer], None] | None = None
    val_n = min(sizes.max_missing, frames(1.0, sizes.fps))
    if args.val:
        vclips = []
        first = trainer.model()
        for path in io.capture_files(args.val):
            try:
                c = io.load(path)
            except io.FormatError:
                continue
            if isinstance(c, Markers):
                continue
            try:
                modelfile.check(first, c)
            except modelfile.Mismatch:
                continue
            vclips.append(c)
        if not vclips:
            _fail(f"--val {args.val}: no clip there is of the skeleton and frame rate trained for")
            return 2
        vw = evaluate.windows(vclips, sizes.fps, sizes.context)
        keep = max(1, len(vw) // 128)
        from core.transition.protocol import Windows

        vw = Windows(vw.rotations[::keep], vw.translations[::keep], vw.origin[::keep])
        vstd = evaluate.position_std(group, sizes.context)
        base = evaluate.l2p(trainer.model(), vw, val_n, vstd, interpolation=True)

        def measure_curve(t) -> None:
            v = evaluate.l2p(t.model(), vw, val_n, vstd)
            curve.append({"minutes": round(minutes(), 3), "step": t.step, "l2p": v, "ratio": v / base})

        measure = measure_curve

    t_start = time.monotonic()

    def minutes() -> float:
        return done_minutes + (time.monotonic() - t_start) / 60.0

    def info() -> dict:
        recent = trainer.losses[-100:]
        losses = {k: sum(x[k] for x in recent) / len(recent) for k in recent[0]} if recent else {}
        return {
            "data": data,
            "training": {
                "steps": trainer.step,
                "planned_steps": trainer.total,
                "minutes": round(minutes(), 3),
                "threads": torch.get_num_threads(),
                "settings": settings.as_json(),
                "final_losses": losses,
                "curve": curve,
                "curve_gap_frames": val_n if args.val else None,
                "torch": torch.__version__,
            },
        }

    def checkpoint(t) -> None:
        model = t.model(info())
        head, arrays = t.optimiser_state()
        head.update(settings=settings.as_json(), weights=modelfile.weights_hash(model.weights))
        modelfile.save(out, model)
        modelfile.save_checkpoint(ckpt_path, head, arrays)

    bar = _bar(trainer.total, "step", args.progress)
    bar.n = trainer.step

    # a --minutes budget: the steps planned from the start's timing are planned again every
    # REPLAN_S seconds from the pace so far (the start's timing came out 30% slow, since
    # each new gap length's first step is slower; planned again once, at 2 minutes, a
    # 39-minute budget still trained 33)
    budget_s = None if args.steps is not None else 60.0 * (args.minutes or 30.0)
    replan = {"from": trainer.step, "at": REPLAN_S}

    def on_step(t, losses) -> None:
        _at(bar, t.step, f"loss {losses['total']:.4f}")
        if budget_s is None:
            return
        spent = time.monotonic() - t_start
        if spent >= replan["at"]:
            rate = (t.step - replan["from"]) / spent
            t.total = t.step + max(0, int((budget_s - spent) * rate))  # spent: the loop ends
            bar.total = t.total
            replan["at"] = spent + REPLAN_S

    stop = _Interrupt()
    try:
        finished = train.run(
            trainer,
            train.Run(
                on_step,
                lambda: stop.asked,
                checkpoint,
                60.0 * args.checkpoint_minutes,
                measure,
                60.0 * args.curve_minutes,
            ),
        )
        checkpoint(trainer)
    except KeyboardInterrupt:
        bar.close()
        kept = f"{out} keeps its last checkpoint" if os.path.exists(out) else "no model was written"
        _fail(f"interrupted at step {trainer.step} of {trainer.total}: {kept}; --resume continues from it")
        return 130
    finally:
        stop.restore()
    bar.close()
    if not finished:
        _fail(f"interrupted: {out} keeps the checkpoint of step {trainer.step} of {trainer.total}; --resume continues")
        return 130
    figures = info()
    n_params = trainer.model().n_parameters
    if args.json:
        print(json.dumps(dict(figures, model=out, parameters=n_params, sizes=sizes.as_json()), indent=2))
    else:
        tr = figures["training"]
        loss = tr["final_losses"].get("total", float("nan"))
        print(
            f"{out}: {n_params} parameters, {tr['steps']} steps in {tr['minutes']:.1f} min, "
            f"loss {loss:.4f}; {data['clips']} clips ({data['frames']} frames with mirrors) at {data['fps']:g} fps"
        )
        for c in curve:
            print(
                f"  {c['minutes']:6.1f} min  step {c['step']:>6}  "
                f"L2P({val_n} frames) {c['l2p']:.4f}  ({c['ratio']:.3f}x interpolation)"
            )
    sys.stdout.flush()
    return 0
