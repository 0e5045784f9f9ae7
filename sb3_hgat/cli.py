"""The ``sb3-hgat`` command line: train, evaluate, curriculum, render, attention.

It is the one place that wires the library to the tasks in ``envs``. Every run writes what it
used (``hyperparams.yaml``) so that ``--hyperparams FILE`` reproduces it.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

# The main job's defaults: navigation with 3 agents, sized to finish within 15 minutes on a
# 2-core CPU. They depart from the paper's (128-dim, batch 1024) for speed on CPU: 64-dim HGAT and
# heads, batches of 256 agent rows; the structure (3 hops, central attention critic) is the paper's.
DEFAULTS: dict[str, Any] = {
    "task": "navigation",
    "n_agents": 3,
    "n_envs": 8,
    "timesteps": 450_000,
    "seed": 0,
    "eval_episodes": 100,
    "eval_freq": 50_000,
    "env_kwargs": {},
    "algorithm": {
        "learning_rate": 1e-3,
        "buffer_size": 1_000_000,
        "learning_starts": 1_000,
        "batch_size": 256,
        "tau": 0.005,
        "gamma": 0.95,
        "train_freq": 1,
        "gradient_steps": 1,
        "ent_coef": "auto",
        "policy_kwargs": {
            "net_arch": [64, 64],
            "critic": "central",
            "extractor": "hgat",
            "features_extractor_kwargs": {"embed_dim": 64, "n_heads": 2, "hops": 3},
        },
    },
}
# Each task's recipe on top of DEFAULTS, the one place `sb3-hgat train --task T` takes it from: a
# budget that fits 90 minutes on a 2-core CPU and the action that learned better on that task
# (benchmarks/results/tasks.md and ablations.md have the measurements). The team size is the
# paper's, from envs.tasks.
TASK_DEFAULTS: dict[str, dict[str, Any]] = {
    "navigation": {},
    "line": {"timesteps": 2_000_000, "env_kwargs": {"action": "force"}},
    "polygon": {"timesteps": 1_200_000, "env_kwargs": {"action": "force"}},
    "pursuit": {"timesteps": 1_500_000},
}
EVAL_SEED = 10_000  # evaluation games are seeded apart from training games


class CLIError(Exception):
    """A user error: printed as one line, exit status 2."""


def extractor_classes() -> dict[str, type]:
    from sb3_hgat.extractors import FlatExtractor, GraphAttentionExtractor, HGATExtractor

    return {"hgat": HGATExtractor, "gat": GraphAttentionExtractor, "flat": FlatExtractor}


def deep_update(base: dict, update: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in update.items():
        out[key] = deep_update(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def task_defaults(task: str) -> dict[str, Any]:
    """DEFAULTS with ``task``'s team size and its recipe from TASK_DEFAULTS."""
    from envs.tasks import get_task

    try:
        n_agents = get_task(task).default_agents
    except ValueError as error:
        raise CLIError(str(error)) from error
    return deep_update(DEFAULTS, {"task": task, "n_agents": n_agents, **TASK_DEFAULTS[task]})


def load_hyperparams(path: str | None, task: str | None = None) -> dict[str, Any]:
    """The task's defaults updated by a YAML file (a run's hyperparams.yaml or tune's best.yaml).

    The task is ``task`` if given (the command line's), else the file's, else DEFAULTS'."""
    data: dict[str, Any] = {}
    if path is not None:
        file = Path(path)
        if not file.is_file():
            raise CLIError(f"hyper-parameter file {path} does not exist")
        data = yaml.safe_load(file.read_text()) or {}
        if not isinstance(data, dict):
            raise CLIError(f"{path} must hold a mapping of settings, got {type(data).__name__}")
        unknown = set(data) - set(DEFAULTS)
        if unknown:
            raise CLIError(f"{path} has unknown settings {sorted(unknown)}; known: {', '.join(DEFAULTS)}")
    task = task or data.get("task") or DEFAULTS["task"]
    return deep_update(task_defaults(task), {**data, "task": task})


def algorithm_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The YAML's ``algorithm`` section as HGATSAC keyword arguments."""
    kwargs = copy.deepcopy(config["algorithm"])
    policy_kwargs = kwargs.pop("policy_kwargs", {})
    extractor = policy_kwargs.pop("extractor", "hgat")
    classes = extractor_classes()
    if extractor not in classes:
        raise CLIError(f"extractor {extractor!r} is unknown; known: {', '.join(classes)}")
    policy_kwargs["features_extractor_class"] = classes[extractor]
    kwargs["policy_kwargs"] = policy_kwargs
    return kwargs


def make_envs(config: dict[str, Any], n_envs: int | None = None, seed: int = 0):
    from envs import make_vec_env

    try:
        return make_vec_env(
            config["task"],
            config["n_agents"],
            n_envs=n_envs or config["n_envs"],
            seed=seed,
            **config["env_kwargs"],
        )
    except ValueError as error:
        raise CLIError(str(error)) from error


def make_eval_envs(config: dict[str, Any], n_episodes: int, seed: int = EVAL_SEED):
    """Evaluation games (at most 50 played at once), seeded apart from the training games."""
    return make_envs(config, n_envs=min(n_episodes, 50), seed=seed)


