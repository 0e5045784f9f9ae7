"""Optuna tuning: studies complete, prune, survive NaNs and killed workers, and share storages."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import yaml
from optuna.trial import TrialState

from sb3_hgat.cli import main as sb3_hgat_main
from sb3_hgat.tune.cli import main
from sb3_hgat.tune.objective import Objective
from sb3_hgat.tune.storage import open_storage
from sb3_hgat.tune.worker import CAP_REACHED, run_worker, under_cap

TINY_BASE = {"n_envs": 2, "eval_episodes": 4}
FINISHED = (TrialState.COMPLETE, TrialState.PRUNED)


@pytest.fixture
def base_yaml(tmp_path):
    path = tmp_path / "base.yaml"
    path.write_text(yaml.safe_dump(TINY_BASE))
    return str(path)


def tune_args(storage, name, base_yaml, n_trials=2, extra=()):
    return [
        "--task",
        "navigation",
        "--n-agents",
        "2",
        "--n-trials",
        str(n_trials),
        "--timesteps",
        "300",
        "--n-evaluations",
        "2",
        "--eval-episodes",
        "4",
        "--hyperparams",
        base_yaml,
        "--storage",
        str(storage),
        "--study-name",
        name,
        *extra,
    ]


def finished(storage, name):
    study = optuna.load_study(study_name=name, storage=open_storage(str(storage)))
    return study, study.get_trials(states=FINISHED)


def test_a_two_trial_study_writes_best_yaml_that_train_takes(tmp_path, base_yaml):
    storage = tmp_path / "study.db"
    assert main(tune_args(storage, "nav2", base_yaml)) == 0
    _, trials = finished(storage, "nav2")
    assert len(trials) == 2
    out = tmp_path / "report"
    assert main(["report", "--storage", str(storage), "--study-name", "nav2", "--out", str(out)]) == 0
    for name in ("report.md", "history.png", "best.yaml"):
        assert (out / name).is_file(), name
    header, *rows = [line.split(" | ") for line in (out / "report.md").read_text().splitlines() if line[:2] == "| "]
    complete = {t.number: t for t in trials if t.state == TrialState.COMPLETE}
    assert header[:5] == ["| trial", "score", "S%", "return", "minutes"] and len(rows) == len(complete) > 0
    for row in rows:  # each trial's last evaluation and wall-clock, for S% per minute
        trial = complete[int(row[0][2:])]
        assert float(row[2]) == pytest.approx(100 * trial.user_attrs["success_rate"], abs=0.5)
        assert float(row[3]) == pytest.approx(trial.user_attrs["mean_return"], abs=0.005)
        assert trial.value == pytest.approx(score_of(trial.user_attrs["success_rate"], trial.user_attrs["mean_return"]))
        assert float(row[4]) == pytest.approx(trial.duration.total_seconds() / 60, abs=0.05)
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["task"] == "navigation" and "hops" in best["algorithm"]["policy_kwargs"]["features_extractor_kwargs"]
    argv = [
        "train",
        "--hyperparams",
        str(out / "best.yaml"),
        "--timesteps",
        "200",
        "--out",
        str(tmp_path / "run"),
        "--no-progress-bar",
    ]
    assert sb3_hgat_main(argv) == 0
    assert (tmp_path / "run" / "model.zip").is_file()


@pytest.mark.parametrize("algo", ["sac", "ppo", "maddpg", "maac", "g2anet", "dgn"])
def test_every_baseline_is_tuned_the_same_way(tmp_path, base_yaml, algo):
    storage = tmp_path / "study.db"
    assert main(tune_args(storage, algo, base_yaml, n_trials=1, extra=["--algo", algo])) == 0
    study, trials = finished(storage, algo)
    assert len(trials) == 1 and ("embed_dim" in trials[0].params) == (algo in ("maac", "g2anet", "dgn"))
    assert study.user_attrs["base_config"]["algo"] == algo


def score_of(success_rate, mean_return):
    import math

    return success_rate + 1e-4 * math.tanh(mean_return / 100)


def make_study(tmp_path, pruner=None):
    storage = open_storage(str(tmp_path / "s.db"))
    return optuna.create_study(storage=storage, study_name="s", direction="maximize", pruner=pruner), storage


def base_config():
    from sb3_hgat.experiment import DEFAULTS, deep_update

    return deep_update(DEFAULTS, {**TINY_BASE, "n_agents": 2, "timesteps": 300})


def test_a_pruner_set_to_prune_prunes(tmp_path):
    study, storage = make_study(tmp_path, pruner=optuna.pruners.ThresholdPruner(lower=1.5))  # no score reaches 1.5
    run_worker(study, Objective(base_config(), n_evaluations=2), n_trials=2, log=lambda _: None, storage=storage)
    assert [t.state for t in study.trials] == [TrialState.PRUNED, TrialState.PRUNED]
    assert "pruned at" in study.trials[0].user_attrs["prune_reason"]


def test_trials_are_scored_on_the_validation_games_not_the_held_out_ones(tmp_path, monkeypatch):
    from sb3_hgat.settings import EVAL_SEED, VALIDATION_SEED
    from sb3_hgat.tune import objective

    seeds = []

    class Spy(objective.TrialEvalCallback):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            seeds.append(self.eval_seed)

    monkeypatch.setattr(objective, "TrialEvalCallback", Spy)
    study, storage = make_study(tmp_path)
    run_worker(study, Objective(base_config(), n_evaluations=1), n_trials=1, log=lambda _: None, storage=storage)
    assert seeds == [VALIDATION_SEED] != [EVAL_SEED]  # settings picked on the test games would be scored on them


def test_a_trial_is_scored_at_the_end_of_its_budget(tmp_path):
    # 2 evaluations of a 300-step budget: SB3's drifting schedule evaluates at 152 (or 160) only
    study, storage = make_study(tmp_path, pruner=optuna.pruners.NopPruner())
    run_worker(study, Objective(base_config(), n_evaluations=2), n_trials=1, log=lambda _: None, storage=storage)
    (trial,) = study.trials
    steps = sorted(trial.intermediate_values)
    assert len(steps) == 2 and steps[0] < 300 <= steps[-1]
    assert trial.value == trial.intermediate_values[steps[-1]]


def test_a_nan_or_raising_objective_fails_its_trial_and_the_study_goes_on(tmp_path):
    study, storage = make_study(tmp_path)
    outcomes = iter([float("nan"), FloatingPointError("critic loss nan"), 0.5, 0.25])

    def objective(trial):
        trial.suggest_float("x", 0, 1)
        outcome = next(outcomes)
        if isinstance(outcome, Exception):
            raise outcome
        return outcome

    run_worker(study, objective, n_trials=4, max_total_trials=10, log=lambda _: None, storage=storage)
    assert [t.state for t in study.trials] == [
        TrialState.FAIL,
        TrialState.FAIL,
        TrialState.COMPLETE,
        TrialState.COMPLETE,
    ]
    assert study.trials[0].user_attrs["fail_reason"] == "objective returned nan"
    assert "critic loss nan" in study.trials[1].user_attrs["fail_reason"]
    assert study.best_value == 0.5


def test_a_trial_names_its_worker_from_its_creation(tmp_path, monkeypatch):
    import sb3_hgat.tune.worker
    from sb3_hgat.tune.storage import worker_name

    (study, storage), named_at_start = make_study(tmp_path), []
    named = lambda trial: named_at_start.append(trial.user_attrs.get("worker"))  # noqa: E731
    monkeypatch.setattr(sb3_hgat.tune.worker, "mark_worker", named)
    run_worker(study, lambda trial: trial.suggest_float("x", 0, 1), n_trials=2, log=lambda _: None, storage=storage)
    # a worker killed before mark_worker still leaves a trial that says whose it was
    assert named_at_start == [worker_name()] * 2
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 2


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="process start times come from Linux's /proc")
def test_a_worker_whose_pid_another_process_took_is_dead_and_a_live_one_is_not(tmp_path):
    """A machine started again (the next session) hands out the same pids: a trial's worker is
    told by its pid and start, so a stale RUNNING trial is failed, not waited for."""
    from sb3_hgat.tune.storage import fail_dead_workers_trials, is_dead, worker_name

    host, me = socket.gethostname(), worker_name()
    printed = [sys.executable, "-c", "from sb3_hgat.tune.storage import worker_name; print(worker_name())"]
    exited = subprocess.run(printed, capture_output=True, text=True, check=True).stdout.strip()
    assert is_dead(exited) and not is_dead(me) and not is_dead(f"{host}:{os.getpid()}")  # the start-less form too
    boot = me.rsplit(":", 1)[1].split("-")[0]
    reused = f"{host}:{os.getpid()}:{boot}-1"  # this pid, given to a process that started at tick 1
    assert is_dead(reused) and not is_dead(f"another-host:{os.getpid()}:{boot}-1")  # another host's: cannot tell
    assert not is_dead("") and not is_dead(host)  # a trial that names no worker (or no pid) is left alone
    study, storage = make_study(tmp_path)
    study.enqueue_trial({}, user_attrs={"worker": reused})
    study.ask()
    assert fail_dead_workers_trials(study, storage) == [0]


@pytest.mark.parametrize("sampler", ["tpe", "random"])
def test_a_seeded_study_resumed_by_a_new_process_draws_what_one_process_would(sampler):
    """Trial k draws from seed + k: a study resumed by a new process (a session's end), or shared
    by several workers, does not repeat its first trials' draws as one seeded sampler a process did."""
    from sb3_hgat.tune.worker import samplers

    def objective(trial):
        return trial.suggest_float("lr", 1e-4, 1e-2, log=True) + trial.suggest_categorical("batch", [64, 256, 1024])

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    whole = optuna.create_study(sampler=samplers(0)[sampler])
    whole.optimize(objective, n_trials=4)
    storage = optuna.storages.InMemoryStorage()
    optuna.create_study(storage=storage, study_name="s", sampler=samplers(0)[sampler]).optimize(objective, n_trials=2)
    resumed = optuna.load_study(storage=storage, study_name="s", sampler=samplers(0)[sampler])  # a new process's
    resumed.optimize(objective, n_trials=2)
    assert [t.params for t in resumed.trials] == [t.params for t in whole.trials]
    assert len({t.params["lr"] for t in whole.trials}) == 4


def worker(storage, name, base_yaml, n_trials, extra=()):
    args = tune_args(storage, name, base_yaml, n_trials, ["--max-total-trials", str(n_trials), *extra])
    command = [sys.executable, "-m", "sb3_hgat.tune", *args]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


@pytest.mark.slow
def test_a_killed_worker_loses_no_finished_trial_and_the_study_resumes(tmp_path, base_yaml):
    storage, n = tmp_path / "study.log", 4
    proc = worker(storage, "resume", base_yaml, n)
    deadline = time.time() + 120
    while time.time() < deadline:  # kill it during a trial, after at least one finished
        time.sleep(0.05)
        if storage.exists():
            try:
                study, done = finished(storage, "resume")
            except KeyError:  # the journal file is there before the worker has written the study into it
                continue
            if done and study.get_trials(states=(TrialState.RUNNING,)):
                break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    _, before = finished(storage, "resume")
    assert 1 <= len(before) < n
    restarted = worker(storage, "resume", base_yaml, n)
    assert restarted.wait(timeout=300) == 0, restarted.stdout.read().decode()
    study, after = finished(storage, "resume")
    assert len(after) == n
    assert {t.number for t in before} <= {t.number for t in after}  # nothing finished was lost
    dead = [t for t in study.trials if t.state == TrialState.FAIL]
    assert len(dead) == 1 and "died mid-trial" in dead[0].user_attrs["fail_reason"]


def two_workers_finish_exactly(storage, base_yaml, n):
    procs = [worker(storage, "shared", base_yaml, n) for _ in range(2)]
    for proc in procs:
        assert proc.wait(timeout=300) == 0, proc.stdout.read().decode()
    study, done = finished(storage, "shared")
    assert len(done) == n
    assert len({t.number for t in done}) == n and len({tuple(sorted(t.params.items())) for t in done}) == n
    extra = [t for t in study.trials if t.state == TrialState.FAIL]
    assert all(t.user_attrs.get("fail_reason") == CAP_REACHED for t in extra) and len(extra) <= 2


def test_a_trial_waiting_in_the_queue_counts_toward_the_cap():
    # The interleaving two workers hit under load: A's ask() lists the queue, holding only A's own
    # trial; B enqueues trial 3 and pops A's trial; A finds nothing left and creates trial 4, while
    # 3 waits for B's next ask().
    study = optuna.create_study()
    for value in (1.0, 2.0, 3.0):
        study.add_trial(optuna.trial.create_trial(value=value))
    study.enqueue_trial({})
    study.add_trial(optuna.trial.create_trial(state=TrialState.RUNNING))
    assert [(t.number, t.state) for t in study.trials[3:]] == [(3, TrialState.WAITING), (4, TrialState.RUNNING)]
    assert not under_cap(study, 4, cap=4)  # were only finished and running trials counted, both would run
    assert under_cap(study, 3, cap=4)


@pytest.mark.slow
def test_two_workers_on_one_journal_file_finish_exactly_n_trials(tmp_path, base_yaml):
    two_workers_finish_exactly(tmp_path / "study.log", base_yaml, 4)


def test_two_workers_on_postgresql_finish_exactly_n_trials(base_yaml):
    url = os.environ.get("SB3_HGAT_POSTGRES_URL")
    if not url:
        pytest.skip("SB3_HGAT_POSTGRES_URL is not set (.ci/run sets it after starting PostgreSQL)")
    storage = open_storage(url)
    for summary in optuna.get_all_study_summaries(storage):
        if summary.study_name == "shared":
            optuna.delete_study(study_name="shared", storage=storage)
    two_workers_finish_exactly(url, base_yaml, 4)


@pytest.mark.parametrize(
    "args,message",
    [
        (["--task", "navigaton"], "task 'navigaton' is unknown"),
        (["--storage", "foo://bar"], "bad storage URL"),
        (["--storage", "postgresql://nobody@127.0.0.1:1/none"], "cannot reach the database"),
        (["--storage", "study.txt"], "neither a journal file"),
        (["report", "--study-name", "missing", "--out", "x", "--storage", "sqlite:///:memory:"], "no study 'missing'"),
    ],
)
def test_bad_arguments_get_clear_errors(args, message, capsys):
    assert main(args) == 2
    assert message in capsys.readouterr().err
