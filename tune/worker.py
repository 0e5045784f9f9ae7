"""One tuning worker: joins (or creates) a study and runs trials until the study-wide cap.

Any number of workers may share a study. The cap is exact: a trial is only run while fewer than
``max_total_trials`` trials numbered before it are finished, running or waiting
(:func:`under_cap`); one asked for beyond the cap is recorded as failed ("cap reached") and not
run. Trials that raise or diverge are recorded as failed with their reason and the worker goes
on; a worker killed mid-trial leaves its trial RUNNING until the next worker marks it failed, and
every finished trial stays in the storage.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import optuna
from optuna.distributions import BaseDistribution
from optuna.storages import BaseStorage
from optuna.trial import FrozenTrial, TrialState

from sb3_hgat.tune.storage import fail_dead_workers_trials, heartbeat, mark_worker, worker_name

FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)
CAP_REACHED = "cap reached"


class PerTrialSeed(optuna.samplers.BaseSampler):
    """A seeded sampler whose draws for trial k follow from ``seed + k``, not from the process that
    asks: one seeded sampler per process would repeat its first draws in every worker of a study and
    in a study resumed by a new process (Optuna's samplers draw from one stream a process)."""

    def __init__(self, make: Callable[[int], optuna.samplers.BaseSampler], seed: int) -> None:
        self._make, self._seed = make, seed
        self._by_trial: dict[int, optuna.samplers.BaseSampler] = {}

    def _for(self, trial: FrozenTrial) -> optuna.samplers.BaseSampler:
        if trial.number not in self._by_trial:  # the trial's own stream, kept while it samples
            self._by_trial[trial.number] = self._make(self._seed + trial.number)
        return self._by_trial[trial.number]

    def infer_relative_search_space(self, study: optuna.Study, trial: FrozenTrial) -> dict[str, BaseDistribution]:
        return self._for(trial).infer_relative_search_space(study, trial)

    def sample_relative(
        self, study: optuna.Study, trial: FrozenTrial, search_space: dict[str, BaseDistribution]
    ) -> dict[str, Any]:
        return self._for(trial).sample_relative(study, trial, search_space)

    def sample_independent(
        self, study: optuna.Study, trial: FrozenTrial, param_name: str, param_distribution: BaseDistribution
    ) -> Any:
        return self._for(trial).sample_independent(study, trial, param_name, param_distribution)

    def before_trial(self, study: optuna.Study, trial: FrozenTrial) -> None:
        self._for(trial).before_trial(study, trial)

    def after_trial(
        self, study: optuna.Study, trial: FrozenTrial, state: TrialState, values: Sequence[float] | None
    ) -> None:
        sampler = self._by_trial.pop(trial.number, None) or self._make(self._seed + trial.number)
        sampler.after_trial(study, trial, state, values)


def samplers(seed: int | None) -> dict[str, optuna.samplers.BaseSampler]:
    """The samplers by name; a seeded one draws each trial from its own seed (:class:`PerTrialSeed`)."""
    if seed is None:
        return {"tpe": optuna.samplers.TPESampler(), "random": optuna.samplers.RandomSampler()}
    return {
        "tpe": PerTrialSeed(lambda s: optuna.samplers.TPESampler(seed=s), seed),
        "random": PerTrialSeed(lambda s: optuna.samplers.RandomSampler(seed=s), seed),
    }


def pruners() -> dict[str, optuna.pruners.BasePruner]:
    return {
        "median": optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=0),
        "halving": optuna.pruners.SuccessiveHalvingPruner(),
        "none": optuna.pruners.NopPruner(),
    }


def n_finished(study: optuna.Study) -> int:
    return len(study.get_trials(deepcopy=False, states=FINISHED))


def under_cap(study: optuna.Study, number: int, cap: int) -> bool:
    """Whether trial ``number`` may run: fewer than ``cap`` trials numbered before it are finished,
    running or waiting. Waiting ones count because ``ask()`` can miss a trial another worker has
    just enqueued and create a newer one; the missed trial is popped and run later, and its own
    check cannot see the newer trial, so without it both could run past the cap."""
    earlier = [
        t
        for t in study.get_trials(deepcopy=False, states=(*FINISHED, TrialState.RUNNING, TrialState.WAITING))
        if t.number < number
    ]
    return len(earlier) < cap


def run_worker(
    study: optuna.Study,
    objective: Callable[[optuna.Trial], float],
    n_trials: int,
    max_total_trials: int | None = None,
    log: Callable[[str], None] = print,
    *,
    storage: BaseStorage,
    may_start: Callable[[], bool] | None = None,
) -> int:
    """Run up to ``n_trials`` trials here (failed ones count), stopping when the study holds
    ``max_total_trials`` finished ones (default: ``n_trials``), or before a trial where
    ``may_start()`` says no (a time limit's: a trial cut short by a session's end is lost). Returns
    the trials it ran. ``storage`` is the study's (what beats for the trials and fails a dead worker's)."""
    cap = n_trials if max_total_trials is None else max_total_trials
    for number in fail_dead_workers_trials(study, storage):
        log(f"trial {number}: its worker died; marked failed")
    done = 0
    while done < n_trials and n_finished(study) < cap and (may_start is None or may_start()):
        with warnings.catch_warnings():  # Optuna warns that heartbeats belong to optimize(); we beat ourselves
            warnings.simplefilter("ignore", UserWarning)
            # the trial is created with this worker's name on it: killed between ask and
            # mark_worker, an unnamed RUNNING trial could not be told from a live one
            study.enqueue_trial({}, user_attrs={"worker": worker_name()})
            trial = study.ask()
        if not under_cap(study, trial.number, cap):
            trial.set_user_attr("fail_reason", CAP_REACHED)
            study.tell(trial, state=TrialState.FAIL)
            break
        mark_worker(trial)  # another worker's ask() may have popped the trial enqueued above: name the one that runs it
        try:
            with heartbeat(study, storage, trial):
                value = objective(trial)
        except optuna.TrialPruned as pruned:
            trial.set_user_attr("prune_reason", str(pruned))
            study.tell(trial, state=TrialState.PRUNED)
            log(f"trial {trial.number}: pruned ({pruned})")
        except Exception as error:  # a diverging or crashing trial must not stop the study
            reason = f"{type(error).__name__}: {error}"
            trial.set_user_attr("fail_reason", reason)
            study.tell(trial, state=TrialState.FAIL)
            log(f"trial {trial.number}: failed ({reason})")
        else:
            if value is None or not math.isfinite(value):
                trial.set_user_attr("fail_reason", f"objective returned {value}")
                study.tell(trial, state=TrialState.FAIL)
                log(f"trial {trial.number}: failed (objective returned {value})")
            else:
                study.tell(trial, value)
                log(f"trial {trial.number}: {value:.4f} {trial.params}")
        done += 1
    return done
