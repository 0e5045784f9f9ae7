"""Equal tuning effort: an Optuna study of the same size for every method on a Table 1 cell, then
each method's best settings re-run on the table's seeds as the table's "tuned" rows.

    python -m benchmarks.tuning --methods maac dgn g2anet maddpg sac hgatsac [--workers 2]
    python -m benchmarks.tuning --plan            # the trials and tuned runs to go, and their minutes
    python -m benchmarks.tuning --report-only     # the studies' reports from their trials so far
    python -m benchmarks.tuning --time-limit 150  # a session's or batch job's minutes: nothing is cut short

Every study searches its method's space (``sb3_hgat.tune.search_space.SPACES``) over the cell's
shared settings (``benchmarks.paper.cell_config``: the task's recipe, what every row of the table
gets) with the same size: ``STUDY_SIZES[budget]`` trials of as many agent-steps each, the same
evaluations reported to the same pruner (median) and a TPE sampler of the same seed. Trials
train on seeds 100+ and score on the validation games (seeds 20000+), apart from the table's
training seeds and the held-out games it evaluates on.

The studies (``<cell>-<method>``) live in one Optuna storage: a journal file by default
(``benchmarks/results/tuning/<budget>/studies.log``, any number of processes on one host), or
``--storage postgresql://...`` for workers on many machines. Any number of workers can run the
same command: each study's trials stop at its size exactly, and a study killed mid-way (a
session's end) goes on where it stopped, losing only the trials that were running. A finished
study writes its report (``sb3-hgat tune report``'s table and plots) and ``tuned.yaml``, the best
trial's settings, into ``benchmarks/results/tuning/<budget>/<cell>/<method>/``; ``benchmarks.paper``'s
tuned cells lay them over the cell's settings (``tuned_<method>-<task><N>-seed<s>.json``, resumable
as every cell; ``python -m benchmarks.grid submit --tuned`` queues them for the grid's workers).

With ``--time-limit M`` a study starts a trial only where its finished trials' mean minutes (a
quarter spare) fit in what is left of M (its first trial, with no such mean, always starts), and a
tuned run starts where a piece of it fits and pauses at a checkpoint near M, to go on in the next
call, as ``benchmarks.grid work --time-limit M --in-pieces`` does.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import optuna
import yaml
from optuna.storages import BaseStorage
from optuna.trial import FixedTrial, TrialState

from benchmarks.grid import SLACK, piece_fits, stop_time
from benchmarks.paper import (
    METHODS,
    RESULTS,
    cell_config,
    finished_runs,
    job_name,
    plan,
    run_cell,
    runs_to_go,
    tuning_folder,
)
from sb3_hgat.provenance import provenance
from sb3_hgat.training import TrainingPaused
from sb3_hgat.tune.cli import open_study
from sb3_hgat.tune.objective import Objective
from sb3_hgat.tune.report import write_report
from sb3_hgat.tune.search_space import SPACES
from sb3_hgat.tune.storage import open_storage
from sb3_hgat.tune.worker import FINISHED, pruners, run_worker, samplers

# one size for every method's study: trials, agent-steps a trial, evaluations (to the pruner) and
# their episodes; "smoke" checks the plumbing in seconds
STUDY_SIZES = {
    "smoke": {"trials": 2, "timesteps": 600, "n_evaluations": 1, "eval_episodes": 2},
    "laptop": {"trials": 10, "timesteps": 150_000, "n_evaluations": 4, "eval_episodes": 50},
}
PRUNER, SAMPLER, SAMPLER_SEED = "median", "tpe", 0
TRIAL_SEED = 100  # trial k trains on seed 100 + k, apart from the table's seeds (0, 1, 2)
CELLS = [("navigation", 3)]  # the cells studied (pursuit 4 too where the compute allows)


def trial_minutes(trials: list[optuna.trial.FrozenTrial]) -> list[float]:
    """Each finished trial's wall-clock minutes (what the reports and ``--plan`` go by)."""
    return [t.duration.total_seconds() / 60 for t in trials if t.duration is not None]


