"""One experiment, from settings to artefacts: what ``sb3-hgat``, ``sb3-hgat tune`` and the
benchmarks all run.

A run's settings are one dictionary, the shape of a ``hyperparams.yaml``: the task and team, the
budget, evaluation, the algorithm (``algo``) and its section of keyword arguments. They resolve
from the recipe files (:mod:`sb3_hgat.recipes`), then a YAML file, then the command line. Every
run writes what it used, so that ``--hyperparams FILE`` reproduces it.
"""

from __future__ import annotations

import copy
import dataclasses
import inspect
import json
import shutil
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFrequencyUnit

from sb3_hgat import recipes
from sb3_hgat.provenance import provenance
from sb3_hgat.recipes import (  # noqa: F401 (the settings' names, for the command line and tuning)
    ALGORITHM_DEFAULTS,
    DEFAULTS,
    TASK_DEFAULTS,
    ConfigError,
    check_keys,
    deep_update,
    read_settings,
)
from sb3_hgat.registry import make_env, make_vec_env, task_spec
from sb3_hgat.team import IncompatibleEnvError

EVAL_SEED = 10_000  # evaluation games are seeded apart from training games
VALIDATION_SEED = 20_000  # games for choosing among checkpoints, apart from both


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training, after the model so far was saved as ``out/model.zip``; the run goes
    on from its last checkpoint (``checkpoint_steps`` agent-steps, 0: none) when resumed."""

    def __init__(self, out: Path, steps: int, checkpoint_steps: int) -> None:
        super().__init__(f"interrupted at {steps} agent-steps")
        self.out, self.steps, self.checkpoint_steps = out, steps, checkpoint_steps


def make_run_folder(out: Path) -> None:
    """Create a run's folder, or say in one line why it cannot be."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"cannot create the run folder {out}: {error.strerror or error}") from None


def algorithm_class(algo: str) -> type:
    """The class ``algo`` names: sb3-hgat's team algorithms, or SB3's SAC and PPO with one policy
    shared by every agent slot of the team VecEnv."""
    from stable_baselines3 import PPO, SAC

    from sb3_hgat import DGN, HGATSAC, MAAC, MADDPG, G2ANet

    classes = {"hgatsac": HGATSAC, "maddpg": MADDPG, "maac": MAAC, "dgn": DGN, "g2anet": G2ANet, "sac": SAC, "ppo": PPO}
    if algo not in classes:
        raise ConfigError(f"algo {algo!r} is unknown; known: {', '.join(classes)}")
    return classes[algo]


def extractor_classes() -> dict[str, type]:
    from sb3_hgat.extractors import FlatExtractor, GraphAttentionExtractor, HGATExtractor

    return {"hgat": HGATExtractor, "gat": GraphAttentionExtractor, "flat": FlatExtractor}


def task_defaults(
    task: str, algo: str = "hgatsac", shared: bool = False, n_agents: int | None = None
) -> dict[str, Any]:
    """The recipe files' settings of ``algo`` on ``task`` (:func:`sb3_hgat.recipes.task_defaults`),
    with the task's own team size from the registry."""
    try:
        own_agents = task_spec(task).default_agents
    except ValueError as error:
        raise ConfigError(str(error)) from error
    algorithm_class(algo)  # a clear error for an unknown one
    return recipes.task_defaults(task, algo, shared, n_agents, own_agents)


def scale_to_team(agent_rows: int, from_agents: int, to_agents: int) -> int:
    """A number of agent rows for a team of ``from_agents`` scaled to ``to_agents`` at the same
    number of teams: a budget at the same number of episodes (Table 3's and the laptop grid's rule),
    a batch at the same number of whole teams (the curriculum's)."""
    return agent_rows * to_agents // from_agents


