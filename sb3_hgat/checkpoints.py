"""A run's checkpoints: saving them (with the replay buffer), stopping at one when a time limit
comes, going on from the last one, and choosing the best of the last few on validation games."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.type_aliases import TrainFrequencyUnit

from sb3_hgat import evaluation
from sb3_hgat.models import load_model, model_config
from sb3_hgat.recipes import (
    ConfigError,
)
from sb3_hgat.settings import EVAL_SEED, VALIDATION_SEED, make_eval_envs

START = "start.zip"  # the weights a curriculum's stage starts from, carried over from the stage before


class Checkpoints(CheckpointCallback):
    """SB3's CheckpointCallback, with each file written whole or not at all (to a temporary name,
    then renamed, the model last: a process killed while saving leaves the checkpoint before), and
    only the latest replay buffer kept: each is the whole buffer (hundreds of MB at 1M agent-steps),
    and a resumed run needs only the last one."""

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            self.save()
        return True

    def save(self) -> None:
        """A checkpoint at the step count now (the schedule's, or a run that stops early: :class:`StopAt`)."""
        model = self.model
        if self.save_replay_buffer and isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
            latest = Path(self._checkpoint_path("replay_buffer_", extension="pkl"))
            write_whole(latest, model.save_replay_buffer)
            for old in Path(self.save_path).glob("model_replay_buffer_*_steps.pkl"):
                if old != latest:
                    old.unlink()
        normalizer = model.get_vec_normalize_env()
        if self.save_vecnormalize and normalizer is not None:  # as VecNormalize.save, which takes a path only
            write_whole(Path(self._checkpoint_path("vecnormalize_", extension="pkl")), partial(pickle.dump, normalizer))
        write_whole(Path(self._checkpoint_path(extension="zip")), model.save)


class StopAt(BaseCallback):
    """Stop training at a wall-clock ``deadline`` (``time.time()``), after a checkpoint at that step:
    a run given a machine for a while (a batch job's allocation, a session) stops where it can go
    on from, instead of being killed and losing what came after its last scheduled checkpoint."""

    clock = staticmethod(time.time)

    def __init__(self, deadline: float, checkpoints: Checkpoints) -> None:
        super().__init__()
        self.deadline, self.checkpoints, self.stopped = deadline, checkpoints, False

    def _on_step(self) -> bool:
        if self.clock() < self.deadline:
            return True
        self.checkpoints.save()
        self.stopped = True
        return False


def write_whole(path: Path, save: Callable[[Any], None]) -> None:
    """``save(file)`` into ``path`` through a temporary file, renamed once it is complete."""
    path.parent.mkdir(parents=True, exist_ok=True)
    unfinished = path.with_name(path.name + ".partial")
    with unfinished.open("wb") as file:
        save(file)
    os.replace(unfinished, path)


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
