"""Equal tuning effort (benchmarks.tuning): one study size for every method, its best settings
re-run as the table's tuned rows."""

import json

import pytest
import yaml

from benchmarks import grid, tuning
from benchmarks.paper import cell_config
from benchmarks.paper import main as paper_main
from sb3_hgat.experiment import deep_update
from sb3_hgat.provenance import has_provenance


@pytest.mark.slow
def test_every_method_gets_a_study_of_one_size_and_its_best_settings_become_a_tuned_row(tmp_path, capsys, monkeypatch):
    results, runs = tmp_path / "results", tmp_path / "runs"
    argv = ["--budget", "smoke", "--methods", "sac", "maddpg", "--seeds", "0", "--workers", "2"]
    tuning.main([*argv, "--plan", "--results", str(results), "--runs", str(runs)])
    assert "trials to go: sac on navigation3 2, maddpg on navigation3 2" in capsys.readouterr().out
    assert not results.exists()  # a plan creates no study
    tuning.main([*argv, "--results", str(results), "--runs", str(runs)])
    folder = results / "tuning" / "smoke" / "navigation3"
    size = tuning.STUDY_SIZES["smoke"]
    studies = tuning.Studies("smoke", results)
    for algo in ("sac", "maddpg"):
        study = studies.open(algo, "navigation", 3)
        assert len(study.trials) == size["trials"] and study.user_attrs["size"]["timesteps"] == size["timesteps"]
        record = json.loads((folder / algo / "study.json").read_text())
        assert record["finished_trials"] == size["trials"] and record["provenance"]["commit"]
        assert record["provenance"] == study.user_attrs["provenance"]  # the code the study ran on
        assert record["trial_commits"] == {record["provenance"]["commit"]: size["trials"]}
        tuned = yaml.safe_load((folder / algo / "tuned.yaml").read_text())
        assert (folder / algo / "report.md").is_file()
        cell = json.loads((results / "paper_runs" / "smoke" / f"tuned_{algo}-navigation3-seed0.json").read_text())
        expected = deep_update(cell_config(algo, "navigation", 3, 0, "smoke"), tuned)
        assert cell["settings"] == {k: v for k, v in expected.items() if k != "save_replay_buffer"}
        assert cell["tuned"] and has_provenance(cell)
        assert tuned["algorithm"]["learning_rate"] == study.best_params["learning_rate"]
        assert study.user_attrs["base_config"]["seed"] == tuning.TRIAL_SEED != cell["seed"]
    assert "exploration_noise" in yaml.safe_load((folder / "maddpg" / "tuned.yaml").read_text())["algorithm"]
    later = dict(record["provenance"], commit="a later commit")
    monkeypatch.setattr(tuning, "provenance", lambda: later)
    tuning.main([*argv, "--report-only", "--results", str(results)])  # a report rewritten on later code
    assert json.loads((folder / "maddpg" / "study.json").read_text())["provenance"] == record["provenance"]
    capsys.readouterr()
    tuning.main([*argv, "--plan", "--results", str(results), "--runs", str(runs)])  # nothing left to run
    assert "sac on navigation3 0, maddpg on navigation3 0" in capsys.readouterr().out
    paper_main(["--table", "1", "--budget", "smoke", "--aggregate-only", "--seeds", "0", "--results", str(results)])
    table = (results / "paper_table1_smoke.md").read_text()
    assert "| SAC (tuned) | " in table and "| MADDPG (tuned) | " in table and "(tuned): the method's settings" in table
    assert "| MAAC (tuned)" not in table  # no study, no row


def test_a_study_of_another_size_is_refused_with_what_to_do(tmp_path, monkeypatch):
    tuning.Studies("smoke", tmp_path).open("sac", "navigation", 3)
    monkeypatch.setitem(tuning.STUDY_SIZES, "smoke", dict(tuning.STUDY_SIZES["smoke"], trials=3))
    with pytest.raises(ValueError, match="every method's study must have the same size"):
        tuning.Studies("smoke", tmp_path).open("sac", "navigation", 3)


def test_a_tuned_cell_without_its_study_says_which_study_to_run(tmp_path):
    from benchmarks.paper import tuned_settings

    with pytest.raises(FileNotFoundError, match="python -m benchmarks.tuning"):
        tuned_settings("dgn", "navigation", 3, "laptop", tmp_path)


def add_timed_trials(study, trials, algo=None):
    """Finished trials of known minutes (state, minutes, value), as a study resumed from a journal has;
    with ``algo``, each with a draw from its search space (what a report reads)."""
    import datetime

    import optuna

    from sb3_hgat.tune.search_space import SPACES

    params, distributions = {}, {}
    if algo is not None:
        drawn = optuna.create_study().ask()
        SPACES[algo](drawn)
        params, distributions = drawn.params, drawn.distributions

    start = datetime.datetime(2026, 12, 24, 12, 0)
    for state, minutes, value in trials:
        study.add_trial(
            optuna.trial.FrozenTrial(
                number=0,
                state=state,
                value=value,
                datetime_start=start,
                datetime_complete=start + datetime.timedelta(minutes=minutes),
                params=params,
                distributions=distributions,
                user_attrs={},
                system_attrs={},
                intermediate_values={},
                trial_id=0,
            )
        )