def mean_trial_minutes(study: optuna.Study) -> float | None:
    """The mean minutes of the study's finished trials, pruned ones included (so the pruner's
    savings count as they fell); None before any finished. Another method's are no guide: one
    method's trial took 10 times another's on the same cell."""
    minutes = trial_minutes(study.get_trials(deepcopy=False, states=FINISHED))
    return sum(minutes) / len(minutes) if minutes else None


class Studies:
    """The equal-size studies of one budget, a study per method and cell, in one storage (``spec``:
    a journal file, an SQLite file or a database URL; default the budget's journal file)."""

    def __init__(self, budget: str, results: Path = RESULTS, spec: str | None = None) -> None:
        if budget not in STUDY_SIZES:
            raise ValueError(f"no study size for budget {budget!r}: one of {', '.join(STUDY_SIZES)}")
        self.budget, self.results = budget, results
        self.size: dict[str, Any] = dict(STUDY_SIZES[budget], pruner=PRUNER, sampler=SAMPLER, sampler_seed=SAMPLER_SEED)
        self.journal = spec is None
        self.spec = str(results / "tuning" / budget / "studies.log") if spec is None else spec
        self._storage: BaseStorage | None = None

    @property
    def storage(self) -> BaseStorage:
        if self._storage is None:
            self._storage = open_storage(self.spec)
        return self._storage

    def folder(self, task: str, n_agents: int) -> Path:
        """Where a cell's reports and ``tuned.yaml`` go (``benchmarks.paper.tuned_settings`` reads them)."""
        return tuning_folder(task, n_agents, self.budget, self.results)

    def exists(self, algo: str, task: str, n_agents: int) -> bool:
        if self.journal and not Path(self.spec).is_file():
            return False  # no journal yet: open nothing, create nothing
        return f"{task}{n_agents}-{algo}" in {s.study_name for s in optuna.get_all_study_summaries(self.storage)}

    def open(self, algo: str, task: str, n_agents: int) -> optuna.Study:
        """``algo``'s study on the cell, created with this budget's size; one of another size is refused."""
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            name, sampler, pruner = f"{task}{n_agents}-{algo}", samplers(SAMPLER_SEED)[SAMPLER], pruners()[PRUNER]
            # sb3-hgat tune's; an existing study is loaded (creating it again appends to a journal)
            create = not self.exists(algo, task, n_agents)
            study = open_study(self.storage, name, create=create, sampler=sampler, pruner=pruner)
        if "size" not in study.user_attrs:  # a new study
            study.set_user_attr("base_config", base_config(algo, task, n_agents, self.budget))
            study.set_user_attr("algo", algo)
            study.set_user_attr("size", self.size)
            study.set_user_attr("provenance", provenance())  # the code it began on; each trial names its own
        elif study.user_attrs["size"] != self.size:
            raise ValueError(
                f"study {study.study_name!r} in {self.spec} was run with {study.user_attrs['size']}, not today's"
                f" {self.size}: every method's study must have the same size (give it another storage to start over)"
            )
        return study

    def trials_to_go(self, algo: str, task: str, n_agents: int) -> int:
        """The trials the study still needs (all of them where it has not begun)."""
        if not self.exists(algo, task, n_agents):
            return self.size["trials"]
        finished = self.open(algo, task, n_agents).get_trials(deepcopy=False, states=FINISHED)
        return max(0, self.size["trials"] - len(finished))

    def minutes_a_trial(self, algo: str, task: str, n_agents: int) -> float | None:
        """The study's :func:`mean_trial_minutes`; None where it has not begun."""
        return mean_trial_minutes(self.open(algo, task, n_agents)) if self.exists(algo, task, n_agents) else None

    def tuned_run_minutes(self, job: tuple) -> float | None:
        """A guess at a tuned run's minutes before any has finished: its study's best trial's,
        scaled by the agent-steps (the tuned settings' batch and updates a step can make a run
        several times dearer than the untuned one); None without a finished best trial."""
        algo, task, n_agents, seed, budget, _ = job
        if not self.exists(algo, task, n_agents):
            return None
        study = self.open(algo, task, n_agents)
        if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)) or study.best_trial.duration is None:
            return None
        steps = cell_config(algo, task, n_agents, seed, budget)["timesteps"] / self.size["timesteps"]
        return study.best_trial.duration.total_seconds() / 60 * steps

    def report(self, algo: str, task: str, n_agents: int) -> Path | None:
        """Write the study's report and, once it has its size, ``tuned.yaml``: the best trial's values
        of the method's search space (what the tuned cells lay over the cell's settings)."""
        if not self.exists(algo, task, n_agents):
            return None
        study = self.open(algo, task, n_agents)
        if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            return None
        out = self.folder(task, n_agents) / algo
        write_report(study, out)
        finished = study.get_trials(deepcopy=False, states=FINISHED)
        minutes = trial_minutes(finished)
        commits = Counter(t.user_attrs.get("commit") or "not recorded" for t in finished)
        record = {
            "algo": algo,
            "task": task,
            "n_agents": n_agents,
            "budget": self.budget,
            "size": study.user_attrs["size"],
            "finished_trials": len(finished),
            "minutes": sum(minutes),
            "best_trial": study.best_trial.number,
            "best_score": study.best_value,
            "best_params": study.best_params,
            # the study's, not this report's: a report may be rewritten on later code
            "provenance": study.user_attrs.get("provenance"),
            "trial_commits": dict(commits),
        }
        (out / "study.json").write_text(json.dumps(record, indent=2))
        if len(finished) >= self.size["trials"]:
            overrides = SPACES[algo](FixedTrial(study.best_params))
            (out / "tuned.yaml").write_text(yaml.safe_dump(overrides, sort_keys=False))
        return out


