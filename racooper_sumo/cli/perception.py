"""``perception train`` and ``perception eval``: the BEV detector on a recording's frames."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import finite_float, load_split, positive_int, whole_number
from racooper_sumo.cli.options import reads, refuse_unread
from racooper_sumo.cli.output import check_output_file
from racooper_sumo.config import load_config

PERCEPTION_READS = (
    reads(
        "perception train",
        "data config val_frames test_frames epochs batch_size lr out resume init",
    ),
    reads("perception eval", "data config val_frames test_frames weights"),
)
"""The options `perception train` and `perception eval` read (`cli.options`)."""


def _cmd_perception_train(args: argparse.Namespace) -> int:
    refuse_unread(args, PERCEPTION_READS[0], PERCEPTION_READS)
    if args.resume and args.init is not None:
        raise ValueError(
            f"--init {args.init} with --resume: a resumed run continues its own weights; drop "
            "--init (it starts a new run from those weights)"
        )
    config = load_config(args.config)
    out = args.out or Path("runs/detector/detector.pt")
    check_output_file(out, "--out")
    if args.resume and not out.with_suffix(".train_state.pt").is_file():
        raise ValueError(
            f"--resume: no training state {out.with_suffix('.train_state.pt')} to continue; "
            "run without --resume to start fresh, or pass the --out of the run to continue"
        )
    if args.init is not None and not args.init.is_file():
        raise ValueError(f"--init {args.init}: not found; pass an existing detector file")
    from racooper_sumo.perception.detector import train_detector, warm_start
    from racooper_sumo.perception.model import BevDetector

    dataset, split, load_samples = load_split(args, config)
    print(
        f"{args.data}: {len(dataset)} frames in {len(dataset.scenes)} scenes; "
        f"train {len(split.train)}, val {len(split.val)}, test {len(split.test)} frames"
    )
    train = load_samples(dataset, split.train, config.perception)
    val = load_samples(dataset, split.val, config.perception)
    import torch

    # Seed the initial weights without touching the global RNG of the caller.
    with torch.random.fork_rng():
        torch.manual_seed(config.seed)
        model = BevDetector(config.perception, config.features)
    if args.init is not None and not args.resume:
        copied = warm_start(model, args.init)
        print(f"--init {args.init}: {len(copied)} tensors of matching shape copied")
    train_detector(
        model,
        train,
        val,
        epochs=args.epochs,
        checkpoint_path=out,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=config.seed,
        resume=args.resume,
    )
    print(f"wrote {out}")
    return 0


def _cmd_perception_eval(args: argparse.Namespace) -> int:
    from racooper_sumo.perception.detector import evaluate_bounds, load_detector

    refuse_unread(args, PERCEPTION_READS[1], PERCEPTION_READS)
    config = load_config(args.config)
    dataset, split, load_samples = load_split(args, config)
    model = load_detector(args.weights, config.perception, config.features)
    test = load_samples(dataset, split.test, config.perception)
    results = evaluate_bounds(model, test)
    print(f"{len(test)} test frames of {args.data}")
    print(f"{'setting':<12} {'AP@0.5':>8} {'AP@0.7':>8} {'L_det':>8}")
    for r in results:
        print(f"{r.setting:<12} {100 * r.ap50:>8.1f} {100 * r.ap70:>8.1f} {r.det_loss:>8.3f}")
    return 0


def _add_split_parser(
    perception_commands: argparse._SubParsersAction, name: str, func, helptext: str
) -> argparse.ArgumentParser:
    """A ``perception`` subcommand with the options both share: the recording and its split."""
    sub = perception_commands.add_parser(name, help=helptext)
    sub.add_argument("--data", type=Path, required=True, help="recording / V2X-Sim root")
    sub.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
    sub.add_argument("--val-frames", type=whole_number, default=15, help="validation frames (15)")
    sub.add_argument("--test-frames", type=whole_number, default=300, help="test frames (300)")
    sub.set_defaults(func=func)
    return sub


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``perception train`` and ``perception eval`` to the subcommands."""
    perception = commands.add_parser("perception", help="train or evaluate the BEV detector")
    perception_commands = perception.add_subparsers(dest="perception_command", required=True)
    train = _add_split_parser(
        perception_commands, "train", _cmd_perception_train, "train the detector on a recording"
    )
    train.add_argument("--epochs", type=positive_int, default=8, help="epochs (default 8)")
    train.add_argument("--batch-size", type=positive_int, default=8, help="frames a step")
    train.add_argument("--lr", type=finite_float, default=2e-3, help="peak learning rate")
    train.add_argument(
        "--out",
        type=Path,
        help="weights file (default runs/detector/detector.pt); `--weights FILE` uses it",
    )
    train.add_argument("--resume", action="store_true", help="continue a checkpoint")
    train.add_argument(
        "--init",
        type=Path,
        help="start from the tensors of these detector weights whose shapes match",
    )
    evaluate = _add_split_parser(
        perception_commands, "eval", _cmd_perception_eval, "AP of the bounds on the test split"
    )
    evaluate.add_argument("--weights", type=Path, help="weights (default: the shipped ones)")
