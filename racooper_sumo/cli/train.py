"""``train``: the RACooper (HPPO) or flat PPO policy on a recording's frames, or HPPO live on a
city of RSUs (``--rsu-junction all`` or a list: one set of weights shared by every RSU)."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import (
    add_sim_arguments,
    finite_float,
    load_split,
    positive_int,
    sim_config,
    whole_number,
)
from racooper_sumo.cli.checks import check_memory
from racooper_sumo.cli.options import Reads, reads, refuse_unread
from racooper_sumo.cli.output import check_output_file
from racooper_sumo.config import REWARD_KINDS

DEFAULT_ENV_WORKERS = 2
"""Processes a recording's training envs are stepped in (`rl.sharded`): one a core of a
2-core laptop; the learner's process waits while they step."""


def _hppo_config(args: argparse.Namespace, seed: int):
    """HPPOConfig of ``--preset``, then ``--entropy-coef``, then every ``--hppo FIELD=VALUE``."""
    import dataclasses

    from racooper_sumo.rl.hppo import HPPOConfig, hppo_preset

    fields = {f.name: f for f in dataclasses.fields(HPPOConfig) if f.name != "seed"}
    values: dict = {"seed": seed, "entropy_coef": args.entropy_coef}
    for item in args.hppo:
        name, sep, text = item.partition("=")
        if not sep or name not in fields:
            raise ValueError(
                f"--hppo {item}: expected FIELD=VALUE with FIELD one of {', '.join(fields)}"
            )
        default = fields[name].default
        try:
            if isinstance(default, tuple):
                values[name] = tuple(int(v) for v in text.split(","))
            else:
                values[name] = type(default)(text)
        except ValueError:
            raise ValueError(f"--hppo {item}: {text!r} is not a {type(default).__name__}") from None
    return hppo_preset(args.preset, **values)


TRAIN_OPTIONS = "task config bandwidth_mhz period_ms fading seed episodes threads algo out log_dir"
"""What every mode of `train` reads."""

TRAIN_READS = (
    reads(
        "train --data",
        TRAIN_OPTIONS + " data envs env_workers encodings val_every val_frames test_frames "
        "resume weights entropy_coef reward preset hppo links",
        "a recording brings its own traffic and RSU",
        refused="cities backend ray_address",
    ),
    reads(
        "train --data --algo flat_ppo",
        TRAIN_OPTIONS + " data envs val_frames test_frames weights entropy_coef reward",
        "flat PPO (Stable-Baselines3) takes no validation, encodings or HPPO settings; the "
        "recording brings its traffic and RSU",
        refused="env_workers resume cities backend ray_address",
    ),
    reads(
        "train --rsu-junction all",
        TRAIN_OPTIONS + " net density speed rsu_junction val_periods cities backend "
        "ray_address val_every resume weights entropy_coef reward preset hppo",
        "a city steps one env per RSU and validates on its city periods, --val-periods",
        refused="data env_workers",
    ),
)
"""The options `train` reads on a recording (HPPO, flat PPO) and live on a city."""


def _train_mode(args: argparse.Namespace, config) -> Reads | None:
    """The `TRAIN_READS` of this command line; None for neither a recording nor a city."""
    from racooper_sumo.scenario import names_city

    if names_city(config.traffic.rsu_junction):
        return TRAIN_READS[2]
    if args.data is None:
        return None
    return TRAIN_READS[1 if args.algo == "flat_ppo" else 0]


