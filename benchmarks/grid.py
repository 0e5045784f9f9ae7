"""The paper's grid on a distributed engine: Optuna's storages, a grid as a study, each run a trial.

    python -m benchmarks.grid submit --table 1 --storage runs/grid.log [--budget laptop] [--methods ..] [--seeds ..]
    python -m benchmarks.grid work --storage runs/grid.log          # as many workers as you like, anywhere
    python -m benchmarks.grid collect --storage runs/grid.log       # the results where --aggregate-only reads them
    python -m benchmarks.grid work --storage runs/grid.log --time-limit 170 --in-pieces  # a long run, a piece a job
    python -m benchmarks.grid work --storage runs/grid.log --exit-when-idle  # leave when nothing waits
    python -m benchmarks.grid status --storage runs/grid.log        # waiting, running (whose, how far), done, failed
    python -m benchmarks.grid submit --tuned --storage runs/grid.log  # the tuned cells of finished studies
    python -m benchmarks.grid withdraw --storage runs/grid.log paper/maac-navigation3-seed0  # out of the queue

``submit`` puts every run of the grid that is neither finished nor queued into the study as a waiting
trial. Each ``work`` process takes waiting trials one at a time (the storage hands each to one worker
only) and runs it as ``benchmarks.paper`` does (:func:`benchmarks.paper.run_cell`: train, evaluate,
write its JSON), storing the result in the trial. A worker that dies leaves its trial running; the
next worker to look fails it (by process id on the same host, by heartbeat on PostgreSQL) and
queues the run again, and the run goes on from its last checkpoint where the run folders are
shared (one host, or a shared file system; elsewhere it starts over). ``collect`` writes every
finished trial's result as the run JSON that ``benchmarks.paper --aggregate-only`` reads.
``work --time-limit M`` (a batch job's allocation, or a session's time) starts only runs that its
finished siblings say will end within M minutes, taking a later run in the queue that fits over
an earlier one that does not, and stops when no waiting run fits. A run still going near the end
of M stops at a checkpoint and waits in the queue again (paused), where the next worker goes on
with it if its run folder outlives the machine (one host, a shared file system); with
``--in-pieces`` the worker also starts runs too long for M, to be done in such pieces.

Storage: a journal file (``*.log``) for processes on one host, ``postgresql://...`` across machines
(the ``[postgres]`` extra).

Why Optuna's storages and not Ray (``python -m benchmarks.engines``, ``benchmarks/results/engines.md``):
on the same smoke grid both finish every run once, a killed worker's run going on from its
checkpoint, at the same wall-clock when Ray's workers run at nice 0. But Ray runs its workers at
niceness 15, so beside any other work on the host its runs get the CPU last; it adds its own
processes (their memory is in the table) and a head node that must stay up for the whole grid
(when it fails the cluster fails, and a driver's death loses its tasks). Optuna's storage is
already a dependency, and its queue outlives every process: workers join and leave at any time,
on any machine that reaches the storage.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import json
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import optuna
from optuna.exceptions import UpdateFinishedTrialError
from optuna.storages import BaseStorage
from optuna.trial import TrialState

from benchmarks.paper import (
    PAUSABLE,
    RESULTS,
    add_methods_argument,
    cell_minutes,
    estimate,
    final_evaluation,
    finished_runs,
    grid,
    job_name,
    minutes_to_go,
    planned_timesteps,
    run_cell,
    run_folder,
    runs_to_go,
)
from sb3_hgat.checkpoints import checkpoints_of
from sb3_hgat.curriculum import stage_folders
from sb3_hgat.provenance import cpu_model
from sb3_hgat.training import TrainingPaused
from sb3_hgat.tune.storage import heartbeat, is_dead, open_storage, trial_id, worker_name

QUEUED = (TrialState.WAITING, TrialState.RUNNING, TrialState.COMPLETE)
WITHDRAWN = "withdrawn"  # the fail reason of a run taken out of the queue by `withdraw`


def open_grid(storage: BaseStorage, name: str) -> optuna.Study:
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna.create_study(storage=storage, study_name=name, load_if_exists=True, direction="maximize")


def jobs_in(study: optuna.Study, states: tuple[TrialState, ...]) -> list[tuple]:
    return [
        tuple(t.user_attrs["job"]) for t in study.get_trials(deepcopy=False, states=states) if "job" in t.user_attrs
    ]


def submit(study: optuna.Study, jobs: list[tuple], results: Path = RESULTS) -> list[tuple]:
    """Queue the ``jobs`` that are neither queued, running nor finished (here or in the study); a
    finished run of unknown code (no commit and settings in its JSON) is queued again."""
    taken = set(jobs_in(study, QUEUED))
    done = {budget: finished_runs(budget, results) for budget in {job[4] for job in jobs}}
    new = [job for job in jobs if job not in taken and runs_to_go([job], done[job[4]])]
    for job in new:
        study.enqueue_trial({}, user_attrs={"job": list(job), "name": job_name(job)})
    return new


def submit_again(study: optuna.Study, jobs: list[tuple], labels: list[str], runs: Path) -> list[tuple]:
    """Queue the runs named ``budget/name`` again although finished (a run of other code or packages
    to replace), each with its run folder under ``runs`` set aside (``<name>.replaced-<time>``) so
    that it starts over instead of resuming the finished run; its JSON is replaced when it ends. A
    name that is not a run of ``jobs`` is an error; one waiting or running already is left as it is."""
    by_label = {f"{job[4]}/{job_name(job)}": job for job in jobs}
    unknown = [name for name in labels if name not in by_label]
    if unknown:
        example = next(iter(by_label), "laptop/maac-navigation3-seed0")
        raise ValueError(f"not runs of the grid given: {', '.join(unknown)} (as budget/name, e.g. {example})")
    taken = set(jobs_in(study, (TrialState.WAITING, TrialState.RUNNING)))
    again = [by_label[name] for name in dict.fromkeys(labels) if by_label[name] not in taken]
    for job in again:
        folder = run_folder(job, runs)
        if folder.exists():
            set_aside(folder)
        study.enqueue_trial({}, user_attrs={"job": list(job), "name": job_name(job)})
    return again


def set_aside(folder: Path) -> Path:
    """Move a run folder out of the way as ``<name>.replaced-<time>``, numbered where one of that
    second exists already (a short run queued again twice within a second)."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    names = (f"{folder.name}.replaced-{stamp}" + (f"-{i}" if i else "") for i in itertools.count())
    target = next(target for name in names if not (target := folder.with_name(name)).exists())
    return folder.rename(target)


