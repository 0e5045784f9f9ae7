"""The ``sb3-hgat`` command line: train, evaluate, curriculum, render, attention.

It parses and prints; what a run is (settings, models, training, the curriculum) lives in
:mod:`sb3_hgat.experiment`, which ``sb3-hgat tune`` and the benchmarks use too.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from sb3_hgat.experiment import (
    ALGORITHM_DEFAULTS,
    DEFAULTS,
    EVAL_SEED,
    TASK_DEFAULTS,
    ConfigError,
    TrainingInterrupted,
    TrainingPaused,
    budget_warning,
    curriculum,
    curriculum_stages,
    evaluate_saved,
    has_finished,
    load_for_task,
    load_hyperparams,
    make_envs,
    play_episode,
    task_defaults,
    train_once,
)


def report(result: Any) -> str:
    mel = "n/a (no success)" if np.isnan(result.mel) else f"{result.mel:.2f} ± {result.mel_std:.2f}"
    near = "".join(f"   within {r}: {100 * share:.0f}%" for r, share in result.within.items())
    return (
        f"S% = {100 * result.success_rate:.1f}   MEL = {mel}   "
        f"return = {result.mean_return:.2f} ± {result.return_std:.2f}{near}   ({result.n_episodes} episodes)"
    )


# -- commands ----------------------------------------------------------------------------------
SETTINGS = ("task", "algo", "n_agents", "n_envs", "timesteps", "seed", "eval_episodes", "eval_freq", "hyperparams")


def extended_budget(config: dict, timesteps: int) -> int:
    """A resumed run's new total budget: refused where the learning rate is a schedule over the
    old one (SB3 times it by the total, so the rate would jump at the resume)."""
    if timesteps != config["timesteps"] and isinstance(config["algorithm"].get("learning_rate"), str):
        raise ConfigError(
            f"the run's learning rate {config['algorithm']['learning_rate']!r} is a schedule over its "
            f"{config['timesteps']} agent-steps: a new budget would re-time it; train a new run instead"
        )
    return timesteps


def cmd_train(args: argparse.Namespace) -> None:
    if args.resume:
        kept = [key for key in (*SETTINGS, "out") if key != "timesteps"]
        given = [f"--{key.replace('_', '-')}" for key in kept if getattr(args, key) is not None]
        if given:
            raise ConfigError(
                f"--resume takes every setting but --timesteps from the run's hyperparams.yaml; drop {' '.join(given)}"
            )
        out = Path(args.resume)
        config = load_hyperparams(str(out / "hyperparams.yaml"))
        if args.timesteps is not None:
            config["timesteps"] = extended_budget(config, args.timesteps)
        elif has_finished(out):
            raise ConfigError(
                f"the run under {out} has finished its {config['timesteps']} agent-steps; "
                "give --timesteps with a larger total to train it further"
            )
    else:
        config = load_hyperparams(args.hyperparams, args.task, args.algo, args.n_agents)
        for key in SETTINGS[2:-1]:
            value = getattr(args, key)
            if value is not None:
                config[key] = value
        if args.save_replay_buffer:
            config["save_replay_buffer"] = True
        out = Path(args.out or f"runs/{config['task']}{config['n_agents']}-seed{config['seed']}")
        warning = budget_warning(config)
        if warning:
            print(f"sb3-hgat train: note: {warning}", file=sys.stderr)
    progress_bar = not args.no_progress_bar
    _, result, summary = train_once(
        config, out, progress_bar, verbose=args.verbose, resume=bool(args.resume), stop_at=stop_time(args.time_limit)
    )
    print(
        f"{config['algo']} on {config['task']} with {config['n_agents']} agents, {summary['timesteps']} agent-steps "
        f"in {summary['train_seconds'] / 60:.1f} min:"
    )
    print(report(result))
    print(f"artefacts in {out}/")


def stop_time(time_limit: float | None) -> float | None:
    """When a command given ``--time-limit`` minutes stops at a checkpoint (a ``time.time()``)."""
    if time_limit is not None and time_limit <= 0:
        raise ConfigError(f"--time-limit is in minutes and must be positive, got {time_limit}")
    return None if time_limit is None else time.time() + 60 * time_limit


def cmd_evaluate(args: argparse.Namespace) -> None:
    result, config = evaluate_saved(args.model, args.episodes, args.task, args.n_agents, args.seed)
    print(f"{config['task']} with {config['n_agents']} agents:")
    print(report(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result.as_dict(), indent=2))


def cmd_curriculum(args: argparse.Namespace) -> None:
    if args.stages is None:  # the settings' own team, then twice as many
        n = load_hyperparams(args.hyperparams, args.task, args.algo)["n_agents"]
        sizes = [n, 2 * n]
    else:
        try:
            sizes = [int(n) for n in args.stages.split(",")]
        except ValueError as error:
            raise ConfigError(
                f"--stages must be team sizes separated by commas, like 5,10; got {args.stages!r}"
            ) from error
    settings: dict[str, Any] = {"eval_episodes": args.eval_episodes}
    if args.seed is not None:
        settings["seed"] = args.seed
    if args.eval_freq is not None:
        settings["eval_freq"] = args.eval_freq
    later = {} if args.carried_lr is None else {"algorithm": {"learning_rate": args.carried_lr}}
    stages, per_stage = curriculum_stages(sizes, args.task, args.algo, args.hyperparams, later, **settings)
    # the run from scratch gets the last team's settings, not those for carried-over weights
    scratch = curriculum_stages(sizes, args.task, args.algo, args.hyperparams, **settings)[0][-1]
    curriculum(
        stages,
        args.timesteps_per_stage or per_stage,
        Path(args.out),
        args.threshold,
        not args.no_progress_bar,
        args.verbose,
        on_stage=lambda name, result: print(f"{name}: {report(result)}"),
        compare=not args.no_compare,
        resume=args.resume,
        scratch=scratch,
        stop_at=stop_time(args.time_limit),
    )


def render_extra(command: str) -> ConfigError:
    """What a user without the optional [render] packages (imageio, pillow, matplotlib) is told."""
    return ConfigError(f"{command} needs the render extra: pip install 'sb3-hgat[render]'")


def cmd_render(args: argparse.Namespace) -> None:
    try:  # the [render] extra: imported here so that the rest of the command line works without it
        import imageio.v2 as imageio
        from PIL import Image, ImageDraw
    except ModuleNotFoundError:
        raise render_extra("render") from None

    model, config = load_for_task(args.model, args.task, args.n_agents, lambda config: make_envs(config, n_envs=1))
    frames: list[np.ndarray] = []

    def grab(env: Any) -> None:
        # the step number on each frame also keeps GIF writers from merging still frames
        image = Image.fromarray(env.render())
        ImageDraw.Draw(image).text((10, 10), f"{config['task']}  step {env.steps}", fill=(0, 0, 0))
        frames.append(np.asarray(image))

    _, length = play_episode(model, config, args.seed, grab)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.suffix.lower() == ".mp4":
        imageio.mimsave(out, frames, fps=args.fps)
    else:
        imageio.mimsave(out, frames, duration=1 / args.fps, loop=0)
    print(f"{length} frames -> {out}")


def cmd_attention(args: argparse.Namespace) -> None:
    try:  # matplotlib, the [render] extra, which draw_attention imports when it draws
        import matplotlib  # noqa: F401

        from sb3_hgat.attention_plot import draw_attention
    except ModuleNotFoundError:
        raise render_extra("attention") from None

    model, config = load_for_task(args.model, args.task, args.n_agents, lambda config: make_envs(config, n_envs=1))
    env, steps = play_episode(model, config, args.seed, lambda env: env.steps >= args.step)
    draw_attention(model, env, Path(args.out))
    print(f"attention at step {steps} -> {args.out}")


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """argparse's defaults in the help, except for flags and where the default is None (the
    help text states it)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.nargs == 0:
            return action.help
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    fmt = HelpFormatter
    parser = argparse.ArgumentParser(prog="sb3-hgat", description=__doc__.split("\n")[0], formatter_class=fmt)
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="torch threads (default one, for runs side by side; benchmarks/results/train_throughput.md)",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("tune", help="tune with Optuna (sb3-hgat tune --help; the [tune] extra)", add_help=False)
    d = DEFAULTS

    algos = ", ".join(ALGORITHM_DEFAULTS)
    train = sub.add_parser("train", help="train a team on a task (HGATSAC or a baseline)", formatter_class=fmt)
    train.add_argument("--task", help=f"navigation, line, polygon or pursuit (default {d['task']})")
    train.add_argument("--algo", help=f"{algos} (default {d['algo']})")
    sizes = ", ".join(f"{task} {task_defaults(task)['n_agents']}" for task in TASK_DEFAULTS)
    train.add_argument("--n-agents", type=int, help=f"team size (default: the task's, {sizes})")
    train.add_argument("--n-envs", type=int, help=f"games stepped together (default {d['n_envs']})")
    train.add_argument(
        "--timesteps", type=int, help=f"budget in agent-steps (default: the task's, {d['timesteps']} for navigation)"
    )
    train.add_argument("--seed", type=int, help=f"seed (default {d['seed']})")
    train.add_argument("--eval-episodes", type=int, help=f"episodes per evaluation (default {d['eval_episodes']})")
    train.add_argument("--eval-freq", type=int, help=f"agent-steps between evaluations (default {d['eval_freq']})")
    train.add_argument("--hyperparams", help="YAML file of settings (a run's hyperparams.yaml, tune's best.yaml)")
    train.add_argument("--out", help="output folder (default runs/TASKN-seedS)")
    train.add_argument(
        "--save-replay-buffer", action="store_true", help="checkpoints keep the replay buffer (for --resume)"
    )
    train.add_argument(
        "--resume",
        metavar="DIR",
        help="go on with the killed run in DIR to its total budget, or with --timesteps to a new total "
        "(a finished run too, from its final model and replay buffer)",
    )
    train.add_argument(
        "--time-limit",
        type=float,
        metavar="MINUTES",
        help="stop training after MINUTES at a checkpoint, exit code 75, and go on with --resume (a batch job's "
        "allocation: keep a few minutes for the save; with --save-replay-buffer the run goes on unchanged)",
    )
    train.add_argument("--no-progress-bar", action="store_true", help="hide the progress bar")
    train.add_argument("--verbose", action="store_const", const=1, default=0, help="print SB3's training table too")
    train.set_defaults(func=cmd_train)

    evaluate = sub.add_parser("evaluate", help="S%%, MEL and return of a saved model", formatter_class=fmt)
    evaluate.add_argument("model", help="model.zip written by train")
    evaluate.add_argument("--episodes", type=int, default=100, help="evaluation episodes")
    evaluate.add_argument("--seed", type=int, default=EVAL_SEED, help="seed of the evaluation games")
    evaluate.add_argument("--task", help="task (default: the model's)")
    evaluate.add_argument("--n-agents", type=int, help="team size (default: the model's; others transfer)")
    evaluate.add_argument("--json", help="also write the metrics to this JSON file")
    evaluate.set_defaults(func=cmd_evaluate)

    curriculum = sub.add_parser("curriculum", help="train stage by stage over growing teams", formatter_class=fmt)
    curriculum.add_argument("--task", default="line", help="task")
    curriculum.add_argument("--algo", help=f"{algos} (default {d['algo']})")
    curriculum.add_argument(
        "--stages",
        help="team sizes, comma separated (default: the settings' team, then twice it: line 5,10, navigation 3,6; "
        "navigation 3,7 is measured); each stage's batch holds as many whole teams as the settings' batch "
        "at their own team size (line: 256 agent rows at 5 agents, 512 at 10)",
    )
    curriculum.add_argument(
        "--threshold",
        type=float,
        help="success rate that ends a stage early (default: none, each stage spends its budget; "
        "line 5 stopped at 0.85 carried over worse)",
    )
    curriculum.add_argument(
        "--timesteps-per-stage",
        type=int,
        help="budget of each stage (default: the last team's, the task's budget scaled by team size, over the stages)",
    )
    curriculum.add_argument(
        "--carried-lr",
        type=float,
        help="learning rate of every stage after the first, which start from carried-over weights (default: the "
        "settings'; benchmarks/results/README.md has what 1e-4 did on navigation)",
    )
    curriculum.add_argument("--eval-episodes", type=int, default=100, help="episodes per evaluation")
    curriculum.add_argument("--eval-freq", type=int, help=f"agent-steps between evaluations (default {d['eval_freq']})")
    curriculum.add_argument("--seed", type=int, help="seed")
    curriculum.add_argument("--hyperparams", help="YAML file of settings")
    curriculum.add_argument("--out", default="runs/curriculum", help="output folder")
    curriculum.add_argument(
        "--no-compare",
        action="store_true",
        help="skip the from-scratch run on the last team size (it costs as many agent-steps as all the stages)",
    )
    curriculum.add_argument(
        "--resume",
        action="store_true",
        help="go on with the curriculum under --out, given its other arguments again: finished stages (and the "
        "run from scratch) are kept, a killed one goes on from its last checkpoint",
    )
    curriculum.add_argument(
        "--time-limit",
        type=float,
        metavar="MINUTES",
        help="stop after MINUTES at a checkpoint of the run under way, exit code 75, and go on with --resume",
    )
    curriculum.add_argument("--no-progress-bar", action="store_true", help="hide the progress bar")
    curriculum.add_argument(
        "--verbose", action="store_const", const=1, default=0, help="print SB3's training table too"
    )
    curriculum.set_defaults(func=cmd_curriculum)

    for name, help_text, default_out in (
        ("render", "an animated GIF (or .mp4) of one episode", "episode.gif"),
        ("attention", "a PNG of the learned attention in one frame", "attention.png"),
    ):
        command = sub.add_parser(name, help=help_text, formatter_class=fmt)
        command.add_argument("model", help="model.zip written by train")
        command.add_argument("--out", default=default_out, help="output file")
        command.add_argument("--seed", type=int, default=EVAL_SEED, help="seed of the episode")
        command.add_argument("--task", help="task (default: the model's)")
        command.add_argument("--n-agents", type=int, help="team size (default: the model's)")
        if name == "render":
            command.add_argument("--fps", type=int, default=10, help="frames per second")
            command.set_defaults(func=cmd_render)
        else:
            command.add_argument("--step", type=int, default=10, help="episode step to draw")
            command.set_defaults(func=cmd_attention)
    return parser