def base_config(algo: str, task: str, n_agents: int, budget: str) -> dict:
    """The cell's shared settings with the study's budget a trial: what every trial starts from."""
    size = STUDY_SIZES[budget]
    config = cell_config(algo, task, n_agents, TRIAL_SEED, "smoke" if budget == "smoke" else "laptop")
    return dict(config, timesteps=size["timesteps"], eval_episodes=size["eval_episodes"])


def tune(
    algo: str,
    task: str,
    n_agents: int,
    budget: str,
    results: Path = RESULTS,
    spec: str | None = None,
    deadline: float | None = None,
) -> str:
    """Run ``algo``'s study to its size (in its own process: one torch thread), then write its
    report; with a ``deadline`` (a ``time.time()``), start no trial that its finished trials say
    would end after it. Returns where the study stands, with why it is left unfinished."""
    import torch

    torch.set_num_threads(1)
    studies = Studies(budget, results, spec)
    study = studies.open(algo, task, n_agents)
    objective = Objective(study.user_attrs["base_config"], algo, studies.size["n_evaluations"])
    commit = provenance()["commit"]  # this worker's code: a study resumed in a later session may span commits

    def recorded(trial: optuna.Trial) -> float:
        trial.set_user_attr("commit", commit)
        return objective(trial)

    refused = []

    def fits() -> bool:
        each = mean_trial_minutes(study)
        ok = deadline is None or each is None or time.time() + 60 * SLACK * each <= deadline
        if not ok:
            refused.append(each)
        return ok

    trials = studies.size["trials"]
    run_worker(study, recorded, trials, trials, storage=studies.storage, log=lambda _: None, may_start=fits)
    studies.report(algo, task, n_agents)
    k = studies.trials_to_go(algo, task, n_agents)
    if not k:
        return "done"
    if study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        why = "another worker's trials are still running"
    elif refused:
        why = "the time limit"
    else:
        why = "trials failed: run this again to retry them"
    return f"{k} trial{'s' * (k != 1)} to go ({why})"


