"""The paper's comparison (Li et al., Tables 1-3), every method under one set of settings.

    python -m benchmarks.paper --table 1 [--budget smoke|laptop|paper] [--seeds 0 1 2] [--workers 2]
    python -m benchmarks.paper --table 1 --aggregate-only     # rebuild the table from finished runs
    python -m benchmarks.paper --table 1 --plan               # the runs to go, with expected minutes

Table 1: every method on navigation 3, line 5, polygon 4 and pursuit 4. Table 2: navigation at 3,
7, 11 and 15 agents. Table 3: HGATSAC's line 5 -> 10 curriculum against training 10 from scratch
on the same total budget (two cells per seed). Each cell is ``sb3_hgat.experiment``'s run (the
task's recipe, the method's defaults) with the budget's overrides; two run at a time on two
cores, one torch thread each. Every finished run is a JSON under
``benchmarks/results/paper_runs/<budget>/``, so a killed grid resumes where it stopped, and a run
killed mid-way (a session's end) goes on from its last checkpoint with its replay buffer: a grid
longer than a session takes several sessions. ``--methods``, ``--tasks`` and ``--seeds`` pick
what runs; the table always holds every finished run of its budget. Output: ``paper_table<T>.md`` (S% and MEL,
mean ± std over seeds, the paper's figure beside each, the scripted reference as a row) and
``paper_table<T>.png`` (S% and return against agent-steps, a panel per task).

Every method of a cell gets the same settings: the task's recipe and the shared SAC settings, not
HGATSAC's own per-task ones (``sb3_hgat/hyperparams/hgatsac.yml``: ``sb3-hgat train`` on navigation, line
and polygon updates every second step, the tables' cells every step).

Budgets: ``smoke`` checks the plumbing in minutes (its numbers mean nothing); ``laptop`` is each
task's own budget (``sb3-hgat train``'s, 0.45-2M agent-steps at the paper's team size, 10-60 minutes
a run on a 2-core CPU: a table is several sessions of background compute); ``paper`` is MAAC's
50 000 episodes of 25 steps with batches of 1024 agent rows (for a GPU or a cluster). Both give
every team size the same number of episodes, so agent-steps grow with N (navigation 7 at laptop:
0.45M x 7 / 3 = 1.05M); the gradient steps stay the same too, one per step of the team VecEnv.
"""

from __future__ import annotations

import argparse
import functools
import json
import re
import shutil
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from benchmarks.attempts import (
    attempt_cpus,
    benchmarl_pace,
    cpu_model,
    kept_seconds,
    pace,
    record_attempt,
    written_wall_clock,
)
from sb3_hgat.provenance import has_provenance, provenance

RESULTS = Path(__file__).parent / "results"
METHODS = ("maddpg", "g2anet", "dgn", "maac", "hgatsac", "sac", "ppo")
NAMES = {"maddpg": "MADDPG", "g2anet": "G2ANet", "dgn": "DGN", "maac": "MAAC", "hgatsac": "HGATSAC (MAHGAC)"}
NAMES |= {"sac": "SAC (SB3, shared)", "ppo": "PPO (SB3, shared)"}
# a maintained library's own algorithms on the same cells (benchmarks.benchmarl_baselines runs them)
BENCHMARL_METHODS = ("benchmarl_mappo", "benchmarl_masac", "benchmarl_maddpg", "benchmarl_ippo")
NAMES |= {m: f"{m.removeprefix('benchmarl_').upper()} (BenchMARL)" for m in BENCHMARL_METHODS}


def tuned_name(algo: str) -> str:
    """The row of ``algo`` with its study's best settings (Table 1's "(tuned)" rows)."""
    return f"tuned_{algo}"


