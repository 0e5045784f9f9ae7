"""Equal tuning effort (benchmarks.tuning): one study size for every method, its best settings
re-run as the table's tuned rows."""

import json

import pytest
import yaml

from benchmarks import tuning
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


def add_timed_trials(study, trials):
    """Finished trials of known minutes (state, minutes, value), as a study resumed from a journal has."""
    import datetime

    import optuna

    start = datetime.datetime(2026, 12, 24, 12, 0)
    for state, minutes, value in trials:
        study.add_trial(
            optuna.trial.FrozenTrial(
                number=0,
                state=state,
                value=value,
                datetime_start=start,
                datetime_complete=start + datetime.timedelta(minutes=minutes),
                params={},
                distributions={},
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