def budget_warning(config: dict[str, Any]) -> str | None:
    """Why ``config``'s budget may be too small, or None: it is the budget the task's recipe gives its
    own team size, for a larger team. The way out it names first is a curriculum from the recipe's
    team (what that gives: benchmarks/results/curriculum_*.md)."""
    recipe = task_defaults(config["task"], config["algo"], n_agents=config["n_agents"])
    if config["n_agents"] <= recipe["n_agents"] or config["timesteps"] != recipe["timesteps"]:
        return None
    return (
        f"{config['timesteps']} agent-steps is {config['task']}'s recipe for {recipe['n_agents']} agents; "
        f"{config['n_agents']} agents need more: a curriculum from {recipe['n_agents']} "
        f"(sb3-hgat curriculum --task {config['task']} --stages {recipe['n_agents']},{config['n_agents']}; "
        "see benchmarks/results/curriculum_*.md in the source repository), or a larger --timesteps"
    )


def load_hyperparams(
    path: str | None,
    task: str | None = None,
    algo: str | None = None,
    n_agents: int | None = None,
    shared: bool = False,
) -> dict[str, Any]:
    """The defaults of the task, algorithm and team size (``shared``: without HGATSAC's own, as
    ``task_defaults``), updated by a YAML file (a run's hyperparams.yaml or tune's best.yaml).
    Task, algorithm and team size: the arguments' (the command line's), else the file's, else
    DEFAULTS' (the task's team)."""
    data: dict[str, Any] = {}
    if path is not None:
        file = Path(path)
        if not file.is_file():
            raise ConfigError(f"hyper-parameter file {path} does not exist")
        data = read_settings(file)
        check_keys(data, path)
    task = task or data.get("task") or DEFAULTS["task"]
    algo = algo or data.get("algo") or DEFAULTS["algo"]
    config = deep_update(task_defaults(task, algo, shared, n_agents or data.get("n_agents")), data)
    return dict(config, task=task, algo=algo, n_agents=n_agents or config["n_agents"])


def algorithm_kwargs(config: dict[str, Any]) -> dict[str, Any]:
    """The config's ``algorithm`` section as keyword arguments of its algorithm's class."""
    kwargs = copy.deepcopy(config["algorithm"])
    policy_kwargs = kwargs.pop("policy_kwargs", {})
    extractor = policy_kwargs.pop("extractor", None)
    if extractor is not None:
        classes = extractor_classes()
        if extractor not in classes:
            raise ConfigError(f"extractor {extractor!r} is unknown; known: {', '.join(classes)}")
        policy_kwargs["features_extractor_class"] = classes[extractor]
    kwargs["policy_kwargs"] = policy_kwargs
    if isinstance(kwargs.get("learning_rate"), str):
        kwargs["learning_rate"] = learning_rate(kwargs["learning_rate"])
    return kwargs


def learning_rate(spec: str) -> Any:
    """A learning rate given as text: a number (YAML reads ``1e-3`` as a string), or RL Zoo's
    ``lin_<value>``, falling linearly from ``value`` to 0 over the run, so that the last updates
    only fine-tune (the policies otherwise swing until the end)."""
    from stable_baselines3.common.utils import LinearSchedule

    try:
        value = float(spec.removeprefix("lin_"))
    except ValueError:
        value = -1.0
    if value <= 0:
        raise ConfigError(
            f"learning_rate {spec!r}: give a positive number, or lin_<number> (like lin_1e-3) to decay it to 0"
        )
    return LinearSchedule(value, 0.0, 1.0) if spec.startswith("lin_") else value


def make_envs(config: dict[str, Any], n_envs: int | None = None, seed: int = 0):
    try:
        return make_vec_env(
            config["task"],
            config["n_agents"],
            n_envs=n_envs or config["n_envs"],
            seed=seed,
            **config["env_kwargs"],
        )
    except ValueError as error:
        raise ConfigError(str(error)) from error


def make_eval_envs(config: dict[str, Any], n_episodes: int, seed: int = EVAL_SEED):
    """Evaluation games (at most 50 played at once), seeded apart from the training games."""
    return make_envs(config, n_envs=min(n_episodes, 50), seed=seed)