def requeue_dead_workers_runs(study: optuna.Study, storage: BaseStorage) -> list[str]:
    """Fail the running trials whose worker died and queue their runs again, each once: the storage
    refuses a second update of a finished trial, so only the worker that failed it queues it. On
    storages with heartbeats (PostgreSQL) Optuna fails the silent ones and its retry callback
    (:func:`grid_storage`) queues them. Returns the runs queued again."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        optuna.storages.fail_stale_trials(study)  # a no-op without heartbeats
    again = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        worker = trial.user_attrs.get("worker", "")
        if "job" not in trial.user_attrs or not is_dead(worker):
            continue
        number = trial_id(storage, study, trial.number)
        try:
            storage.set_trial_user_attr(number, "fail_reason", f"worker {worker} died mid-run")
            storage.set_trial_state_values(number, TrialState.FAIL)
        except UpdateFinishedTrialError:
            continue  # another worker failed it first, and queues it
        study.enqueue_trial({}, user_attrs={"job": trial.user_attrs["job"], "name": trial.user_attrs["name"]})
        again.append(trial.user_attrs["name"])
    return again


def grid_storage(spec: str) -> BaseStorage:
    """The grid's storage; on PostgreSQL, runs of workers gone silent are queued again once each."""
    retry = (
        getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or optuna.storages.RetryFailedTrialCallback
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return open_storage(spec, failed_trial_callback=retry(max_retry=3))


SLACK = 1.25  # minutes vary with the CPU and the host's load: a worker with a time limit keeps a quarter spare
SAVE_MINUTES = 2.0  # a run paused at the time limit stops this long before it, to save its checkpoint and buffer
SHORTEST_PIECE = 10.0  # minutes: a piece shorter than this spends more on starting and saving than it trains


def queue(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    """The waiting runs in the order workers take them: first those tried before, then the rest as
    they were submitted. A run paused on time, or a dead worker's, goes on from its last checkpoint,
    and its piece to go ends in a result; it queues again at the end, and without this would wait
    behind every run submitted after it, its folder and replay buffer kept meanwhile. (A crashed run
    queued again with ``submit --again`` also goes first, though it starts over; a run withdrawn
    before it began and submitted again waits at the end, as a new one.)"""
    trials = [t for t in study.get_trials(deepcopy=False) if "job" in t.user_attrs]  # the grid's runs
    begun = {label(t) for t in trials if t.state == TrialState.PRUNED or tried_and_failed(t)}
    waiting = [t for t in trials if t.state == TrialState.WAITING]
    return sorted(waiting, key=lambda t: label(t) not in begun)  # a stable sort


def tried_and_failed(trial: optuna.trial.FrozenTrial) -> bool:
    """A failed trial that a worker ran (one withdrawn from the queue never ran)."""
    return trial.state == TrialState.FAIL and trial.user_attrs.get("fail_reason") != WITHDRAWN


def take_run(study: optuna.Study, storage: BaseStorage, fits: Callable[[tuple], bool]) -> optuna.trial.Trial | None:
    """Claim the first run of the :func:`queue` that ``fits`` (the storage moves a trial to RUNNING
    for one worker only); None if no waiting run fits."""
    for waiting in queue(study):
        if not fits(tuple(waiting.user_attrs["job"])):
            continue
        number = trial_id(storage, study, waiting.number)
        try:
            if storage.set_trial_state_values(number, TrialState.RUNNING):
                return optuna.trial.Trial(study, number)
        except UpdateFinishedTrialError:
            continue  # another worker took it and finished it meanwhile
    return None


def piece_fits(deadline: float) -> bool:
    """Whether a piece of ``SHORTEST_PIECE`` minutes, and its save, fits before ``deadline``."""
    return time.time() + 60 * (SHORTEST_PIECE + SAVE_MINUTES) <= deadline


def stop_time(deadline: float | None) -> float | None:
    """When a run must stop to save its checkpoint by ``deadline`` (None: no limit)."""
    return None if deadline is None else deadline - 60 * SAVE_MINUTES


def time_left_check(deadline: float, results: Path, runs: Path | None = None) -> Callable[[tuple], bool]:
    """Whether a run is expected to finish before ``deadline`` (its estimate, from its own pace where
    it has started under ``runs``, else from finished runs: :func:`benchmarks.paper.estimate`, times
    ``SLACK``); a run with no estimate, or only a guess, is not: it may not finish in time."""
    cpu = cpu_model()
    minutes = functools.cache(lambda budget: cell_minutes(finished_runs(budget, results), cpu))  # read once

    def fits(job: tuple) -> bool:
        m, mark = estimate(job, minutes(job[4]), minutes("laptop"), runs)
        return m is not None and mark != "≈" and time.time() + 60 * SLACK * m <= deadline

    return fits


def work(
    study: optuna.Study,
    storage: BaseStorage,
    results: Path = RESULTS,
    runs: Path = Path("runs"),
    log: Any = print,
    time_limit: float | None = None,
    in_pieces: bool = False,
    exit_when_idle: bool = False,
) -> list[str]:
    """Run the grid's waiting trials until none is left, or, with a ``time_limit`` (minutes), until
    none that is left is expected to finish within it (``in_pieces``: or can train a piece of at
    least ``SHORTEST_PIECE`` minutes); a run still going at the limit pauses (:func:`pause`).
    With nothing waiting the worker stays while other workers' runs go, to take one whose worker
    dies, unless ``exit_when_idle`` (a script waiting for this worker then waits for its own runs
    only; a dead worker's run waits for the next worker). Returns the runs this worker finished."""
    deadline = None if time_limit is None else time.time() + 60 * time_limit
    finished = []
    while True:
        for name in requeue_dead_workers_runs(study, storage):
            log(f"{name}: its worker died; queued again")
        if not study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
            if not running or exit_when_idle:
                return finished
            time.sleep(1.0)  # another worker's run may yet die and come back to the queue
            continue
        fits = (lambda job: True) if deadline is None else time_left_check(deadline, results, runs)  # today's
        if deadline is not None and in_pieces:
            fits = functools.partial(fits_or_pauses, fits, piece_fits(deadline))
        trial = take_run(study, storage, fits)
        if trial is None:
            log("no waiting run is expected to finish in the time left (python -m benchmarks.paper --plan)")
            return finished
        trial.set_user_attr("worker", worker_name())
        job = tuple(trial.user_attrs["job"])
        log(f"{job_name(job)}: running")
        stop_at = stop_time(deadline)
        try:
            with heartbeat(study, storage, trial):
                name = run_cell(job, results, runs, stop_at)  # type: ignore[arg-type]
        except TrainingPaused as paused:
            pause(study, trial, paused.steps)
            log(f"{job_name(job)}: paused at {paused.steps} agent-steps (the time limit); queued again")
            return finished  # this worker's time is up
        except Exception as error:  # a crashing run is recorded, not retried: it is a bug to look at
            trial.set_user_attr("fail_reason", f"{type(error).__name__}: {error}")
            study.tell(trial, state=TrialState.FAIL)
            log(f"{job_name(job)}: failed ({error})")
            continue
        result = json.loads((results / "paper_runs" / job[4] / f"{name}.json").read_text())
        trial.set_user_attr("result", result)
        study.tell(trial, final_evaluation(result)["success_rate"])  # a curriculum: its last stage's
        finished.append(name)
        log(f"{name}: done")


def fits_or_pauses(fits: Callable[[tuple], bool], piece_fits: bool, job: tuple) -> bool:
    return fits(job) or (piece_fits and job[5] in PAUSABLE)


def pause(study: optuna.Study, trial: optuna.Trial, steps: int) -> None:
    """Record a run stopped at a checkpoint on time (the trial pruned, with the step count) and
    queue it again, to go on from there."""
    trial.set_user_attr("paused_at", steps)
    study.tell(trial, state=TrialState.PRUNED)
    study.enqueue_trial({}, user_attrs={"job": trial.user_attrs["job"], "name": trial.user_attrs["name"]})


def collect(study: optuna.Study, results: Path = RESULTS) -> list[str]:
    """Write every finished trial's result as its run JSON (where ``--aggregate-only`` reads)."""
    written = []
    for trial in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        job, result = trial.user_attrs["job"], trial.user_attrs["result"]
        path = results / "paper_runs" / job[4] / f"{trial.user_attrs['name']}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
        written.append(trial.user_attrs["name"])
    return written


def withdraw(study: optuna.Study, storage: BaseStorage, labels: list[str]) -> list[str]:
    """Take waiting runs, named ``budget/name`` as :func:`status` shows them, out of the queue
    (failed, "withdrawn"; ``submit`` queues them again); a name that waits nowhere is an error."""
    waiting = {
        label(t): t for t in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)) if "job" in t.user_attrs
    }
    unknown = [name for name in labels if name not in waiting]
    if unknown:
        raise ValueError(
            f"not waiting in the grid: {', '.join(unknown)} (`status` lists the waiting runs as budget/name)"
        )
    withdrawn = []
    for name in labels:
        number = trial_id(storage, study, waiting[name].number)
        try:  # claimed as a worker claims it (to RUNNING from WAITING only), so no worker can take it now
            if not storage.set_trial_state_values(number, TrialState.RUNNING):
                continue  # a worker took it meanwhile: it runs
        except UpdateFinishedTrialError:
            continue  # and finished it
        storage.set_trial_user_attr(number, "fail_reason", WITHDRAWN)
        storage.set_trial_state_values(number, TrialState.FAIL)
        withdrawn.append(name)
    return withdrawn