def new_model(config: dict[str, Any], env: Any, tensorboard_log: str | None = None, verbose: int = 1):
    from sb3_hgat import HGATSAC

    try:
        model = HGATSAC(
            "MlpPolicy",
            env,
            seed=config["seed"],
            tensorboard_log=tensorboard_log,
            verbose=verbose,
            **algorithm_kwargs(config),
        )
    except TypeError as error:
        raise CLIError(f"bad algorithm setting: {error}") from error
    model.task_config = {"task": config["task"], "n_agents": env.n_agents, "env_kwargs": config["env_kwargs"]}
    return model


def load_model(path: str, env: Any = None):
    from sb3_hgat import HGATSAC

    file = Path(path)
    if not file.is_file() and not file.with_suffix(".zip").is_file():
        raise CLIError(f"model file {path} does not exist")
    try:
        return HGATSAC.load(file, env=env, device="cpu")
    except ValueError as error:
        raise CLIError(str(error)) from error


def load_for_task(path: str, task: str | None, n_agents: int | None, make_env: Any) -> tuple[Any, dict[str, Any]]:
    """A saved model on the task it records (or ``task`` / ``n_agents`` given on the command line),
    loaded with the env that ``make_env(config)`` builds for it: returns the model and the config."""
    config = model_config(load_model(path), task, n_agents)
    return load_model(path, env=make_env(config)), config


def model_config(model: Any, task: str | None, n_agents: int | None) -> dict[str, Any]:
    """The task a saved model was trained on, with the command line's overrides."""
    saved = getattr(model, "task_config", None)
    if saved is None and task is None:
        raise CLIError("this model does not record its task; pass --task")
    config = copy.deepcopy(DEFAULTS)
    config.update(saved or {})
    if task is not None:
        config["task"] = task
    if n_agents is not None:
        config["n_agents"] = n_agents
    return config


def report(result: Any) -> str:
    mel = "n/a (no success)" if np.isnan(result.mel) else f"{result.mel:.2f} ± {result.mel_std:.2f}"
    return (
        f"S% = {100 * result.success_rate:.1f}   MEL = {mel}   "
        f"return = {result.mean_return:.2f} ± {result.return_std:.2f}   ({result.n_episodes} episodes)"
    )