def new_model(config: dict[str, Any], env: Any, tensorboard_log: str | None = None, verbose: int = 1):
    """A new model of the config's algorithm on ``env``, recording its task (``task_config``)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from sb3_hgat.team import TeamAlgorithm

    check_task_settings(config)
    cls = algorithm_class(config["algo"])
    if not issubclass(cls, TeamAlgorithm):
        env = VecMonitor(env)  # SB3's SAC and PPO: one policy for every slot, episodes logged per slot
    kwargs = algorithm_kwargs(config)
    known = inspect.signature(cls.__init__).parameters
    takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in known.values())
    unknown = [] if takes_any else sorted(set(kwargs) - set(known))
    if unknown:
        settings = sorted(name for name in known if name not in ("self", "policy", "env") and not name.startswith("_"))
        raise ConfigError(
            f"bad algorithm setting for {config['algo']}: {', '.join(unknown)} is not an argument of "
            f"{cls.__name__}; known: {', '.join(settings)}"
        )
    model = cls("MlpPolicy", env, seed=config["seed"], tensorboard_log=tensorboard_log, verbose=verbose, **kwargs)
    model.task_config = task_config(config, env.n_agents)
    return model


def check_task_settings(config: dict[str, Any]) -> None:
    """The task's own check of the run's settings (pursuit: the shaping's discount is the learner's)."""
    try:
        task_spec(config["task"]).check(config)
    except ValueError as error:  # the hook's way of saying that the settings do not fit the task
        raise ConfigError(str(error)) from error


def task_config(config: dict[str, Any], n_agents: int) -> dict[str, Any]:
    """What a saved model records of its run: the task, team, env settings and algorithm."""
    return {"task": config["task"], "n_agents": n_agents, "env_kwargs": config["env_kwargs"], "algo": config["algo"]}


def load_model(path: str, env: Any = None, **settings: Any):
    """A model saved by any run (its class read from the file), on ``env`` if given, with
    ``settings`` (its class's keyword arguments, not its network's) in place of the saved ones."""
    from stable_baselines3.common.save_util import load_from_zip_file

    file = Path(path)
    if not file.is_file() and not file.with_suffix(".zip").is_file():
        raise ConfigError(f"model file {path} does not exist")
    data, _, _ = load_from_zip_file(file, device="cpu", load_data=True)
    algo = (data.get("task_config") or {}).get("algo", "hgatsac")
    try:
        return algorithm_class(algo).load(file, env=env, device="cpu", **settings)
    except IncompatibleEnvError as error:
        raise ConfigError(str(error)) from error


def model_config(model: Any, task: str | None, n_agents: int | None) -> dict[str, Any]:
    """The task a saved model was trained on, with the caller's overrides."""
    saved = getattr(model, "task_config", None)
    if saved is None and task is None:
        raise ConfigError("this model does not record its task; pass --task")
    config = copy.deepcopy(DEFAULTS)
    config.update(saved or {})
    if task is not None:
        config["task"] = task
    if n_agents is not None:
        config["n_agents"] = n_agents
    return config


def load_for_task(path: str, task: str | None, n_agents: int | None, make_env: Any) -> tuple[Any, dict[str, Any]]:
    """A saved model on the task it records (or ``task`` / ``n_agents``), loaded with the env that
    ``make_env(config)`` builds for it: returns the model and the config."""
    config = model_config(load_model(path), task, n_agents)
    return load_model(path, env=make_env(config)), config


def evaluate_saved(
    path: str, n_episodes: int, task: str | None = None, n_agents: int | None = None, seed: int = EVAL_SEED
) -> tuple[Any, dict[str, Any]]:
    """A saved model on ``n_episodes`` games seeded from ``seed``, on the task it records (or
    ``task`` / ``n_agents``: another team size transfers): the Evaluation and the config."""
    from sb3_hgat.evaluation import evaluate

    model, config = load_for_task(path, task, n_agents, lambda config: make_eval_envs(config, n_episodes, seed))
    env = model.get_env()
    env.seed(seed)  # loading re-seeded the env with the model's training seed
    return evaluate(model, env, n_episodes), config