def tuned_jobs(methods: list[str], seeds: list[int], budget: str, results: Path = RESULTS) -> list[tuple]:
    """The tuned cells whose study has its ``tuned.yaml``."""
    return [
        (algo, task, n, seed, budget, "tuned")
        for task, n in CELLS
        for algo in methods
        if (tuning_folder(task, n, budget, results) / algo / "tuned.yaml").is_file()
        for seed in seeds
    ]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--budget", default="laptop", choices=list(STUDY_SIZES))
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="the tuned cells' seeds")
    parser.add_argument("--workers", type=int, default=2, help="studies (then runs) at a time, one torch thread each")
    parser.add_argument("--storage", help="the studies' storage (default: the budget's journal file under --results)")
    parser.add_argument(
        "--plan", action="store_true", help="only list the trials and tuned runs to go, with their expected minutes"
    )
    parser.add_argument("--report-only", action="store_true", help="only write the studies' reports")
    parser.add_argument(
        "--time-limit",
        type=float,
        help="minutes this call may run: start only the trials that fit, pause a tuned run at a checkpoint near it",
    )
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    args = parser.parse_args(argv)
    if args.time_limit is not None and args.time_limit <= 0:
        parser.error(f"--time-limit is in minutes and must be positive, got {args.time_limit}")
    deadline = None if args.time_limit is None else time.time() + 60 * args.time_limit
    studies = Studies(args.budget, args.results, args.storage)
    cells = [(algo, task, n) for task, n in CELLS for algo in args.methods]
    if args.report_only:
        for algo, task, n in cells:
            out = studies.report(algo, task, n)
            print(f"{algo} on {task} {n}: " + (f"report in {out}" if out else "no completed trial yet"))
        return
    to_go = {cell: studies.trials_to_go(*cell) for cell in cells}
    print("trials to go: " + ", ".join(f"{algo} on {task}{n} {k}" for (algo, task, n), k in to_go.items()))
    if args.plan:
        for (algo, task, n), k in to_go.items():
            if k:
                each = studies.minutes_a_trial(algo, task, n)
                guess = "no estimate before a trial finishes" if each is None else f"about {k * each:.0f} min"
                print(
                    f"  {algo} on {task}{n}: {k} trials, {guess}" + ("" if each is None else f" ({each:.1f} a trial)")
                )
        jobs = tuned_jobs(args.methods, args.seeds, args.budget, args.results)
        done = finished_runs(args.budget, args.results)
        todo = runs_to_go(jobs, done)
        print(f"tuned runs to go (of finished studies): {', '.join(map(job_name, todo)) or 'none'}")
        if todo:
            guess = (studies.tuned_run_minutes, "from the study's best trial, scaled by the agent-steps")
            print(plan(todo, done, args.workers, runs=args.runs, guess=guess))
        return
    with ProcessPoolExecutor(max(1, args.workers)) as pool:
        work = [cell for cell, k in to_go.items() if k]
        studied = [(cell, pool.submit(tune, *cell, args.budget, args.results, args.storage, deadline)) for cell in work]
        for cell, future in studied:
            print(f"study of {cell[0]}: {future.result()}", flush=True)
        for cell in cells:  # a study finished by another worker has its report too
            studies.report(*cell)
        jobs = tuned_jobs(args.methods, args.seeds, args.budget, args.results)
        todo = runs_to_go(jobs, finished_runs(args.budget, args.results))
        futures = {job_name(job): pool.submit(tuned_piece, job, args.results, args.runs, deadline) for job in todo}
        for name, future in futures.items():
            print(f"{name}: {future.result()}", flush=True)


def tuned_piece(job: tuple, results: Path, runs: Path, deadline: float | None) -> str:
    """Run a tuned cell to its end, or with a ``deadline`` (a ``time.time()``) as far as it gets:
    not started where no piece fits (``benchmarks.grid.piece_fits``), paused at a checkpoint near it."""
    if deadline is not None and not piece_fits(deadline):
        return "not started (the time limit)"
    try:
        run_cell(job, results, runs, stop_time(deadline))
    except TrainingPaused as paused:
        return f"paused at {paused.steps} agent-steps (the time limit); run this again to go on"
    return "finished"


if __name__ == "__main__":
    main()