def label(trial: optuna.trial.FrozenTrial) -> str:
    """A grid run's name with its budget (a cell may be in the grid at two budgets)."""
    return f"{trial.user_attrs['job'][4]}/{trial.user_attrs['name']}"


def status(study: optuna.Study, runs: Path | None = None) -> str:
    """What the grid holds: its runs waiting (in the order workers take them), running (whose, and,
    where their folders are under ``runs``, how far at the last checkpoint and the minutes to go at
    their pace; whether their worker died, on this host), done, failed (with why) and paused, a line
    each, a failed or paused run with what became of its next try; a run failed and queued again
    counts once as failed."""
    trials = [t for t in study.get_trials(deepcopy=False) if "job" in t.user_attrs]
    by_state = {state: [t for t in trials if t.state == state] for state in TrialState}
    waiting, running = by_state[TrialState.WAITING], by_state[TrialState.RUNNING]
    paused = {label(t): t.user_attrs["paused_at"] for t in by_state[TrialState.PRUNED] if "paused_at" in t.user_attrs}
    lines = [
        f"{len(waiting)} waiting, {len(running)} running, {len(by_state[TrialState.COMPLETE])} done,"
        f" {len(by_state[TrialState.FAIL])} failed" + (f", {len(paused)} paused once or more" if paused else "")
    ]

    for t in running:
        job = tuple(t.user_attrs["job"])
        progress = "" if runs is None else run_progress(job, runs)
        worker = t.user_attrs.get("worker", "no worker named")
        died = "; its worker died: the next worker queues it again" if is_dead(worker) else ""
        lines.append(f"running: {label(t)} ({worker}{progress}{died})")
    later = {label(t): t.state for t in trials if t.state != TrialState.FAIL}  # a run's latest try, in trial order
    lines += [
        f"failed: {label(t)} ({t.user_attrs.get('fail_reason', '')}{again_text(later.get(label(t)))})"
        for t in by_state[TrialState.FAIL]
    ]
    lines += [
        f"paused: {name} (last at {steps} agent-steps{again_text(later.get(name))})" for name, steps in paused.items()
    ]
    ahead = [label(t) for t in queue(study)[:10]]
    lines += [f"next: {', '.join(ahead) or 'nothing waits'}" + (" ..." if len(waiting) > 10 else "")]
    return "\n".join(lines)