# each method with the best settings of its study of equal size (benchmarks.tuning runs both)
TUNED_METHODS = tuple(map(tuned_name, METHODS))
NAMES |= {tuned_name(m): f"{NAMES[m].split(' (')[0]} (tuned)" for m in METHODS}
TABLE_CELLS = {
    1: [("navigation", 3), ("line", 5), ("polygon", 4), ("pursuit", 4)],
    2: [("navigation", 3), ("navigation", 7), ("navigation", 11), ("navigation", 15)],
}
# the paper's S% and MEL (Tables 1 and 2; Table 2 gives no MEL, "-" where a method failed)
PAPER_TABLE1 = {
    "maddpg": [(47.39, 3.86), (55.94, 7.12), (65.99, 5.54), (53.94, 5.84)],
    "g2anet": [(54.98, 5.04), (61.21, 8.22), (70.19, 5.37), (58.42, 6.77)],
    "dgn": [(79.08, 4.10), (79.62, 7.70), (87.71, 5.53), (66.71, 6.30)],
    "maac": [(85.03, 4.39), (90.72, 7.23), (91.88, 5.45), (78.69, 6.87)],
    "hgatsac": [(86.38, 3.72), (91.33, 7.11), (92.87, 5.29), (86.65, 5.78)],
}
PAPER_TABLE2 = {
    "maddpg": [47.39, 13.85, None, None],
    "g2anet": [54.99, 28.08, None, None],
    "dgn": [79.08, 70.20, 52.78, 48.12],
    "maac": [85.03, 83.88, 82.09, 80.12],
    "hgatsac": [86.38, 86.27, 86.44, 86.20],
}
PAPER_TABLE3 = {"scratch": (87.62, 21.82), "stage-5": (91.33, 7.11), "stage-10": (90.51, 18.49)}


def budget_overrides(budget: str, algo: str, n_agents: int, task_budget: int, task_agents: int) -> dict[str, Any]:
    """What a budget changes in a run's settings; ``task_budget`` is the task's own, for its
    ``task_agents`` (the paper's team size), and scales to ``n_agents`` at the same episodes."""
    if budget == "smoke":
        off_policy = {"learning_starts": 100, "batch_size": 64, "buffer_size": 10_000}
        algorithm = {"n_steps": 32, "batch_size": 64} if algo == "ppo" else off_policy
        return {"timesteps": 600, "n_envs": 2, "eval_episodes": 4, "eval_freq": 300, "algorithm": algorithm}
    if budget == "laptop":
        from sb3_hgat.experiment import scale_to_team

        return {"timesteps": scale_to_team(task_budget, task_agents, n_agents)}
    if budget == "paper":
        return {"timesteps": 50_000 * 25 * n_agents, "eval_freq": 250_000, "algorithm": {"batch_size": 1024}}
    raise ValueError(f"budget must be smoke, laptop or paper, got {budget!r}")


def cell_config(algo: str, task: str, n_agents: int, seed: int, budget: str) -> dict[str, Any]:
    from sb3_hgat.experiment import deep_update, task_defaults

    config = task_defaults(task, algo, shared=True)  # the paper's identical settings for every method
    overrides = budget_overrides(budget, algo, n_agents, config["timesteps"], config["n_agents"])
    config.update(n_agents=n_agents, seed=seed)
    return deep_update(config, overrides)


CURRICULUM_FIRST = 5  # Table 3's first stage: line at 5 agents, on half the budget