def tune_main(argv: list[str]) -> int:
    """``sb3-hgat tune ...``: Optuna tuning (:mod:`sb3_hgat.tune`), an optional part of the package."""
    try:
        from sb3_hgat.tune.cli import main as tune
    except ModuleNotFoundError as missing:  # optuna is the [tune] extra
        print(f"sb3-hgat tune: error: {missing}; install the extra: pip install 'sb3-hgat[tune]'", file=sys.stderr)
        return 2
    return tune(argv)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["tune"]:
        return tune_main(argv[1:])
    args = build_parser().parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    try:
        args.func(args)
    except ConfigError as error:
        print(f"sb3-hgat {args.command}: error: {error}", file=sys.stderr)
        return 2
    except TrainingInterrupted as stop:
        again = f"sb3-hgat train --resume {stop.out}" if args.command == "train" else "the same command with --resume"
        since = f"its last checkpoint ({stop.checkpoint_steps} agent-steps)" if stop.checkpoint_steps else "the start"
        print(
            f"sb3-hgat {args.command}: interrupted at {stop.steps} agent-steps; the model so far is "
            f"{stop.out}/model.zip, its evaluations {stop.out}/evaluations.jsonl. To go on from {since}: {again}",
            file=sys.stderr,
        )
        return 130  # the shell's code for Ctrl-C
    except TrainingPaused as pause:
        where, again = ("", f"sb3-hgat train --resume {pause.out}")
        if args.command != "train":  # a curriculum: its stage under way paused
            where, again = f" in {pause.out}", "the same command with --resume"
        print(f"sb3-hgat {args.command}: {pause}{where}; to go on from its checkpoint: {again}", file=sys.stderr)
        return 75  # EX_TEMPFAIL: try again (a batch script can requeue on it)
    return 0