def _cmd_train(args: argparse.Namespace) -> int:
    import torch

    # One torch thread: the fastest here (the second core runs the power level's update and
    # an env worker), and the same seed gives the same weights on every machine.
    torch.set_num_threads(args.threads)
    config = sim_config(args)
    mode = _train_mode(args, config)
    if mode is not None:  # else neither --data nor a city: refused below, naming --data
        refuse_unread(args, mode, TRAIN_READS)
    if args.links is not None:  # the envs' M: the mix's largest
        from racooper_sumo.config import with_overrides

        config = with_overrides(config, {"channel": {"num_links": max(args.links)}})
    hppo = _hppo_config(args, config.seed)
    log_dir = args.log_dir or Path("runs") / args.algo
    out = args.out or log_dir / ("flat_ppo.zip" if args.algo == "flat_ppo" else "racooper_hppo.pt")
    envs_defaulted = args.envs is None
    args.envs = _envs(args, hppo, log_dir)
    if args.env_workers is not None and args.env_workers > args.envs:
        raise ValueError(
            f"--env-workers {args.env_workers} with --envs {args.envs}: each worker steps at "
            f"least one env; pass --env-workers <= {args.envs}"
        )
    if args.data is not None and args.episodes < args.envs:
        default = ""
        if envs_defaulted and args.algo == "hppo":
            default = f" (the default: the preset updates every {args.envs} episodes)"
        elif envs_defaulted:
            default = " (the default)"
        raise ValueError(
            f"--episodes {args.episodes} with --envs {args.envs}{default}: the envs' episodes "
            f"end together, so at least {args.envs} are trained; pass --episodes >= "
            f"{args.envs} or fewer --envs"
        )
    if args.algo == "flat_ppo" and args.resume:
        raise ValueError("--resume: flat PPO training cannot resume; drop --resume")
    from racooper_sumo.rl.train import check_resume
    from racooper_sumo.scenario import names_city

    check_resume(log_dir, args.resume)
    check_output_file(out, "--out")
    if args.data is None or names_city(config.traffic.rsu_junction):
        return _train_city(args, config, hppo, out, log_dir)
    if args.env_workers is not None and args.algo == "flat_ppo":
        raise ValueError("--env-workers: flat PPO trains its envs in this process; drop it")
    env_workers = args.env_workers or min(DEFAULT_ENV_WORKERS, args.envs)
    if args.cities != 1 or args.backend is not None or args.ray_address is not None:
        raise ValueError(
            "--cities, --backend and --ray-address spread a city's rollouts over Ray workers; "
            "a recording trains in this process (--envs): drop them, or train live on a city "
            "(--rsu-junction all, no --data)"
        )
    in_process = args.algo == "flat_ppo" or env_workers == 1
    check_memory(
        config, f"train ({args.envs} envs)", envs=args.envs,
        frames=1 if in_process else env_workers,
        processes=1 if in_process else env_workers + 1,
        dense_start=config.perception.fusion == "attention",  # max fusion: sparse starts
    )  # fmt: skip
    if not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or V2X-Sim root")
    from racooper_sumo.rl.train import train_racooper

    dataset, split, _ = load_split(args, config)
    if args.links is not None and max(args.links) > dataset.num_cavs:
        raise ValueError(
            f"--links {','.join(map(str, args.links))}: {args.data} holds {dataset.num_cavs} "
            f"CAV slots a frame, so slots past {dataset.num_cavs} would stay empty; record at "
            f"channel.num_links = {max(args.links)}, or pass numbers up to {dataset.num_cavs}"
        )
    if args.algo == "flat_ppo":
        from racooper_sumo.rl.flat_ppo import train_flat_ppo

        print(f"training flat PPO for {args.episodes} episodes on {len(split.train)} frames")
        model = train_flat_ppo(
            config,
            args.data,
            split.train,
            args.episodes,
            out,
            num_envs=args.envs,
            detector_path=args.weights,
            entropy_coef=args.entropy_coef,
        )
        trained = model.num_timesteps // config.timing.steps_per_period
        print(f"trained {trained} episodes (whole rollouts); wrote {out}")
        return 0
    encodings = _encodings_folder(args)
    print(
        f"training HPPO for {args.episodes} episodes on {len(split.train)} frames of {args.data} "
        f"({config.channel.bandwidth_hz / 1e6:g} MHz, {args.envs} envs in "
        f"{env_workers} process{'es' if env_workers > 1 else ''}, reward "
        f"{config.reward.kind}), validating on "
        f"{len(split.val)} frames every {args.val_every} episodes"
    )
    agent = train_racooper(
        config,
        args.data,
        split.train,
        split.val,
        args.episodes,
        out,
        log_dir,
        num_envs=args.envs,
        val_every=args.val_every,
        hppo=hppo,
        resume=args.resume,
        detector_path=args.weights,
        env_workers=env_workers,
        encodings=encodings,
        links_mix=args.links,
    )
    print(f"trained {agent.episodes_done} episodes; wrote {out}; logs in {log_dir}")
    return 0


