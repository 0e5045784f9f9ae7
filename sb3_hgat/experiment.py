"""One experiment, from settings to artefacts: what ``sb3-hgat``, ``sb3-hgat tune`` and the
benchmarks run, gathered from the modules that hold each job: :mod:`sb3_hgat.recipes` (the recipe
files), :mod:`sb3_hgat.settings` (a run's settings), :mod:`sb3_hgat.models` (new, saved and loaded
models), :mod:`sb3_hgat.checkpoints` (checkpoints, resuming, choosing one),
:mod:`sb3_hgat.training` (one run) and :mod:`sb3_hgat.curriculum` (curricula over team sizes).
"""

from sb3_hgat.checkpoints import (
    START,
    Checkpoints,
    StopAt,
    checkpoints,
    checkpoints_of,
    choose_checkpoint,
    has_checkpoints,
    has_finished,
    resume_model,
    rollout_steps,
)
from sb3_hgat.curriculum import carry_over, curriculum, curriculum_stages
from sb3_hgat.models import evaluate_saved, load_for_task, load_model, model_config, new_model, play_episode
from sb3_hgat.recipes import ALGORITHM_DEFAULTS, DEFAULTS, TASK_DEFAULTS, ConfigError, deep_update
from sb3_hgat.settings import (
    EVAL_SEED,
    VALIDATION_SEED,
    algorithm_class,
    algorithm_kwargs,
    budget_warning,
    check_task_settings,
    extractor_classes,
    learning_rate,
    load_hyperparams,
    make_envs,
    make_eval_envs,
    scale_to_team,
    task_config,
    task_defaults,
)
from sb3_hgat.training import TrainingInterrupted, TrainingPaused, make_run_folder, train_once

__all__ = [
    "ALGORITHM_DEFAULTS",
    "Checkpoints",
    "ConfigError",
    "DEFAULTS",
    "EVAL_SEED",
    "START",
    "StopAt",
    "TASK_DEFAULTS",
    "TrainingInterrupted",
    "TrainingPaused",
    "VALIDATION_SEED",
    "algorithm_class",
    "algorithm_kwargs",
    "budget_warning",
    "carry_over",
    "check_task_settings",
    "checkpoints",
    "checkpoints_of",
    "choose_checkpoint",
    "curriculum",
    "curriculum_stages",
    "deep_update",
    "evaluate_saved",
    "extractor_classes",
    "has_checkpoints",
    "has_finished",
    "learning_rate",
    "load_for_task",
    "load_hyperparams",
    "load_model",
    "make_envs",
    "make_eval_envs",
    "make_run_folder",
    "model_config",
    "new_model",
    "play_episode",
    "resume_model",
    "rollout_steps",
    "scale_to_team",
    "task_config",
    "task_defaults",
    "train_once",
]