def curriculum_stage_config(seed: int, budget: str) -> dict[str, Any]:
    """The settings of Table 3's first curriculum stage: the N = 10 cell's, at 5 agents on half its budget."""
    config = cell_config("hgatsac", "line", 10, seed, budget)
    return dict(config, n_agents=CURRICULUM_FIRST, timesteps=config["timesteps"] // 2)


@functools.cache
def reference(task: str, n_agents: int) -> dict[str, float]:
    """The scripted reference on the cell's 100 held-out games, once a process (the tables, plots
    and the glance all show it)."""
    from sb3_hgat.envs.scripted import ceiling

    return ceiling(task, n_agents, episodes=100)


def run_name(algo: str, task: str, n_agents: int, seed: int) -> str:
    return f"{algo}-{task}{n_agents}-seed{seed}"


def final_evaluation(run: dict[str, Any]) -> dict[str, Any]:
    """A finished run's last evaluation (success rate, return, MEL): a curriculum's last stage's."""
    return run["curriculum"]["stages"][-1] if "curriculum" in run else run


def planned_timesteps(out: Path) -> int:
    """The agent-steps a started run's folder (or a curriculum stage's) was set to train for."""
    return int(yaml.safe_load((out / "hyperparams.yaml").read_text())["timesteps"])


def job_name(job: tuple) -> str:
    algo, task, n_agents, seed, _, kind = job
    if kind == "tuned":  # a row of its own: the method with its study's best settings
        return run_name(tuned_name(algo), task, n_agents, seed)
    return run_name(algo, task, n_agents, seed) + ("-curriculum" if kind == "curriculum" else "")


def tuning_folder(task: str, n_agents: int, budget: str, results: Path = RESULTS) -> Path:
    """Where ``benchmarks.tuning`` writes a cell's study reports and each method's ``tuned.yaml``."""
    return results / "tuning" / budget / f"{task}{n_agents}"


def tuned_settings(algo: str, task: str, n_agents: int, budget: str, results: Path = RESULTS) -> dict[str, Any]:
    """What ``algo``'s study on the cell found (``benchmarks.tuning`` writes its ``tuned.yaml``):
    the best trial's values of the method's search space, laid over the cell's settings."""
    path = tuning_folder(task, n_agents, budget, results) / algo / "tuned.yaml"
    if not path.is_file():
        raise FileNotFoundError(
            f"{path} is missing: {algo}'s study on {task} {n_agents} has not finished (python -m benchmarks.tuning)"
        )
    return yaml.safe_load(path.read_text())


def method_and_cell(name: str) -> tuple[str, str]:
    """A run's method and cell from its name: ``maac-navigation3-seed0`` -> ("maac", "navigation3")."""
    method, cell = re.sub(r"-seed\d+", "", name).split("-", 1)
    return method, cell


def cell_minutes(done: dict[str, dict], cpu: str) -> dict[tuple[str, str], float]:
    """Mean minutes of each (method, cell) over its finished seeds: those of today's code (a JSON that
    records its commit and settings) where any are, and of those the ones on ``cpu`` where any ran on
    it. Older code's runs count only in a cell without one of today's: Table 1's † runs took from a
    third (DGN, since rebuilt) to 8x (PPO on polygon 4) their re-runs' minutes; CPUs differ by up to 2.2x."""
    cells: dict[tuple[str, str], list[dict]] = {}
    for name, run in done.items():
        cells.setdefault(method_and_cell(name), []).append(run)

    def closest(runs: list[dict]) -> list[dict]:
        runs = [run for run in runs if has_provenance(run)] or runs
        return [run for run in runs if run.get("cpus") == [cpu]] or runs

    return {key: float(np.mean([run["minutes"] for run in closest(runs)])) for key, runs in cells.items()}


def expected_minutes(job: tuple, minutes: dict[tuple[str, str], float]) -> tuple[float | None, bool]:
    """How long ``job`` should take, and whether that is scaled rather than measured: the mean of
    its finished siblings (same method and cell, other seeds); failing those, another method's
    minutes on this cell times the ratio of the two methods' minutes on a cell both finished
    (averaged over such pairs); None where neither exists."""
    method, cell = method_and_cell(job_name(job))
    if (method, cell) in minutes:
        return minutes[method, cell], False
    scaled = [
        minutes[other, cell] * minutes[method, shared] / minutes[other, shared]
        for other, shared in minutes
        if other != method and shared != cell and (other, cell) in minutes and (method, shared) in minutes
    ]
    return (float(np.mean(scaled)), True) if scaled else (None, False)


def runs_to_go(jobs: list[tuple], done: dict[str, dict]) -> list[tuple]:
    """The jobs without a finished run of today's code: a run whose JSON records no commit and
    settings (``has_provenance``) is run again, its JSON kept in its cell until the new one replaces it."""
    return [job for job in jobs if job_name(job) not in done or not has_provenance(done[job_name(job)])]


FROM_LAPTOP = (
    "from the method's laptop run by the ratio of the budgets' minutes of the methods that ran both,"
    " else by its agent-steps (a guess: a larger batch makes one method's update dearer than another's)"
)


PACED = ("train", "tuned")  # the kinds of cell that train one SB3 run, whose attempts keep a pace here
PAUSABLE = (*PACED, "benchmarl", "curriculum")  # the kinds of cell that can stop on time at a checkpoint


def run_folder(job: tuple, runs: Path) -> Path:
    """Where ``job``'s run keeps its checkpoints under ``runs`` (BenchMARL's runner keeps its own)."""
    return runs / ("benchmarl" if job[5] == "benchmarl" else "paper") / job[4] / job_name(job)


def minutes_to_go(job: tuple, runs: Path) -> tuple[float, int, int] | None:
    """A started run's minutes to go at the pace it kept (:func:`benchmarks.attempts.pace`, for
    BenchMARL's :func:`benchmarks.attempts.benchmarl_pace`), with its agent-steps done and in all;
    None for a run not started (or of a kind that keeps no pace here: a curriculum)."""
    algo, task, n_agents, seed, budget, kind = job
    if kind == "benchmarl":
        if (frames_kept := benchmarl_pace(run_folder(job, runs))) is None:
            return None
        # the cell's budget as benchmarl_baselines.run reads it (a BenchMARL method has no settings of ours)
        (frames, seconds), total = frames_kept, cell_config("sac", task, n_agents, seed, budget)["timesteps"]
        steps = frames * n_agents
    else:
        out = run_folder(job, runs)
        if kind not in PACED or (kept := pace(out)) is None:
            return None
        (steps, seconds), total = kept, planned_timesteps(out)
    return seconds / steps * max(0, total - steps) / 60, steps, total


def estimate(
    job: tuple, minutes: dict[tuple[str, str], float], laptop: dict[tuple[str, str], float], runs: Path | None = None
) -> tuple[float | None, str]:
    """``job``'s expected minutes and how they were found: a started run's (its folder under ``runs``)
    at its own pace, "" (:func:`minutes_to_go`); else from ``minutes`` (its budget's finished
    runs) and ``laptop`` (the laptop budget's): "" its siblings' (:func:`expected_minutes`); "~"
    scaled from another method's on its cell; "≈" a guess for a method that has not run at the
    budget yet: its laptop run times the ratio of the budgets' minutes that other methods took on
    the cell, or, where none ran both, the agent-steps' ratio. A guess, because a budget's larger
    batch makes one method's update dearer than another's (``results.md``'s paper-budget minutes)."""
    if runs is not None and (to_go := minutes_to_go(job, runs)) is not None:
        return to_go[0], ""
    m, scaled = expected_minutes(job, minutes)
    if m is not None:
        return m, "~" if scaled else ""
    method, cell = method_and_cell(job_name(job))
    ratios = [minutes[key] / laptop[key] for key in minutes if key[1] == cell and key in laptop]
    if (method, cell) in laptop and ratios:
        return laptop[method, cell] * float(np.mean(ratios)), "≈"
    if (m := expected_minutes(job, laptop)[0]) is None:
        return None, ""
    algo, task, n_agents, seed, budget, _ = job
    m *= cell_config(algo, task, n_agents, seed, budget)["timesteps"]
    return m / cell_config(algo, task, n_agents, seed, "laptop")["timesteps"], "≈"


def plan(
    todo: list[tuple],
    done: dict[str, dict],
    workers: int,
    laptop: dict[str, dict] | None = None,
    runs: Path | None = None,
    guess: tuple[Callable[[tuple], float | None], str] | None = None,
) -> str:
    """The runs still to go, each with its expected minutes, so that a session can pick what fits.
    ``laptop``: the laptop budget's runs, for a cell of another budget with no sibling to go by;
    ``runs``: where started runs (killed or paused) keep the pace they went at; ``guess``: minutes
    for a run that nothing else estimates (marked ≈), and how they were guessed."""
    cpu = cpu_model()
    minutes, laptop_minutes = cell_minutes(done, cpu), cell_minutes(laptop or {}, cpu)
    lines, known, guessed = [], [], False
    for job in todo:
        started = None if runs is None else minutes_to_go(job, runs)
        m, mark = estimate(job, minutes, laptop_minutes) if started is None else (started[0], "")
        if m is None and guess is not None and (m := guess[0](job)) is not None:
            mark, guessed = "≈", True
        lines.append(
            f"{job_name(job)}: "
            + ("? min" if m is None else f"{mark}{m:.0f} min")
            + ("" if started is None else f" to go, at its own pace ({started[1]} of {started[2]} agent-steps done)")
        )
        known += [] if m is None else [m]
    lines.append(
        f"{len(todo)} runs; the {len(known)} with an estimate about {sum(known):.0f} min of one core"
        f" ({sum(known) / max(1, workers):.0f} min on {max(1, workers)} workers), from finished siblings'"
        f" minutes (on {cpu} where they ran on it), ~ where scaled from another method's on the same cell"
        + (f", ≈ {FROM_LAPTOP}" if laptop_minutes else "")
        + (f", ≈ {guess[1]}" if guess is not None and guessed else "")
    )
    return "\n".join(lines)


def run_cell(
    job: tuple[str, str, int, int, str, str],
    results: Path = RESULTS,
    runs: Path = Path("runs"),
    stop_at: float | None = None,
) -> str:
    """One grid cell, in its own process with one torch thread: train, evaluate, write its JSON.

    A cell killed mid-way (a session's end) goes on from its last checkpoint, replay buffer
    included, when the grid is started again. With ``stop_at`` (a ``time.time()``) a cell still
    training then stops at a checkpoint (a curriculum's in the stage under way) and raises
    :class:`sb3_hgat.training.TrainingPaused`."""
    import torch

    from sb3_hgat.curriculum import stage_folders
    from sb3_hgat.experiment import curriculum, deep_update, has_checkpoints, train_once

    algo, task, n_agents, seed, budget, kind = job
    torch.set_num_threads(1)
    name = job_name(job)
    if kind == "benchmarl":  # a maintained library's algorithm on the cell: its own runner writes the JSON
        from benchmarks.benchmarl_baselines import run

        run(algo.removeprefix("benchmarl_"), task, n_agents, seed, budget, results, runs, stop_at=stop_at)
        return name
    out = run_folder(job, runs)
    record_attempt(out)
    config = cell_config(algo, task, n_agents, seed, budget)
    if kind == "tuned":
        config = deep_update(config, tuned_settings(algo, task, n_agents, budget, results))
    config["save_replay_buffer"] = True  # what a resumed cell needs to go on unchanged
    adopted_minutes, cpus = 0.0, attempt_cpus(out)
    if kind == "curriculum":  # Table 3: 5 then 10 agents, half the budget each
        stages = [dict(config, n_agents=n) for n in (CURRICULUM_FIRST, n_agents)]
        per_stage = config["timesteps"] // 2
        report = curriculum(stages, per_stage, out, None, False, compare=False, resume=True, stop_at=stop_at)
        result: dict[str, Any] = {"curriculum": report}
        marks = [stage / "adopted.json" for _, stage in stage_folders(out)]
        adopted = [json.loads(mark.read_text()) for mark in marks if mark.is_file()]
        if adopted:
            result["adopted_stages"] = adopted
            adopted_minutes = sum(a["minutes"] for a in adopted)
            cpus = list(dict.fromkeys(cpus + [cpu for a in adopted for cpu in a.get("cpus", [])]))
    else:
        _, _, result = train_once(config, out, progress_bar=False, resume=has_checkpoints(out), stop_at=stop_at)
    minutes = kept_seconds(out) / 60 + adopted_minutes
    result.update(algo=algo, task=task, n_agents=n_agents, seed=seed, budget=budget, minutes=minutes, cpus=cpus)
    if kind == "tuned":
        result["tuned"] = True
    result.update(settings=as_written(config), provenance=provenance())
    path = results / "paper_runs" / budget / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
    drop_replay_buffers(out)
    return name


def drop_replay_buffers(folder: Path) -> None:
    """Remove a finished run's replay buffers (its own and its checkpoints'): only going on with the
    run needs them, and at 0.3-1 GB a run a grid's finished runs filled a disk (57 GB of them here)."""
    for buffer in folder.rglob("*replay_buffer*.pkl"):
        buffer.unlink()


# settings of how a run is kept, not of what it learns: SB3's replay buffer saved with it, BenchMARL's
# checkpoints (how often, how many kept, the one a piece restored from)
RUN_KEEPING = (
    "save_replay_buffer",
    "checkpoint_interval",
    "keep_checkpoints_num",
    "checkpoint_at_end",
    "restore_file",
    "restore_map_location",
)


def learned_part(settings: dict[str, Any]) -> dict[str, Any]:
    return {key: value for key, value in settings.items() if key not in RUN_KEEPING}


def run_settings(folder: Path) -> dict[str, Any]:
    """What a run learned with (its ``hyperparams.yaml`` less how it was kept); runs from before
    the algo setting existed were HGATSAC's."""
    return learned_part({"algo": "hgatsac", **yaml.safe_load((folder / "hyperparams.yaml").read_text())})


def as_written(config: dict[str, Any]) -> dict[str, Any]:
    """What ``config`` learns with, as a run's ``hyperparams.yaml`` would hold it (through YAML)."""
    return learned_part(yaml.safe_load(yaml.safe_dump(config)))


def laptop_cell_settings(task: str, n_agents: int, seed: int) -> dict[str, Any]:
    """HGATSAC's laptop cell settings, as its run would have written them."""
    return as_written(cell_config("hgatsac", task, n_agents, seed, "laptop"))


def adopt_main_jobs(results: Path, runs: Path = Path("runs")) -> list[str]:
    """File the runs of ``benchmarks.main_job`` as the laptop grid's HGATSAC cells where they are
    the same runs: their settings (``hyperparams.yaml``) are the cell's; the cell keeps them.

    A cell is a record of the run it was adopted from, so it is removed only when it is stale: its
    settings are no longer the cell's (the recipe or the budget changed). Its run folder holding
    another run now (another budget, or the same being run again) leaves it as it is; a finished
    run with the cell's settings replaces it. Cells adopted before the settings were kept are
    judged by their run folder's settings where that holds a finished run."""
    for cell_file in sorted((results / "paper_runs" / "laptop").glob("hgatsac-*.json")):
        cell = json.loads(cell_file.read_text())
        source = cell.get("adopted_from")
        if source is None:
            continue
        settings = cell.get("settings")
        if settings is None and (Path(source) / "wall_clock.json").is_file():
            settings = run_settings(Path(source))
        if settings is not None and settings != laptop_cell_settings(cell["task"], cell["n_agents"], cell["seed"]):
            cell_file.unlink()
    adopted = []
    for finished in sorted(runs.glob("main_job_*/seed*/wall_clock.json")):
        folder = finished.parent
        result = json.loads((folder / "evaluation.json").read_text())
        if not has_provenance(result):  # its code is not known: a cell must be today's
            print(f"not adopted: {folder} records no commit and settings (run it again)")
            continue
        seed = int(folder.name.removeprefix("seed"))
        settings = run_settings(folder)
        if settings != laptop_cell_settings(result["task"], result["n_agents"], seed):
            continue
        minutes, cpus = written_wall_clock(folder)
        result.update(algo="hgatsac", seed=seed, budget="laptop", minutes=minutes, cpus=cpus)
        result.update(adopted_from=str(folder), settings=settings)
        name = run_name("hgatsac", result["task"], result["n_agents"], seed)
        path = results / "paper_runs" / "laptop" / f"{name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
        adopted.append(name)
    return adopted


def adopt_curriculum_stages(runs: Path = Path("runs")) -> list[str]:
    """Give Table 3's laptop curricula their first stage from ``benchmarks.main_job``'s line 5 runs
    where those are the same run (the same settings and seed: the line recipe is that stage), so
    the grid spends its minutes on stage 10. The run's final model, settings, evaluation and
    wall-clock are copied in, with ``adopted.json`` saying from where; a stage the grid has begun
    or finished itself is left alone."""
    from sb3_hgat.curriculum import stage_folder
    from sb3_hgat.experiment import has_checkpoints, has_finished

    adopted = []
    for finished in sorted(runs.glob("main_job_*/seed*/wall_clock.json")):
        folder = finished.parent
        seed = int(folder.name.removeprefix("seed"))
        if run_settings(folder) != as_written(curriculum_stage_config(seed, "laptop")):
            continue
        name = job_name(("hgatsac", "line", 10, seed, "laptop", "curriculum"))
        stage = stage_folder(runs / "paper" / "laptop" / name, CURRICULUM_FIRST)
        if has_finished(stage) or has_checkpoints(stage):
            continue
        stage.mkdir(parents=True, exist_ok=True)
        minutes, cpus = written_wall_clock(folder)
        (stage / "adopted.json").write_text(json.dumps({"adopted_from": str(folder), "minutes": minutes, "cpus": cpus}))
        for file in ("model.zip", "hyperparams.yaml", "wall_clock.json", "evaluation.json"):  # finished last
            shutil.copy2(folder / file, stage / file)
        adopted.append(f"{name}/{stage.name}")
    return adopted


def selected_cells(table: int, tasks: list[str] | None) -> list[tuple[str, int]]:
    """Table 1 or 2's cells (task, N) named by ``tasks``: a task (every team size of it) or a
    task with its team size, as in the runs' names (``navigation7``); None: every cell."""
    cells = TABLE_CELLS[table]
    if tasks is None:
        return cells
    names = list(dict.fromkeys([task for task, _ in cells] + [f"{task}{n}" for task, n in cells]))
    unknown = [name for name in tasks if name not in names]
    if unknown:
        raise ValueError(
            f"table {table} has no cell {', '.join(map(repr, unknown))}: name a task or a task with its team size, "
            f"one of {', '.join(names)}"
        )
    return [(task, n) for task, n in cells if task in tasks or f"{task}{n}" in tasks]


def grid(table: int, methods: list[str], seeds: list[int], budget: str, tasks: list[str] | None) -> list[tuple]:
    """The table's runs as jobs ``(algo, task, n_agents, seed, budget, kind)``; a method of
    BENCHMARL_METHODS is run by BenchMARL (kind "benchmarl", the ``[bench]`` extra)."""
    if table == 3:  # the curriculum and the from-scratch run on its total budget, two separate cells
        return [("hgatsac", "line", 10, seed, budget, kind) for seed in seeds for kind in ("curriculum", "train")]
    cells = selected_cells(table, tasks)
    kind = {algo: "benchmarl" if algo in BENCHMARL_METHODS else "train" for algo in methods}
    return [(algo, task, n, seed, budget, kind[algo]) for task, n in cells for algo in methods for seed in seeds]


def finished_runs(budget: str, results: Path = RESULTS) -> dict[str, dict]:
    folder = results / "paper_runs" / budget
    return {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json")} if folder.is_dir() else {}


def add_methods_argument(parser: argparse.ArgumentParser) -> None:
    """``--methods``, as the grid's commands take it: this project's, then BenchMARL's."""
    parser.add_argument(
        "--methods",
        nargs="+",
        default=list(METHODS),
        choices=METHODS + BENCHMARL_METHODS,
        help="the grid's methods; benchmarl_* are BenchMARL's own, run by it (the [bench] extra)",
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--table", type=int, choices=[1, 2, 3], required=True)
    parser.add_argument("--budget", default="laptop", choices=["smoke", "laptop", "paper"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    add_methods_argument(parser)
    parser.add_argument(
        "--tasks",
        nargs="+",
        help="run only these columns: a task (navigation: every team size) or one cell (navigation7); default: all",
    )
    parser.add_argument("--workers", type=int, default=2, help="runs at a time, one torch thread each")
    parser.add_argument("--plan", action="store_true", help="only list the runs to go, with their expected minutes")
    parser.add_argument("--aggregate-only", action="store_true", help="only rebuild the table from finished runs")
    parser.add_argument("--results", type=Path, default=RESULTS, help="where the run JSONs and tables go")
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="where the runs' folders go")
    parser.add_argument(
        "--adopt-main-jobs",
        action="store_true",
        help="file benchmarks.main_job's runs as HGATSAC's laptop cells (and Table 3's first stages) first",
    )
    args = parser.parse_args(argv)
    if args.tasks is not None:
        if args.table == 3:
            parser.error("table 3 has one cell (line 5 -> 10 against 10 from scratch): --tasks is for tables 1 and 2")
        try:
            selected_cells(args.table, args.tasks)
        except ValueError as error:
            parser.error(str(error))
    if args.adopt_main_jobs:
        adopted = adopt_main_jobs(args.results, args.runs) + adopt_curriculum_stages(args.runs)
        print(f"adopted {', '.join(adopted) or 'nothing'}")
    if not args.aggregate_only:
        done = finished_runs(args.budget, args.results)
        jobs = grid(args.table, args.methods, args.seeds, args.budget, args.tasks)
        todo = runs_to_go(jobs, done)
        legacy_runs = sum(job_name(job) in done for job in todo)
        print(
            f"table {args.table}, {args.budget} budget: {len(todo)} of {len(jobs)} runs to go"
            + (f" ({legacy_runs} of them again: their JSONs record no commit and settings)" if legacy_runs else ""),
            flush=True,
        )
        if args.plan:
            laptop = finished_runs("laptop", args.results) if args.budget != "laptop" else None
            print(plan(todo, done, args.workers, laptop, args.runs))
            return
        with ProcessPoolExecutor(max(1, args.workers)) as pool:
            futures = [pool.submit(run_cell, job, args.results, args.runs) for job in todo]
            for future in futures:
                print(f"finished {future.result()}", flush=True)
    from benchmarks.paper_tables import write_tables  # (it reads this module's cells and settings)

    print(write_tables(args.table, args.budget, args.seeds, args.results))


if __name__ == "__main__":
    main()