def link_mix(text: str) -> tuple[int, ...]:
    """``--links 4,8,16``: sorted distinct whole numbers >= 1."""
    try:
        values = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: pass whole numbers of link slots separated by commas, e.g. 4,8,16"
        ) from None
    if any(v < 1 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: every number of link slots must be >= 1")
    return tuple(sorted(set(values)))


FLAT_PPO_ENVS = 10
"""``--envs`` of flat PPO when not given."""


def _envs(args: argparse.Namespace, hppo, log_dir: Path) -> int:
    """``--envs``, or its default: for HPPO the preset's episodes an update
    (``update_every_episodes``: 50 for the shipped preset, 10 for ``paper``), so each rollout
    is that many whole episodes played side by side, none cut at the rollout's end; with
    ``--resume``, those of the run continued (its saved settings train on, not the command
    line's); for flat PPO :data:`FLAT_PPO_ENVS`."""
    if args.envs is not None:
        return args.envs
    if args.algo == "flat_ppo":
        return FLAT_PPO_ENVS
    state = log_dir / "training_state.pt"
    if args.resume and state.is_file():
        from racooper_sumo.rl.agent import saved_config

        return saved_config(state).update_every_episodes
    return hppo.update_every_episodes


def _encodings_folder(args: argparse.Namespace) -> Path | None:
    """The folder of ``--encodings`` (default: the recording's ``encodings/``), made and
    checked writable now rather than at a frame's first visit; None for ``off``."""
    from racooper_sumo.cli.output import OutputFolder
    from racooper_sumo.rl.encoding_store import STORE_DIR

    if args.encodings == "off":
        return None
    if args.encodings is not None and not args.encodings.strip():
        raise ValueError("--encodings '': empty; pass a folder, or --encodings off")
    folder = Path(args.encodings) if args.encodings is not None else args.data / STORE_DIR
    try:
        with OutputFolder(folder, "--encodings", lock=False):
            pass  # made and proved writable; kept for the run
    except ValueError as exc:
        raise ValueError(f"{exc}, or --encodings off to encode every frame in each run") from None
    return folder


def _train_city(args, config, hppo, out: Path, log_dir: Path) -> int:
    """HPPO live on the city of ``--rsu-junction`` (`city.train_city`)."""
    from racooper_sumo.cli.arguments import backend_of, check_net_rsus
    from racooper_sumo.scenario import names_city

    spec = config.traffic.rsu_junction
    if args.data is not None:
        raise ValueError(
            f"--data with --rsu-junction {spec}: a recording holds one RSU's frames; drop "
            "--data to train live on the city, or pass one junction id"
        )
    if not names_city(spec):
        raise ValueError(
            "--data is required to train on a recording; or pass --rsu-junction all (or a "
            "comma list) to train live on a city of RSUs"
        )
    if args.algo != "hppo":
        raise ValueError(f"--algo {args.algo} with --rsu-junction {spec}: a city trains hppo")
    if args.env_workers is not None:
        raise ValueError(
            "--env-workers splits a recording's envs; a city's RSUs step in one SUMO run "
            "(spread cities with --cities and --backend ray): drop it"
        )
    rsus = check_net_rsus(args.net, spec)
    backend = backend_of(args)
    if backend == "local" and args.cities != 1:
        raise ValueError(
            f"--cities {args.cities}: libsumo runs one simulation per process, so each further "
            "city is a Ray worker; add --backend ray (or --ray-address), or drop --cities"
        )
    rows = len(rsus) * args.cities
    check_memory(
        config, f"train ({args.cities} x {len(rsus)} RSUs)", envs=rows, frames=rows,
        processes=args.cities + (backend != "local"),
    )  # fmt: skip
    if args.episodes < rows:
        raise ValueError(
            f"--episodes {args.episodes} with {args.cities} x {len(rsus)} RSUs: a city period "
            f"gives one episode per RSU; pass --episodes >= {rows}"
        )
    from racooper_sumo.city_training import train_city

    where = (
        "in this process"
        if backend == "local"
        else f"{args.cities} cities on Ray workers ({args.ray_address or 'local Ray'})"
    )
    print(
        f"training HPPO for {args.episodes} episodes live on {len(rsus)} RSUs of {args.net} "
        f"({', '.join(rsus)}; one set of weights; {where}; "
        f"{config.channel.bandwidth_hz / 1e6:g} MHz, reward {config.reward.kind}), "
        f"validating on {args.val_periods} city periods every {args.val_every} episodes"
    )
    agent = train_city(
        config,
        args.net,
        spec,
        args.episodes,
        out,
        log_dir,
        val_periods=args.val_periods,
        val_every=args.val_every,
        hppo=hppo,
        resume=args.resume,
        detector_path=args.weights,
        cities=args.cities,
        backend=backend,
        ray_address=args.ray_address,
    )
    print(f"trained {agent.episodes_done} episodes; wrote {out}; logs in {log_dir}")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``train`` to the subcommands."""
    train = commands.add_parser(
        "train", help="train the RACooper (HPPO) policy on a recording, or live on a city"
    )
    add_sim_arguments(train, many_rsus=True)
    train.add_argument(
        "--data",
        type=Path,
        help="recording / V2X-Sim root (required, unless --rsu-junction names a city)",
    )
    train.add_argument(
        "--episodes", type=positive_int, default=20000, help="training episodes (20000)"
    )
    train.add_argument(
        "--envs",
        type=positive_int,
        help="batched envs of a recording (HPPO: the preset's episodes an update, 50, or 10 "
        "for --preset paper, so a rollout is that many whole episodes side by side; flat PPO: "
        f"{FLAT_PPO_ENVS}); a city steps one per RSU",
    )
    train.add_argument(
        "--env-workers",
        type=positive_int,
        help=f"HPPO on a recording: processes the envs are stepped in, a core each "
        f"({DEFAULT_ENV_WORKERS}, at most --envs; 1: in this process). The same seed gives the "
        "same weights at the same count",
    )
    train.add_argument(
        "--encodings",
        metavar="DIR|off",
        help="HPPO on a recording: folder where each frame's encoding is kept between runs, "
        "so a later run reads it instead of encoding the frame again (default: the "
        "recording's encodings/, about 2.3 MB a frame; the same weights either way; off: none)",
    )
    train.add_argument(
        "--threads",
        type=positive_int,
        default=1,
        help="torch threads of the training process (1)",
    )
    train.add_argument(
        "--val-periods",
        type=positive_int,
        default=5,
        help="a city: validation city periods of the first validation seed (5)",
    )
    train.add_argument(
        "--cities",
        type=positive_int,
        default=1,
        help="a city: copies of the city trained side by side, each its own SUMO run on a Ray "
        "worker (1; > 1 needs --backend ray)",
    )
    train.add_argument(
        "--backend",
        choices=("local", "ray"),
        help="a city: where its rollouts run: this process (local, the default) or Ray workers "
        "(ray; the default of --ray-address)",
    )
    train.add_argument(
        "--ray-address",
        help="a city: join the Ray cluster at this address (HOST:PORT of its head, or auto); "
        "implies --backend ray",
    )
    train.add_argument(
        "--algo", choices=("hppo", "flat_ppo"), default="hppo", help="learner (default hppo)"
    )
    train.add_argument(
        "--val-every", type=positive_int, default=100, help="validate every N episodes (100)"
    )
    train.add_argument("--val-frames", type=whole_number, default=15, help="validation frames (15)")
    train.add_argument("--test-frames", type=whole_number, default=300, help="test frames (300)")
    train.add_argument(
        "--out",
        type=Path,
        help="policy file (default: racooper_hppo.pt or flat_ppo.zip in --log-dir); "
        "`run --policy FILE` uses it",
    )
    train.add_argument(
        "--log-dir", type=Path, help="logs and training state (default runs/hppo or runs/flat_ppo)"
    )
    train.add_argument("--resume", action="store_true", help="continue from --log-dir's state")
    train.add_argument("--weights", type=Path, help="detector weights (default: shipped)")
    train.add_argument(
        "--entropy-coef",
        type=finite_float,
        default=0.01,
        help="entropy bonus weight of each actor (0.01); higher keeps exploring longer",
    )
    train.add_argument(
        "--reward",
        choices=REWARD_KINDS,
        help="reward of a step (reward.kind): paper (Eq. 21, default), normalised, value_rate "
        "or det_drop (see docs/training.md)",
    )
    train.add_argument(
        "--preset",
        choices=("large_batch", "paper"),
        default="large_batch",
        help="HPPO hyper-parameters: large_batch (shipped policy) or paper (Table II as written)",
    )
    train.add_argument(
        "--links",
        type=link_mix,
        metavar="M1,M2,..",
        help="HPPO on a recording: train over a mix of M: the envs get the largest M of link "
        "slots (channel.num_links) and each episode opens the first m of them, m drawn from "
        "the list (a recording's slots as recorded: record at the largest M); the policy file "
        "records the mix. Default: every episode at channel.num_links",
    )
    train.add_argument(
        "--hppo",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override an HPPOConfig field, e.g. --hppo gamma=0.9 --hppo update_every_episodes=50",
    )
    train.set_defaults(func=_cmd_train)