def test_the_plan_gives_a_studys_minutes_from_its_own_finished_trials_and_none_before_one(
    tmp_path, capsys, monkeypatch
):
    from optuna.trial import TrialState

    monkeypatch.setitem(tuning.STUDY_SIZES, "smoke", dict(tuning.STUDY_SIZES["smoke"], trials=5))
    study = tuning.Studies("smoke", tmp_path).open("sac", "navigation", 3)
    add_timed_trials(study, [(TrialState.COMPLETE, 6, 0.5), (TrialState.PRUNED, 2, None)])
    tuning.main(["--budget", "smoke", "--methods", "sac", "maddpg", "--plan", "--results", str(tmp_path)])
    out = capsys.readouterr().out
    assert "sac on navigation3: 3 trials, about 12 min (4.0 a trial)" in out  # the pruned one's 2 min count too
    assert "maddpg on navigation3: 5 trials, no estimate before a trial finishes" in out


def test_the_plan_guesses_a_tuned_runs_minutes_from_its_studys_best_trial_before_one_finishes(
    tmp_path, capsys, monkeypatch
):
    from optuna.trial import TrialState

    monkeypatch.setitem(tuning.STUDY_SIZES, "smoke", dict(tuning.STUDY_SIZES["smoke"], timesteps=300))  # a run: 2x
    studies = tuning.Studies("smoke", tmp_path)
    add_timed_trials(
        studies.open("sac", "navigation", 3), [(TrialState.COMPLETE, 3, 0.2), (TrialState.COMPLETE, 6, 0.5)]
    )
    (studies.folder("navigation", 3) / "sac").mkdir(parents=True)
    (studies.folder("navigation", 3) / "sac" / "tuned.yaml").write_text("{}")  # the study finished
    tuning.main(["--budget", "smoke", "--methods", "sac", "--seeds", "0", "--plan", "--results", str(tmp_path)])
    assert cell_config("sac", "navigation", 3, 0, "smoke")["timesteps"] == 600
    out = capsys.readouterr().out
    assert "tuned_sac-navigation3-seed0: ≈12 min" in out  # the best trial's 6 min (not the other's 3) for 2x the steps
    assert "≈ from the study's best trial, scaled by the agent-steps" in out


def test_a_study_left_unfinished_says_why_another_workers_running_trial_or_the_time_limit(tmp_path):
    import time

    from optuna.trial import TrialState

    studies = tuning.Studies("smoke", tmp_path)
    study = studies.open("sac", "navigation", 3)
    add_timed_trials(study, [(TrialState.COMPLETE, 10, 0.5)], "sac")
    elsewhere = study.ask()  # the study's second trial, running on another host
    elsewhere.set_user_attr("worker", "another-host:4242")
    said = tuning.tune("sac", "navigation", 3, "smoke", tmp_path)
    assert said == "1 trial to go (another worker's trials are still running)"
    assert [t.state for t in study.trials[:2]] == [TrialState.COMPLETE, TrialState.RUNNING]  # its trial untouched
    study.tell(elsewhere, state=TrialState.FAIL)  # that worker gave up: the study is a trial short again
    said = tuning.tune("sac", "navigation", 3, "smoke", tmp_path, deadline=time.time() + 60 * 5)
    assert said == "1 trial to go (the time limit)"  # 10 min a trial (a quarter spare) do not fit in 5


def test_a_time_limit_starts_no_trial_or_tuned_run_that_would_not_fit_and_pauses_one_that_runs_long(
    tmp_path, capsys, monkeypatch
):
    import time
    from pathlib import Path

    from optuna.trial import TrialState

    from sb3_hgat.training import TrainingPaused

    assert tuning.STUDY_SIZES["smoke"]["trials"] == 2  # the pool's processes see the module as it is: no patching
    studies = tuning.Studies("smoke", tmp_path)
    add_timed_trials(studies.open("sac", "navigation", 3), [(TrialState.COMPLETE, 10, 0.5)], "sac")  # 10 min a trial
    add_timed_trials(studies.open("maddpg", "navigation", 3), [(TrialState.COMPLETE, 1, 0.5)] * 2, "maddpg")  # done
    (studies.folder("navigation", 3) / "maddpg").mkdir(parents=True)
    (studies.folder("navigation", 3) / "maddpg" / "tuned.yaml").write_text("{}")
    argv = ["--budget", "smoke", "--methods", "sac", "maddpg", "--seeds", "0", "--workers", "1"]
    tuning.main([*argv, "--time-limit", "5", "--results", str(tmp_path), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert "study of sac: 1 trial to go (the time limit)" in out  # 10 min (a quarter spare) do not fit in 5
    assert len(studies.open("sac", "navigation", 3).trials) == 1  # none begun, none lost
    assert "tuned_maddpg-navigation3-seed0: not started (the time limit)" in out  # no 10-min piece fits
    assert not (tmp_path / "paper_runs").exists() and not (tmp_path / "runs").exists()
    with pytest.raises(SystemExit):
        tuning.main([*argv, "--time-limit", "0", "--results", str(tmp_path)])
    assert "--time-limit is in minutes and must be positive, got 0.0" in capsys.readouterr().err

    asked = {}

    def paused_run(job, results: Path, runs: Path, stop_at: float | None) -> str:
        asked["stop_at"] = stop_at
        raise TrainingPaused(runs, 300)

    monkeypatch.setattr(tuning, "run_cell", paused_run)
    deadline = time.time() + 60 * 30
    job = ("maddpg", "navigation", 3, 0, "smoke", "tuned")
    said = tuning.tuned_piece(job, tmp_path, tmp_path / "runs", deadline)
    assert said == "paused at 300 agent-steps (the time limit); run this again to go on"
    assert asked["stop_at"] == deadline - 60 * grid.SAVE_MINUTES  # the grid's margin for the save
