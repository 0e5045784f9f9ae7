"""One training run, from settings to artefacts: the model, its evaluations, its settings and
where it comes from, all under one folder; a killed or interrupted run goes on from there."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.callbacks import CallbackList

from sb3_hgat.checkpoints import Checkpoints, StopAt, checkpoints_of, choose_checkpoint, has_checkpoints, resume_model
from sb3_hgat.evaluation import TeamEvalCallback, evaluate
from sb3_hgat.models import new_model
from sb3_hgat.provenance import provenance
from sb3_hgat.recipes import (
    ConfigError,
)
from sb3_hgat.settings import EVAL_SEED, make_envs, make_eval_envs


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C during training, after the model so far was saved as ``out/model.zip``; the run goes
    on from its last checkpoint (``checkpoint_steps`` agent-steps, 0: none) when resumed."""

    def __init__(self, out: Path, steps: int, checkpoint_steps: int) -> None:
        super().__init__(f"interrupted at {steps} agent-steps")
        self.out, self.steps, self.checkpoint_steps = out, steps, checkpoint_steps


class TrainingPaused(Exception):
    """Training stopped at its time limit (``stop_at``) after a checkpoint at ``steps`` agent-steps,
    where the run goes on from when resumed."""

    def __init__(self, out: Path, steps: int) -> None:
        super().__init__(f"paused at {steps} agent-steps (the time limit)")
        self.out, self.steps = out, steps


def make_run_folder(out: Path) -> None:
    """Create a run's folder, or say in one line why it cannot be."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"cannot create the run folder {out}: {error.strerror or error}") from None


def train_once(
    config: dict[str, Any],
    out: Path,
    progress_bar: bool,
    model: Any = None,
    threshold: float | None = None,
    verbose: int = 0,
    resume: bool = False,
    stop_at: float | None = None,
):
    """Train (a new model, go on with ``model``, or ``resume`` the run under ``out`` from where it
    stopped up to ``config``'s total budget), evaluate, and write every artefact under ``out``.
    With ``stop_at`` (a ``time.time()``), a run still training then saves a checkpoint and raises
    :class:`TrainingPaused`; resumed, it goes on from there.

    The terminal gets the progress bar and one line per evaluation; SB3's table of training
    statistics goes to TensorBoard, and also to the terminal with ``verbose=1``."""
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
    stopper = None if stop_at is None else StopAt(stop_at, checkpoints)
    start = time.perf_counter()
    budget = config["timesteps"] - model.num_timesteps if resume else config["timesteps"]
    try:
        model.learn(
            budget,
            callback=CallbackList([checkpoints, evaluator] + ([stopper] if stopper else [])),
            progress_bar=progress_bar,
            reset_num_timesteps=not resume,
        )
    except KeyboardInterrupt:
        model.save(out / "model")  # the weights so far, for evaluate and render; no evaluation.json: unfinished
        last = max((steps for steps, _ in checkpoints_of(out)), default=0)
        raise TrainingInterrupted(out, int(model.num_timesteps), last) from None
    if stopper is not None and stopper.stopped and model.num_timesteps < config["timesteps"]:
        raise TrainingPaused(out, int(model.num_timesteps))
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