class Checkpoints(CheckpointCallback):
    """SB3's CheckpointCallback that keeps only the latest replay buffer: each is the whole buffer
    (hundreds of MB at 1M agent-steps), and a resumed run needs only the last one."""

    def _on_step(self) -> bool:
        keep = super()._on_step()
        if self.save_replay_buffer and self.n_calls % self.save_freq == 0:
            latest = Path(self._checkpoint_path("replay_buffer_", extension="pkl"))
            for old in Path(self.save_path).glob("model_replay_buffer_*_steps.pkl"):
                if old != latest:
                    old.unlink()
        return keep


def has_finished(out: Path) -> bool:
    """Whether the run under ``out`` finished: ``evaluation.json`` is its last write."""
    return (out / "evaluation.json").is_file()


def has_checkpoints(out: Path) -> bool:
    """Whether the run under ``out`` saved a checkpoint (a killed run can go on from it)."""
    return any((out / "checkpoints").glob("model_*_steps.zip"))


def checkpoints_of(out: Path) -> list[tuple[int, Path]]:
    """The run's model checkpoints under ``out/checkpoints``, (step count, file), oldest first."""
    return sorted((int(p.stem.split("_")[1]), p) for p in (out / "checkpoints").glob("model_*_steps.zip"))


def checkpoints(out: Path) -> list[tuple[int, Path]]:
    """:func:`checkpoints_of`, refusing a run without any."""
    found = checkpoints_of(out)
    if not found:
        raise ConfigError(f"no checkpoint under {out}/checkpoints")
    return found


def resume_model(out: Path, env: Any) -> Any:
    """The run under ``out`` as it stopped: model, step count and replay buffer, from its final
    model if it finished (``evaluation.json``), else from its last checkpoint."""
    if has_finished(out) and (out / "model.zip").is_file():
        path, buffer = out / "model.zip", out / "replay_buffer.pkl"
    else:
        steps, path = checkpoints(out)[-1]
        buffer = out / "checkpoints" / f"model_replay_buffer_{steps}_steps.pkl"
    model = load_model(str(path), env=env)
    steps = model.num_timesteps // model.n_envs  # VecEnv steps
    replay = None
    if buffer.is_file():
        model.load_replay_buffer(buffer)
        replay = model.replay_buffer
        if not replay.full:
            # SB3 stores a step's transition after the callbacks, so the buffer saved at a checkpoint
            # lacks that step's: the count goes back to the last stored step, which is taken again
            steps = replay.pos
    elif hasattr(model, "replay_buffer"):
        print(
            f"resuming at {model.num_timesteps} agent-steps with an empty replay buffer "
            "(none was saved: --save-replay-buffer)"
        )
    # back to where the unbroken run began a rollout, so that the updates fall on its steps and the
    # run ends at its count; the steps after it are taken again (a checkpoint comes mid-rollout)
    steps -= steps % rollout_steps(model)
    if replay is not None and not replay.full:
        replay.pos = steps
    model.num_timesteps = steps * model.n_envs
    return model


def rollout_steps(model: Any) -> int:
    """VecEnv steps between the model's updates: PPO's ``n_steps``, an off-policy model's
    ``train_freq`` in steps (1 where it counts episodes, which a step count cannot align to)."""
    if isinstance(model, OnPolicyAlgorithm):
        return model.n_steps
    frequency, unit = model.train_freq
    return frequency if unit == TrainFrequencyUnit.STEP else 1


START = "start.zip"  # the weights a curriculum's stage starts from, carried over from the stage before


