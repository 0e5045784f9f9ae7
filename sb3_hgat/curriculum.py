"""Curricula over team sizes: each stage starts from the weights of the one before (carried over
to the new team size), with settings scaled to the team."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from sb3_hgat.checkpoints import START, has_checkpoints, has_finished
from sb3_hgat.evaluation import Evaluation
from sb3_hgat.models import load_model
from sb3_hgat.recipes import (
    DEFAULTS,
    ConfigError,
    deep_update,
)
from sb3_hgat.settings import algorithm_kwargs, load_hyperparams, make_envs, scale_to_team
from sb3_hgat.training import make_run_folder, train_once


def stage_folder(out: Path, n_agents: int) -> Path:
    """Where a curriculum in ``out`` trains its stage of ``n_agents`` agents."""
    return out / f"stage-{n_agents}"


def scratch_folder(out: Path, n_agents: int) -> Path:
    """Where a curriculum in ``out`` trains its comparison from scratch on ``n_agents`` agents."""
    return out / f"scratch-{n_agents}"


def stage_folders(out: Path) -> list[tuple[int, Path]]:
    """The stage folders a curriculum in ``out`` has begun, by team size, smallest first."""
    found = (p for p in out.glob("stage-*") if p.is_dir() and p.name.removeprefix("stage-").isdigit())
    return sorted((int(p.name.removeprefix("stage-")), p) for p in found)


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
    stages: list[dict[str, Any]] = []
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
    stop_at: float | None = None,
) -> dict[str, Any]:
    """Train stage by stage over growing teams (``stages``: each stage's config, its team size
    included), the weights carried over (a stage ends at its budget or at ``threshold`` S%), then,
    with ``compare``, spend the whole budget from scratch on the last stage's config (or ``scratch``:
    the last team's without what only carried-over weights get).
    ``on_stage(name, result)`` hears each result. With ``resume``, finished runs (stages and the
    run from scratch) are kept and a killed one goes on from its last checkpoint. With ``stop_at``
    (a ``time.time()``) the run under way then stops at a checkpoint and raises
    :class:`sb3_hgat.training.TrainingPaused`; resumed, the curriculum goes on from there. Writes
    and returns curriculum.json."""
    if len(stages) < 2:
        raise ConfigError("a curriculum needs at least two team sizes, like 5,10")
    model, rows = None, []
    for config in stages:
        n = config["n_agents"]
        stage = dict(config, timesteps=timesteps_per_stage)
        folder = stage_folder(out, n)
        if resume and has_finished(folder):  # finished before the kill
            summary = json.loads((folder / "evaluation.json").read_text())
            model = load_model(str(folder / "model.zip"), env=make_envs(stage, seed=stage["seed"]))
        else:
            killed = resume and has_checkpoints(folder)
            if model is not None and not killed:
                make_run_folder(folder)  # start.zip goes there
                model = carry_over(model, make_envs(stage, seed=stage["seed"]), folder / START, stage)
            start = None if killed else model
            model, result, summary = train_once(
                stage, folder, progress_bar, start, threshold, verbose, resume=killed, stop_at=stop_at
            )
            if on_stage:
                on_stage(f"stage N={n}", result)
        rows.append({"stage": n, **summary})  # with the stage's evaluations (``history``)
    report: dict[str, Any] = {"stages": rows}
    if compare:
        metrics = [field.name for field in dataclasses.fields(Evaluation)]  # the run's final evaluation
        scratch_config = dict(scratch or stages[-1], timesteps=sum(r["timesteps"] for r in rows))
        n = scratch_config["n_agents"]
        folder = scratch_folder(out, n)
        if resume and has_finished(folder):
            summary = json.loads((folder / "evaluation.json").read_text())
        else:
            killed = resume and has_checkpoints(folder)
            _, result, summary = train_once(
                scratch_config, folder, progress_bar, verbose=verbose, resume=killed, stop_at=stop_at
            )
            if on_stage:
                on_stage(f"from scratch N={n}, same {scratch_config['timesteps']} agent-steps", result)
        report["scratch"] = {"n_agents": n, **{key: summary[key] for key in metrics}}
    (out / "curriculum.json").write_text(json.dumps(report, indent=2))
    return report