def again_text(state: TrialState | None) -> str:
    """What became of a failed or paused run queued again ("" where it was not): waiting, running, done, paused."""
    names = {TrialState.WAITING: "waiting", TrialState.RUNNING: "running", TrialState.COMPLETE: "done"}
    return "" if state is None else f"; queued again: {names.get(state, 'paused')}"


def run_progress(job: tuple, runs: Path) -> str:
    """How far a running run got at its last checkpoint: its minutes to go at its pace, a curriculum its stage."""
    if job[5] == "curriculum":
        return curriculum_progress(run_folder(job, runs))
    to_go = minutes_to_go(job, runs)
    return "" if to_go is None else f"; {to_go[1]} of {to_go[2]} agent-steps, about {to_go[0]:.0f} min to go"


def curriculum_progress(folder: Path) -> str:
    """How far a curriculum got: its latest stage with a checkpoint, the agent-steps there and the
    stage's own; "" before its first checkpoint."""
    for n, stage in reversed(stage_folders(folder)):
        if found := checkpoints_of(stage):
            return f"; stage N = {n}: {found[-1][0]} of {planned_timesteps(stage)} agent-steps"
    return ""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", choices=["submit", "work", "collect", "status", "withdraw"])
    parser.add_argument(
        "names",
        nargs="*",
        help="withdraw: the waiting runs to take out; submit --again: the finished runs to run again (as budget/name)",
    )
    parser.add_argument("--storage", required=True, help="a journal file (*.log) or a postgresql:// URL")
    parser.add_argument("--study-name", default="paper-grid")
    parser.add_argument("--table", type=int, choices=[1, 2, 3], default=1)
    parser.add_argument("--budget", default="laptop", choices=["smoke", "laptop", "paper"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    add_methods_argument(parser)
    parser.add_argument("--tasks", nargs="+", help="columns, as benchmarks.paper takes them; default: all")
    parser.add_argument(
        "--tuned", action="store_true", help="submit the tuned cells of the methods whose study has finished"
    )
    parser.add_argument(
        "--again",
        action="store_true",
        help="submit: queue the named runs of the grid again although finished, their run folders set aside",
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        help="work: minutes this worker may run (a batch job's allocation); it starts only the runs"
        " that finished runs say will end within it, stops when none of those is left, and pauses a run"
        " still going near the end (at a checkpoint, queued again)",
    )
    parser.add_argument(
        "--in-pieces",
        action="store_true",
        help="work, with --time-limit: also start runs too long for it, each to pause at the limit and go on"
        " in the next worker's time (where the run folders outlive this machine)",
    )
    parser.add_argument(
        "--exit-when-idle",
        action="store_true",
        help="work: exit when nothing waits, not stay while other workers' runs go (to take over one whose"
        " worker dies)",
    )
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    args = parser.parse_intermixed_args(argv)  # the names may come after the options
    if args.time_limit is not None and args.time_limit <= 0:
        parser.error(f"--time-limit is in minutes and must be positive, got {args.time_limit}")
    if run_names := [task for task in args.tasks or [] if "/" in task]:
        parser.error(
            f"--tasks took the run names {', '.join(run_names)}: --tasks takes every word after it,"
            " so give the runs before it (`submit laptop/NAME --again --tasks ...`) or end --tasks with `--`"
        )
    if args.in_pieces and args.time_limit is None:
        parser.error("--in-pieces needs --time-limit: the minutes at which a piece pauses")
    if args.command != "submit" and args.storage.endswith(".log") and not Path(args.storage).is_file():
        parser.error(f"no grid in {args.storage}: `submit` one there first (or give the --storage it was submitted to)")
    storage = grid_storage(args.storage)
    study = open_grid(storage, args.study_name)
    if args.command == "submit":
        if args.tuned:
            from benchmarks.tuning import tuned_jobs

            jobs = tuned_jobs(args.methods, args.seeds, args.budget, args.results)
        else:
            jobs = grid(args.table, args.methods, args.seeds, args.budget, args.tasks)
        if args.again and not args.names:
            parser.error("--again needs the finished runs to queue again, as budget/name")
        try:
            new = submit_again(study, jobs, args.names, args.runs) if args.again else submit(study, jobs, args.results)
        except ValueError as error:
            parser.error(str(error))
        print(f"queued {len(new)} runs{' again' * args.again}: {', '.join(map(job_name, new)) or 'none'}")
    elif args.command == "status":
        print(status(study, args.runs))
    elif args.command == "withdraw":
        try:
            print(f"withdrew {', '.join(withdraw(study, storage, args.names)) or 'nothing'}")
        except ValueError as error:
            parser.error(str(error))
    elif args.command == "work":
        finished = work(
            study,
            storage,
            args.results,
            args.runs,
            time_limit=args.time_limit,
            in_pieces=args.in_pieces,
            exit_when_idle=args.exit_when_idle,
        )
        print(f"this worker finished {len(finished)} runs")
    else:
        print(f"wrote {', '.join(collect(study, args.results)) or 'nothing'}")


if __name__ == "__main__":
    main()