def choose_checkpoint(folder: Path, last: int = 5, episodes: int = 50, test_episodes: int = 100) -> dict:
    """The best of the run's ``last`` checkpoints by S% (return breaking ties) on ``episodes``
    validation games (seeds VALIDATION_SEED+), copied to ``best_model.zip``, and its metrics on
    ``test_episodes`` held-out games (EVAL_SEED+). The policies swing between evaluations, so
    the final model alone is a draw; as SB3's ``EvalCallback(best_model_save_path=...)``, but
    chosen on games the reported S% does not come from. A run that started from carried-over
    weights (a curriculum's stage: ``start.zip``) has that start among the candidates, at 0
    agent-steps: training at a larger team can lose what the weights brought. Kept in
    ``selection.json``."""
    cached = folder / "selection.json"
    if cached.is_file():
        return json.loads(cached.read_text())
    from sb3_hgat import evaluation

    found = checkpoints(folder)[-last:]
    config = model_config(load_model(str(found[-1][1])), None, None)
    if (folder / START).is_file():
        found.insert(0, (0, folder / START))

    def play(path: Path, env: Any, seed: int, n_episodes: int) -> Any:
        model = load_model(str(path), env=env)
        env.seed(seed)  # loading re-seeded it with the training seed
        return evaluation.evaluate(model, env, n_episodes)

    validation = make_eval_envs(config, episodes, VALIDATION_SEED)  # one env for every checkpoint
    scores = []
    for steps, path in found:
        result = play(path, validation, VALIDATION_SEED, episodes)
        scores.append((result.success_rate, result.mean_return, steps, path))
    _, _, steps, path = max(scores)
    test = play(path, make_eval_envs(config, test_episodes), EVAL_SEED, test_episodes)
    selection = {
        "checkpoint": path.name,
        "timesteps": steps,
        "validation": [{"timesteps": t, "success_rate": s, "mean_return": r} for s, r, t, _ in scores],
        "validation_seed": VALIDATION_SEED,
        "test_seed": EVAL_SEED,
        **test.as_dict(),
    }
    shutil.copyfile(path, folder / "best_model.zip")
    cached.write_text(json.dumps(selection, indent=2))
    return selection