# -- commands ----------------------------------------------------------------------------------
def train_once(
    config: dict[str, Any],
    out: Path,
    progress_bar: bool,
    model: Any = None,
    threshold: float | None = None,
    verbose: int = 0,
):
    """Train (a new model, or go on with ``model``), evaluate, and write every artefact under ``out``.

    The terminal gets the progress bar and one line per evaluation; SB3's table of training
    statistics goes to TensorBoard, and also to the terminal with ``verbose=1``."""
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from sb3_hgat.evaluation import TeamEvalCallback, evaluate

    out.mkdir(parents=True, exist_ok=True)
    env = make_envs(config, seed=config["seed"])
    if model is None:
        model = new_model(config, env, tensorboard_log=str(out / "tb"), verbose=verbose)
    model.tensorboard_log = str(out / "tb")
    model.verbose = verbose
    eval_env = make_eval_envs(config, config["eval_episodes"])
    evaluator = TeamEvalCallback(
        eval_env, config["eval_freq"], config["eval_episodes"], threshold, eval_seed=EVAL_SEED, verbose=1
    )
    checkpoints = CheckpointCallback(max(1, config["eval_freq"] // env.num_envs), str(out / "checkpoints"), "model")
    (out / "hyperparams.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    start = time.perf_counter()
    model.learn(config["timesteps"], callback=CallbackList([checkpoints, evaluator]), progress_bar=progress_bar)
    seconds = time.perf_counter() - start
    model.save(out / "model")
    eval_env.seed(EVAL_SEED)
    result = evaluate(model, eval_env, config["eval_episodes"])
    summary = {
        **result.as_dict(),
        "task": config["task"],
        "n_agents": config["n_agents"],
        "timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "eval_seed": EVAL_SEED,
        "history": [{"timesteps": t, **r.as_dict()} for t, r in evaluator.history],
    }
    (out / "evaluation.json").write_text(json.dumps(summary, indent=2))
    return model, result, summary


def cmd_train(args: argparse.Namespace) -> None:
    config = load_hyperparams(args.hyperparams, args.task)
    for key in ("n_agents", "n_envs", "timesteps", "seed", "eval_episodes", "eval_freq"):
        value = getattr(args, key)
        if value is not None:
            config[key] = value
    out = Path(args.out or f"runs/{config['task']}{config['n_agents']}-seed{config['seed']}")
    _, result, summary = train_once(config, out, progress_bar=not args.no_progress_bar, verbose=args.verbose)
    print(
        f"{config['task']} with {config['n_agents']} agents, {summary['timesteps']} agent-steps "
        f"in {summary['train_seconds'] / 60:.1f} min:"
    )
    print(report(result))
    print(f"artefacts in {out}/")


def cmd_evaluate(args: argparse.Namespace) -> None:
    from sb3_hgat.evaluation import evaluate

    model, config = load_for_task(
        args.model, args.task, args.n_agents, lambda config: make_eval_envs(config, args.episodes, args.seed)
    )
    env = model.get_env()
    env.seed(args.seed)  # loading re-seeded the env with the model's training seed
    result = evaluate(model, env, args.episodes)
    print(f"{config['task']} with {env.n_agents} agents:")
    print(report(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result.as_dict(), indent=2))


def carry_over(model: Any, env: Any, path: Path) -> Any:
    """The same weights on a team of another size: save, then load with the new env."""
    model.save(path)
    moved = load_model(str(path), env=env)
    moved.task_config = {**moved.task_config, "n_agents": env.n_agents}
    return moved


def cmd_curriculum(args: argparse.Namespace) -> None:
    config = load_hyperparams(args.hyperparams, args.task)
    if args.seed is not None:
        config["seed"] = args.seed
    if args.eval_freq is not None:
        config["eval_freq"] = args.eval_freq
    config["eval_episodes"] = args.eval_episodes
    try:
        stages = [int(n) for n in args.stages.split(",")]
    except ValueError as error:
        raise CLIError(f"--stages must be team sizes separated by commas, like 5,10; got {args.stages!r}") from error
    if len(stages) < 2:
        raise CLIError("--stages needs at least two team sizes, like 5,10")
    out = Path(args.out)
    model, rows = None, []
    for n in stages:
        stage = dict(config, n_agents=n, timesteps=args.timesteps_per_stage)
        stage_out = out / f"stage-{n}"
        if model is not None:
            model = carry_over(model, make_envs(stage, seed=stage["seed"]), out / "carry.zip")
        model, result, summary = train_once(
            stage, stage_out, not args.no_progress_bar, model, args.threshold, args.verbose
        )
        rows.append({"stage": n, **result.as_dict(), "timesteps": summary["timesteps"]})
        print(f"stage N={n}: {report(result)}")
    # the comparison: the whole curriculum's budget spent from scratch on the last team size
    scratch_config = dict(config, n_agents=stages[-1], timesteps=sum(r["timesteps"] for r in rows))
    _, scratch, _ = train_once(
        scratch_config, out / f"scratch-{stages[-1]}", not args.no_progress_bar, verbose=args.verbose
    )
    print(f"from scratch N={stages[-1]}, same {scratch_config['timesteps']} agent-steps: {report(scratch)}")
    (out / "curriculum.json").write_text(
        json.dumps({"stages": rows, "scratch": {"n_agents": stages[-1], **scratch.as_dict()}}, indent=2)
    )


def play_episode(model: Any, config: dict[str, Any], seed: int, on_step=None) -> tuple[Any, int]:
    """One deterministic episode in a single game; ``on_step(env)`` after each step may return
    True to stop there. Returns the game (in its last state) and the number of steps."""
    from envs import make_env
    from envs.tasks import get_task

    env = make_env(config["task"], config["n_agents"], render_mode="rgb_array", **config["env_kwargs"])
    controlled = [a for a in env.possible_agents if (get_task(config["task"]).controlled or (lambda _: True))(a)]
    observations, _ = env.reset(seed=seed)
    steps = 0
    while env.agents:
        actions, _ = model.predict(np.stack([observations[a] for a in controlled]), deterministic=True)
        action_dict = dict(zip(controlled, actions))
        others = {a: observations[a] for a in env.possible_agents if a not in action_dict}
        if others:
            action_dict.update(env.default_opponent(env, others))
        observations, *_ = env.step(action_dict)
        steps += 1
        if on_step is not None and on_step(env):
            break
    return env, steps


def cmd_render(args: argparse.Namespace) -> None:
    import imageio.v2 as imageio
    from PIL import Image, ImageDraw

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
    from sb3_hgat.attention_plot import draw_attention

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
        "--threads", type=int, default=1, help="torch threads (the networks are small: one is fastest on CPU)"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    d = DEFAULTS

    train = sub.add_parser("train", help="train HGATSAC on a task", formatter_class=fmt)
    train.add_argument("--task", help=f"navigation, line, polygon or pursuit (default {d['task']})")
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
    curriculum.add_argument("--stages", default="5,10", help="team sizes, comma separated")
    curriculum.add_argument("--threshold", type=float, default=0.85, help="success rate that ends a stage")
    curriculum.add_argument("--timesteps-per-stage", type=int, default=300_000, help="budget of each stage")
    curriculum.add_argument("--eval-episodes", type=int, default=100, help="episodes per evaluation")
    curriculum.add_argument("--eval-freq", type=int, help=f"agent-steps between evaluations (default {d['eval_freq']})")
    curriculum.add_argument("--seed", type=int, help="seed")
    curriculum.add_argument("--hyperparams", help="YAML file of settings")
    curriculum.add_argument("--out", default="runs/curriculum", help="output folder")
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    import torch

    torch.set_num_threads(args.threads)
    try:
        args.func(args)
    except CLIError as error:
        print(f"sb3-hgat {args.command}: error: {error}", file=sys.stderr)
        return 2
    return 0