def train_once(
    config: dict[str, Any],
    out: Path,
    progress_bar: bool,
    model: Any = None,
    threshold: float | None = None,
    verbose: int = 0,
    resume: bool = False,
):
    """Train (a new model, go on with ``model``, or ``resume`` the run under ``out`` from where it
    stopped up to ``config``'s total budget), evaluate, and write every artefact under ``out``.

    The terminal gets the progress bar and one line per evaluation; SB3's table of training
    statistics goes to TensorBoard, and also to the terminal with ``verbose=1``."""
    from sb3_hgat.evaluation import TeamEvalCallback, evaluate

    make_run_folder(out)
    env = make_envs(config, seed=config["seed"])
    log = out / "evaluations.jsonl"
    if resume:
        model = resume_model(out, env)
        if model.num_timesteps > config["timesteps"]:
            raise ConfigError(
                f"the run under {out} is at {model.num_timesteps} agent-steps, past a total budget of "
                f"{config['timesteps']}: give a larger one"
            )
        logged = log.read_text().splitlines() if log.is_file() else []  # none if killed at the first evaluation
        kept = [line for line in logged if json.loads(line)["timesteps"] <= model.num_timesteps]
        log.write_text("".join(line + "\n" for line in kept))
    else:
        log.unlink(missing_ok=True)
    if model is None:
        model = new_model(config, env, tensorboard_log=str(out / "tb"), verbose=verbose)
    model.tensorboard_log = str(out / "tb")
    model.verbose = verbose
    eval_env = make_eval_envs(config, config["eval_episodes"])
    evaluator = TeamEvalCallback(
        eval_env, config["eval_freq"], config["eval_episodes"], threshold, EVAL_SEED, verbose=1, log_path=log
    )
    # an unbroken run's schedule: the next evaluation comes eval_freq after the last one logged
    evaluator.last_time_trigger = evaluator.history[-1][0] if evaluator.history else 0
    checkpoints = Checkpoints(
        max(1, config["eval_freq"] // env.num_envs),
        str(out / "checkpoints"),
        "model",
        save_replay_buffer=config["save_replay_buffer"],
    )
    (out / "hyperparams.yaml").write_text(yaml.safe_dump(config, sort_keys=False))
    start = time.perf_counter()
    budget = config["timesteps"] - model.num_timesteps if resume else config["timesteps"]
    try:
        model.learn(
            budget,
            callback=CallbackList([checkpoints, evaluator]),
            progress_bar=progress_bar,
            reset_num_timesteps=not resume,
        )
    except KeyboardInterrupt:
        model.save(out / "model")  # the weights so far, for evaluate and render; no evaluation.json: unfinished
        last = max((steps for steps, _ in checkpoints_of(out)), default=0)
        raise TrainingInterrupted(out, int(model.num_timesteps), last) from None
    seconds = time.perf_counter() - start
    model.save(out / "model")
    if config["save_replay_buffer"] and hasattr(model, "replay_buffer"):
        model.save_replay_buffer(out / "replay_buffer.pkl")
    eval_env.seed(EVAL_SEED)
    result = evaluate(model, eval_env, config["eval_episodes"])
    summary = {
        **result.as_dict(),
        "task": config["task"],
        "n_agents": config["n_agents"],
        "algo": config["algo"],
        "timesteps": int(model.num_timesteps),
        "train_seconds": round(seconds, 1),
        "eval_seed": EVAL_SEED,
        "history": [{"timesteps": t, **r.as_dict()} for t, r in evaluator.history],
        "settings": config,
        "provenance": provenance(),
    }
    (out / "selection.json").unlink(missing_ok=True)
    if has_checkpoints(out):
        episodes = config["eval_episodes"]
        summary["chosen_checkpoint"] = choose_checkpoint(out, episodes=min(50, episodes), test_episodes=episodes)
    (out / "evaluation.json").write_text(json.dumps(summary, indent=2))
    return model, result, summary


def carry_over(model: Any, env: Any, path: Path, config: dict[str, Any] | None = None) -> Any:
    """The same weights on a team of another size: save, then load with the new env and, given the
    next stage's ``config``, its training settings (a loaded model keeps the saved ones otherwise)."""
    model.save(path)
    settings = (
        {key: value for key, value in algorithm_kwargs(config).items() if key != "policy_kwargs"} if config else {}
    )
    moved = load_model(str(path), env=env, **settings)
    moved.task_config = {**moved.task_config, "n_agents": env.n_agents}
    return moved


def curriculum_stages(
    sizes: list[int],
    task: str | None = None,
    algo: str | None = None,
    hyperparams: str | None = None,
    later: dict[str, Any] | None = None,
    **settings: Any,
) -> tuple[list[dict[str, Any]], int]:
    """The curriculum's default stages over team ``sizes`` and their budget per stage, for
    :func:`curriculum` (``sb3-hgat curriculum`` runs these):

    - every stage on the settings all methods share (an update every VecEnv step), not HGATSAC's
      half updates at the task's own team size: on line 5 -> 10 a first stage trained with half
      the updates carried over worse;
    - each stage's batch holds as many whole teams as the recipe's batch at the recipe's team size
      (line: 256 agent rows at 5 agents, 512 at 10; why: benchmarks/results/curriculum_line10.md);
    - the budget the last team would get from scratch, split over the stages (Table 3's rule:
      line 5, 10 gets 2M a stage).

    The recipe is the task's defaults with ``hyperparams`` (a YAML file) on top. ``settings`` go on
    top of every stage as given, a dict merged into its section: ``seed=1``, ``eval_freq=...``, or
    ``algorithm={"batch_size": 512}`` to hold one batch at every stage; ``later`` on top of every
    stage after the first, which start from carried-over weights: ``{"algorithm": {"learning_rate":
    1e-4}}`` (measured: benchmarks/results/curriculum_navigation3-7-11-15_carried-lr.md).
    """
    if len(sizes) < 2:
        raise ConfigError(f"a curriculum needs at least two team sizes, like 5,10; got {sizes}")
    later = later or {}
    unknown = (set(settings) | set(later)) - set(DEFAULTS)
    if unknown:
        raise ConfigError(f"unknown settings {sorted(unknown)}; known: {', '.join(DEFAULTS)}")
    recipe = load_hyperparams(hyperparams, task, algo, shared=True)
    batch = recipe["algorithm"].get("batch_size")
    stages = []
    for n in sizes:
        config = load_hyperparams(hyperparams, task, algo, n, shared=True)
        if batch is not None:
            config["algorithm"]["batch_size"] = scale_to_team(batch, recipe["n_agents"], n)
        stages.append(deep_update(deep_update(config, settings), later if stages else {}))
    return stages, scale_to_team(recipe["timesteps"], recipe["n_agents"], sizes[-1]) // len(sizes)


def curriculum(
    stages: list[dict[str, Any]],
    timesteps_per_stage: int,
    out: Path,
    threshold: float | None,
    progress_bar: bool,
    verbose: int = 0,
    on_stage: Any = None,
    compare: bool = True,
    resume: bool = False,
    scratch: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Train stage by stage over growing teams (``stages``: each stage's config, its team size
    included), the weights carried over (a stage ends at its budget or at ``threshold`` S%), then,
    with ``compare``, spend the whole budget from scratch on the last stage's config (or ``scratch``:
    the last team's without what only carried-over weights get).
    ``on_stage(name, result)`` hears each result. With ``resume``, finished runs (stages and the
    run from scratch) are kept and a killed one goes on from its last checkpoint. Writes and
    returns curriculum.json."""
    if len(stages) < 2:
        raise ConfigError("a curriculum needs at least two team sizes, like 5,10")
    model, rows = None, []
    for config in stages:
        n = config["n_agents"]
        stage = dict(config, timesteps=timesteps_per_stage)
        folder = out / f"stage-{n}"
        if resume and has_finished(folder):  # finished before the kill
            summary = json.loads((folder / "evaluation.json").read_text())
            model = load_model(str(folder / "model.zip"), env=make_envs(stage, seed=stage["seed"]))
        else:
            killed = resume and has_checkpoints(folder)
            if model is not None and not killed:
                make_run_folder(folder)  # start.zip goes there
                model = carry_over(model, make_envs(stage, seed=stage["seed"]), folder / START, stage)
            model, result, summary = train_once(
                stage, folder, progress_bar, None if killed else model, threshold, verbose, resume=killed
            )
            if on_stage:
                on_stage(f"stage N={n}", result)
        rows.append({"stage": n, **summary})  # with the stage's evaluations (``history``)
    report: dict[str, Any] = {"stages": rows}
    if compare:
        from sb3_hgat.evaluation import Evaluation

        metrics = [field.name for field in dataclasses.fields(Evaluation)]  # the run's final evaluation
        scratch_config = dict(scratch or stages[-1], timesteps=sum(r["timesteps"] for r in rows))
        n = scratch_config["n_agents"]
        folder = out / f"scratch-{n}"
        if resume and has_finished(folder):
            summary = json.loads((folder / "evaluation.json").read_text())
        else:
            killed = resume and has_checkpoints(folder)
            _, result, summary = train_once(scratch_config, folder, progress_bar, verbose=verbose, resume=killed)
            if on_stage:
                on_stage(f"from scratch N={n}, same {scratch_config['timesteps']} agent-steps", result)
        report["scratch"] = {"n_agents": n, **{key: summary[key] for key in metrics}}
    (out / "curriculum.json").write_text(json.dumps(report, indent=2))
    return report


def play_episode(model: Any, config: dict[str, Any], seed: int, on_step=None) -> tuple[Any, int]:
    """One deterministic episode in a single game; ``on_step(env)`` after each step may return
    True to stop there. Returns the game (in its last state) and the number of steps."""
    env = make_env(config["task"], config["n_agents"], render_mode="rgb_array", **config["env_kwargs"])
    controlled = [a for a in env.possible_agents if task_spec(config["task"]).is_controlled()(a)]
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
