"""The paper's comparison harness on the smoke budget: the grid runs, resumes and tabulates."""

import json

import pytest
from conftest import finished_navigation3_runs, killed_at_evaluation, started_run

from benchmarks.attempts import cpu_model
from benchmarks.paper import PAPER_TABLE1, main
from benchmarks.paper_tables import short_name, table_methods
from sb3_hgat.provenance import provenance


@pytest.mark.slow
def test_the_smoke_table_1_runs_every_cell_resumes_a_killed_grid_and_writes_its_table(tmp_path, capsys):
    argv = ["--table", "1", "--budget", "smoke", "--seeds", "0", "--workers", "2"]
    argv += ["--results", str(tmp_path / "results"), "--runs", str(tmp_path)]
    main([*argv, "--methods", "hgatsac", "--tasks", "pursuit"])  # a grid killed after its first run
    first = (tmp_path / "results" / "paper_table1_smoke.md").read_text()
    assert "| MADDPG | not run (47.4) |" in first  # the whole table, the cells still to run marked
    capsys.readouterr()
    main(argv)
    assert "27 of 28 runs to go" in capsys.readouterr().out  # only the missing ones ran
    runs = sorted(p.name for p in (tmp_path / "results" / "paper_runs" / "smoke").iterdir())
    assert len(runs) == 28 and "maddpg-pursuit4-seed0.json" in runs and "ppo-line5-seed0.json" in runs
    run = json.loads((tmp_path / "results" / "paper_runs" / "smoke" / runs[0]).read_text())
    assert run["n_episodes"] == 4 and run["timesteps"] >= 600 and run["history"]
    table = (tmp_path / "results" / "paper_table1_smoke.md").read_text()
    assert "| MADDPG | " in table and "(53.9)" in table  # the paper's MADDPG pursuit figure beside ours
    assert "not run" not in table and "reference: scripted team / chase heuristic" in table
    assert (tmp_path / "results" / "paper_table1_smoke.png").is_file()
    assert f"on {cpu_model()} (28 runs)" in table  # the minutes say which CPU they are from


def test_the_wall_clock_names_each_cpu_with_its_runs_and_the_runs_that_predate_the_record():
    from benchmarks.paper_tables import machines

    runs = [{"cpus": ["Xeon A"]}, {"cpus": ["Xeon A"]}, {"cpus": ["Xeon A", "Xeon B"]}, {}]
    assert machines(runs) == "on Xeon A (2 runs); Xeon A + Xeon B (1 run); CPU not recorded (1 run)"


@pytest.mark.slow
def test_table_3_is_the_curriculum_against_scratch(tmp_path):
    argv = ["--table", "3", "--budget", "smoke", "--seeds", "0", "--workers", "1"]
    main([*argv, "--results", str(tmp_path / "results"), "--runs", str(tmp_path)])
    table = (tmp_path / "results" / "paper_table3_smoke.md").read_text()
    for row in ("curriculum, stage N = 5", "curriculum, stage N = 10", "from scratch N = 10, same budget"):
        assert row in table
    assert (tmp_path / "results" / "paper_table3_smoke.png").is_file()


def test_a_curriculum_curve_counts_each_stage_after_the_ones_before():
    from benchmarks.paper_tables import stitched_history

    stages = [
        {"timesteps": 450, "history": [{"timesteps": 300, "success_rate": 0.1}]},
        {"timesteps": 460, "history": [{"timesteps": 300, "success_rate": 0.2}, {"timesteps": 460}]},
    ]
    assert [h["timesteps"] for h in stitched_history(stages)] == [300, 750, 910]
    assert stitched_history(stages)[1]["success_rate"] == 0.2


def test_the_checkpoint_chosen_on_validation_games_is_the_best_scoring_one_and_is_kept(tmp_path, monkeypatch):
    import dataclasses

    import yaml

    import sb3_hgat.evaluation as evaluation
    from sb3_hgat.cli import main as sb3_hgat_main
    from sb3_hgat.experiment import choose_checkpoint as select

    tiny = {"n_envs": 2, "eval_episodes": 4, "algorithm": {"learning_starts": 100, "batch_size": 32}}
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(tiny))
    out = tmp_path / "run"
    argv = ["train", "--timesteps", "800", "--eval-freq", "400", "--hyperparams", str(tmp_path / "tiny.yaml")]
    assert sb3_hgat_main([*argv, "--out", str(out), "--no-progress-bar"]) == 0
    real = evaluation.evaluate

    def scored_by_age(model, env, n_episodes=100, **kwargs):  # the older checkpoint validates better
        result = real(model, env, n_episodes, **kwargs)
        return dataclasses.replace(result, success_rate=0.9 if model.num_timesteps < 500 else 0.4)

    monkeypatch.setattr(evaluation, "evaluate", scored_by_age)
    (out / "selection.json").unlink()  # train chose already, on real scores: choose again on these
    chosen = select(out, last=2, episodes=4, test_episodes=4)
    assert chosen["checkpoint"] == "model_396_steps.zip"
    assert [v["timesteps"] for v in chosen["validation"]] == [396, 792]
    monkeypatch.setattr(evaluation, "evaluate", None)  # a second call reads selection.json, evaluates nothing
    assert select(out)["checkpoint"] == chosen["checkpoint"]


@pytest.fixture
def budget_900(monkeypatch):
    """The smoke budget with 900 agent-steps: evaluations (and checkpoints) at 300 and 600 before the end."""
    import benchmarks.paper as paper

    smoke = paper.budget_overrides
    monkeypatch.setattr(paper, "budget_overrides", lambda *args: {**smoke(*args), "timesteps": 900})


@pytest.mark.slow
def test_a_cell_killed_mid_run_goes_on_from_its_checkpoint_to_the_same_budget(tmp_path, monkeypatch, budget_900):
    from benchmarks.paper import run_cell
    from sb3_hgat import HGATSAC

    job = ("hgatsac", "navigation", 3, 0, "smoke", "train")
    run_cell(job, tmp_path / "unbroken", tmp_path / "unbroken")
    with monkeypatch.context() as kill:
        killed_at_evaluation(kill, kill_at=2)
        with pytest.raises(KeyboardInterrupt):
            run_cell(job, tmp_path / "results", tmp_path)
    out = tmp_path / "paper" / "smoke" / "hgatsac-navigation3-seed0"
    assert sorted(p.name for p in (out / "checkpoints").glob("*.zip")) == ["model_300_steps.zip", "model_600_steps.zip"]
    assert not (tmp_path / "results" / "paper_runs").exists()  # nothing filed for the killed run
    run_cell(job, tmp_path / "results", tmp_path)
    name = "paper_runs/smoke/hgatsac-navigation3-seed0.json"
    run, unbroken = (json.loads((tmp_path / folder / name).read_text()) for folder in ("results", "unbroken"))
    assert run["timesteps"] == HGATSAC.load(out / "model.zip").num_timesteps == unbroken["timesteps"] == 900
    assert [h["timesteps"] for h in run["history"]] == [h["timesteps"] for h in unbroken["history"]]
    assert len((out / "attempts.jsonl").read_text().splitlines()) == 2 and run["minutes"] > 0
    assert run["cpus"] == [cpu_model()]  # both attempts ran here: one CPU, named once


def test_a_curriculum_killed_in_its_second_stage_keeps_the_first(tmp_path, monkeypatch, budget_900):
    from benchmarks.paper import run_cell

    job = ("hgatsac", "line", 10, 0, "smoke", "curriculum")
    with monkeypatch.context() as kill:
        killed_at_evaluation(kill, kill_at=2)  # each stage of 450 agent-steps evaluates at 300
        with pytest.raises(KeyboardInterrupt):
            run_cell(job, tmp_path / "results", tmp_path)
    out = tmp_path / "paper" / "smoke" / "hgatsac-line10-seed0-curriculum"
    first = (out / "stage-5" / "evaluation.json").stat().st_mtime
    assert [p.name for p in (out / "stage-10" / "checkpoints").glob("*.zip")] == ["model_300_steps.zip"]
    run_cell(job, tmp_path / "results", tmp_path)
    assert (out / "stage-5" / "evaluation.json").stat().st_mtime == first  # not trained again
    report = json.loads((tmp_path / "results" / "paper_runs" / "smoke" / f"{out.name}.json").read_text())
    # 450 agent-steps in whole VecEnv steps: 45 of 10 agent-steps, then 23 of 20, as an unbroken run
    assert [(s["stage"], s["timesteps"]) for s in report["curriculum"]["stages"]] == [(5, 450), (10, 460)]
    assert "scratch" not in report["curriculum"]  # Table 3's from-scratch run is a cell of its own
    assert all(stage["history"] for stage in report["curriculum"]["stages"])  # for Table 3's curves


def test_laptop_and_paper_budgets_give_every_team_size_the_same_episodes():
    from benchmarks.paper import cell_config
    from sb3_hgat.experiment import task_defaults

    def timesteps(task, n_agents, budget="laptop"):
        return cell_config("hgatsac", task, n_agents, 0, budget)["timesteps"]

    assert timesteps("navigation", 3) == task_defaults("navigation")["timesteps"] == 450_000  # the recipe's
    assert [timesteps("navigation", n) for n in (7, 11, 15)] == [1_050_000, 1_650_000, 2_250_000]
    assert timesteps("line", 10) == 2 * timesteps("line", 5) == 4_000_000
    assert timesteps("navigation", 7, "paper") == 50_000 * 25 * 7


def test_the_tables_give_every_method_the_shared_settings_not_hgatsacs_own_defaults():
    from benchmarks.paper import METHODS, TABLE_CELLS, cell_config, curriculum_stage_config
    from sb3_hgat.experiment import ALGORITHM_DEFAULTS, load_hyperparams

    shared_train_freq = ALGORITHM_DEFAULTS["sac"]["train_freq"]

    assert load_hyperparams(None)["algorithm"]["train_freq"] == 2  # the main job's: half the updates
    assert load_hyperparams(None, "polygon")["algorithm"]["train_freq"] == 2
    assert load_hyperparams(None, "pursuit")["algorithm"]["train_freq"] == shared_train_freq
    for budget in ("laptop", "paper"):
        for algo in set(METHODS) - {"ppo"}:
            for task, n_agents in TABLE_CELLS[1] + TABLE_CELLS[2]:  # every cell of Tables 1-2
                algorithm = cell_config(algo, task, n_agents, 0, budget)["algorithm"]
                assert algorithm["train_freq"] == shared_train_freq == 1, (algo, task, budget)
        # Table 3: line 10 from scratch and the curriculum's first stage at 5 agents
        assert cell_config("hgatsac", "line", 10, 0, budget)["algorithm"]["train_freq"] == 1
        assert curriculum_stage_config(0, budget)["algorithm"]["train_freq"] == 1


def test_main_job_runs_become_laptop_cells_only_when_their_settings_are_the_cells(tmp_path, capsys):
    import yaml

    from benchmarks.paper import adopt_main_jobs, cell_config, laptop_cell_settings

    def finished_run(folder, task, n_agents, settings, recorded=True):
        folder.mkdir(parents=True)
        (folder / "hyperparams.yaml").write_text(yaml.safe_dump(settings))
        evaluation = {"task": task, "n_agents": n_agents, "success_rate": 0.5}
        if recorded:  # what train_once writes today: its settings and where it comes from
            evaluation.update(settings=settings, provenance=provenance())
        (folder / "evaluation.json").write_text(json.dumps(evaluation))
        (folder / "wall_clock.json").write_text(json.dumps({"command_seconds": 60.0}))

    def adopted_cell(name, folder, task, n_agents, seed, **extra):
        path = cells / f"{name}.json"
        record = {"task": task, "n_agents": n_agents, "seed": seed, "adopted_from": str(folder), **extra}
        path.write_text(json.dumps(record))
        return path

    runs = tmp_path / "runs"
    recipe = {**cell_config("hgatsac", "navigation", 3, 0, "laptop"), "save_replay_buffer": True}
    finished_run(runs / "main_job_navigation3" / "seed0", "navigation", 3, recipe)
    # the cell's settings, but from before runs recorded their commit: its code is not known
    unrecorded = {**cell_config("hgatsac", "navigation", 3, 1, "laptop"), "save_replay_buffer": True}
    finished_run(runs / "main_job_navigation3" / "seed1", "navigation", 3, unrecorded, recorded=False)
    longer = {**cell_config("hgatsac", "navigation", 7, 0, "laptop"), "timesteps": 1_500_000}
    finished_run(runs / "main_job_navigation7_long" / "seed0", "navigation", 7, longer)
    shorter = {**cell_config("hgatsac", "polygon", 4, 2, "laptop"), "timesteps": 200_000}
    finished_run(runs / "main_job_polygon4" / "seed2", "polygon", 4, shorter)
    cells = tmp_path / "results" / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    # adopted before cells kept their settings, from a run of another budget: stale
    stale = adopted_cell("hgatsac-navigation7-seed0", runs / "main_job_navigation7_long" / "seed0", "navigation", 7, 0)
    # its run is being run again: the record stays until a finished run replaces it
    (runs / "main_job_pursuit4" / "seed1").mkdir(parents=True)
    again = adopted_cell("hgatsac-pursuit4-seed1", runs / "main_job_pursuit4" / "seed1", "pursuit", 4, 1)
    # its run folder stayed on the machine that trained it
    elsewhere = adopted_cell("hgatsac-line5-seed0", runs / "main_job_line5" / "seed0", "line", 5, 0)
    # the cell's own settings are the cell's, though its folder now holds a run of another budget
    kept = adopted_cell(
        "hgatsac-polygon4-seed2",
        runs / "main_job_polygon4" / "seed2",
        "polygon",
        4,
        2,
        settings=laptop_cell_settings("polygon", 4, 2),
    )
    # the cell's own settings are no longer the cell's (the recipe changed since)
    outdated_settings = {**laptop_cell_settings("line", 5, 1), "timesteps": 1}
    outdated = adopted_cell(
        "hgatsac-line5-seed1", runs / "main_job_line5" / "seed1", "line", 5, 1, settings=outdated_settings
    )
    assert adopt_main_jobs(tmp_path / "results", runs) == ["hgatsac-navigation3-seed0"]
    assert "main_job_navigation3/seed1 records no commit and settings" in capsys.readouterr().out
    adopted = json.loads((cells / "hgatsac-navigation3-seed0.json").read_text())
    assert adopted["minutes"] == 1.0 and adopted["settings"] == laptop_cell_settings("navigation", 3, 0)
    assert not stale.exists() and not outdated.exists()
    assert again.exists() and elsewhere.exists() and kept.exists()
    assert "timesteps" in adopted["settings"] and "save_replay_buffer" not in adopted["settings"]


def test_line5_main_job_runs_become_table3_first_stages_only_when_their_settings_are_the_stages(tmp_path):
    import yaml

    from benchmarks.paper import adopt_curriculum_stages, curriculum_stage_config

    def finished_run(folder, settings):
        folder.mkdir(parents=True)
        (folder / "hyperparams.yaml").write_text(yaml.safe_dump(settings))
        (folder / "model.zip").write_bytes(b"weights")
        (folder / "evaluation.json").write_text(json.dumps({"task": "line", "n_agents": 5, "success_rate": 1.0}))
        (folder / "wall_clock.json").write_text(json.dumps({"command_seconds": 120.0}))

    runs = tmp_path / "runs"
    assert curriculum_stage_config(0, "laptop")["n_agents"] == 5
    recipe = {**curriculum_stage_config(0, "laptop"), "save_replay_buffer": True}  # how it is kept: not compared
    finished_run(runs / "main_job_line5" / "seed0", recipe)
    finished_run(runs / "main_job_line5" / "seed1", {**curriculum_stage_config(1, "laptop"), "timesteps": 1_000})
    finished_run(runs / "main_job_line5" / "seed2", curriculum_stage_config(2, "laptop"))
    begun = runs / "paper" / "laptop" / "hgatsac-line10-seed2-curriculum" / "stage-5" / "checkpoints"
    begun.mkdir(parents=True)
    (begun / "model_1000_steps.zip").write_bytes(b"its own")

    assert adopt_curriculum_stages(runs) == ["hgatsac-line10-seed0-curriculum/stage-5"]
    stage = runs / "paper" / "laptop" / "hgatsac-line10-seed0-curriculum" / "stage-5"
    assert (stage / "model.zip").read_bytes() == b"weights" and (stage / "evaluation.json").is_file()
    assert json.loads((stage / "adopted.json").read_text()) == {
        "adopted_from": str(runs / "main_job_line5" / "seed0"),
        "minutes": 2.0,
        "cpus": [],  # its wall-clock predates the record of CPUs
    }
    assert not (begun.parent / "evaluation.json").exists()
    assert adopt_curriculum_stages(runs) == []  # once only


def test_a_table_built_from_some_seeds_keeps_the_finished_runs_of_the_others(tmp_path):
    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    for seed, success in ((0, 0.5), (1, 0.7)):
        run = {"success_rate": success, "mel": 12.0, "mean_return": 1.0, "minutes": 10.0, "history": [], "seed": seed}
        run.update(settings={}, provenance=provenance())
        (cells / f"sac-navigation3-seed{seed}.json").write_text(json.dumps(run))
    main(["--table", "1", "--seeds", "0", "--aggregate-only", "--results", str(tmp_path)])
    table = (tmp_path / "paper_table1.md").read_text()
    assert "| SAC (SB3, shared) | 60.0 ± 14.1 / 12.0 ± 0.0 (–) |" in table and "seeds 0, 1;" in table


def test_a_table_gives_each_cells_return_and_near_misses_which_tell_methods_apart_at_s_0(tmp_path):
    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    runs = {
        "maac-navigation11-seed0": (-48.0, {"0.1": 0.0, "0.2": 0.0}),
        "hgatsac-navigation11-seed0": (-32.0, {"0.1": 0.0, "0.2": 0.02}),
        "hgatsac-navigation11-seed1": (-34.0, {"0.1": 0.0, "0.2": 0.04}),
        "maddpg-navigation11-seed0": (-60.0, {}),  # a run from before near misses were measured
    }
    for name, (ret, within) in runs.items():
        run = {"success_rate": 0.0, "mel": float("nan"), "mean_return": ret, "within": within, "minutes": 1.0}
        run.update(seed=int(name[-1]), history=[], settings={}, provenance=provenance())
        (cells / f"{name}.json").write_text(json.dumps(run))
    argv = ["--table", "2", "--tasks", "navigation11", "--methods", "maddpg", "maac", "hgatsac", "dgn"]
    main([*argv, "--seeds", "0", "1", "--aggregate-only", "--results", str(tmp_path)])
    table = (tmp_path / "paper_table2.md").read_text()
    returns = table[table.index("Return (the agents' mean reward") : table.index("Minutes a run")].splitlines()
    row = {line.split(" | ")[0][2:]: line.split(" | ")[3] for line in returns if line.startswith("| ")}
    assert row["HGATSAC (MAHGAC)"] == "-33.0 ± 1.4 / 3.0 ± 1.4"  # navigation N = 11, the third column
    assert row["MAAC"] == "-48.0 / 0.0 [1 of 2 seeds]"  # one seed: no spread
    assert row["MADDPG"] == "-60.0 [1 of 2 seeds]" and row["DGN"] == "not run"


def test_a_table_gives_each_rows_minutes_a_run_and_marks_a_cell_whose_runs_ran_on_different_cpus(tmp_path):
    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    runs = {  # the tuned DGN costs three times the shared settings' DGN: the table must say so
        "dgn-navigation3-seed0": (14.0, "AMD EPYC"),
        "dgn-navigation3-seed1": (16.0, "Intel Xeon"),
        "tuned_dgn-navigation3-seed0": (42.0, "AMD EPYC"),
        "tuned_dgn-navigation3-seed1": (48.0, "AMD EPYC"),
    }
    for name, (minutes, cpu) in runs.items():
        run = {"success_rate": 0.5, "mel": 12.0, "mean_return": 1.0, "minutes": minutes, "cpus": [cpu]}
        run.update(seed=int(name[-1]), history=[], settings={}, provenance=provenance())
        (cells / f"{name}.json").write_text(json.dumps(run))
    main(["--table", "1", "--tasks", "navigation", "--seeds", "0", "1", "--aggregate-only", "--results", str(tmp_path)])
    table = (tmp_path / "paper_table1.md").read_text()
    minutes = table[table.index("Minutes a run") :].splitlines()
    row = {line.split(" | ")[0][2:]: line.split(" | ")[1].rstrip(" |") for line in minutes if line.startswith("| ")}
    assert row["DGN (tuned)"] == "45.0 ± 4.2"
    assert row["DGN"] == "15.0 ± 1.4 *"  # one seed on each CPU: the spread is not the method's
    assert row["MAAC"] == "not run"


def test_a_table_names_the_commits_its_runs_ran_on_with_how_many_each(tmp_path):
    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    recorded = provenance()
    older_mpe2 = recorded["versions"] | {"mpe2": "0"}
    code = {  # two seeds on one commit, one on another from a changed checkout, one from before the record
        "maac-navigation3-seed0": dict(recorded, commit="a" * 40, dirty=False),
        "maac-navigation3-seed1": dict(recorded, commit="a" * 40, dirty=False),
        "dgn-navigation3-seed0": dict(recorded, commit="b" * 40, dirty=True, versions=older_mpe2),
        "dgn-navigation3-seed1": None,  # not shown beside a run of known code: not counted
        "g2anet-navigation3-seed0": None,
    }
    for name, made_by in code.items():
        run = {"success_rate": 0.5, "mel": 12.0, "mean_return": 1.0, "minutes": 10.0, "seed": int(name[-1])}
        run |= {"history": []} | ({} if made_by is None else {"settings": {}, "provenance": made_by})
        (cells / f"{name}.json").write_text(json.dumps(run))
    main(["--table", "1", "--tasks", "navigation", "--seeds", "0", "1", "--aggregate-only", "--results", str(tmp_path)])
    table = (tmp_path / "paper_table1.md").read_text()
    line = next(line for line in table.splitlines() if line.startswith("Code: "))
    expected = "Code: aaaaaaa (2 runs); bbbbbbb with uncommitted changes (1 run); not recorded (†) (1 run)."
    assert line.startswith(expected)
    assert "With uncommitted changes: the checkout differed from its commit" in line
    packages = next(line for line in table.splitlines() if line.startswith("Packages"))
    today = recorded["versions"]["mpe2"]
    assert packages.startswith(f"Packages whose versions differ between the runs: mpe2 {today} (2 runs) / 0 (1 run) (")


def test_a_cell_whose_runs_recorded_different_settings_is_marked_not_like_for_like(tmp_path):
    from benchmarks.paper_tables import UNEQUAL_NOTE

    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    rates = {"maac-navigation3-seed0": 1e-3, "maac-navigation3-seed1": 3e-4, "dgn-navigation3-seed0": 1e-3}
    rates["dgn-navigation3-seed1"] = 1e-3
    for name, rate in rates.items():
        seed = int(name[-1])
        run = {"success_rate": 0.5, "mel": 12.0, "mean_return": 1.0, "minutes": 10.0, "seed": seed, "history": []}
        run |= {"settings": {"seed": seed, "algorithm": {"learning_rate": rate}}, "provenance": provenance()}
        (cells / f"{name}.json").write_text(json.dumps(run))
    main(["--table", "1", "--tasks", "navigation", "--seeds", "0", "1", "--aggregate-only", "--results", str(tmp_path)])
    table = (tmp_path / "paper_table1.md").read_text()
    row: dict[str, str] = {}
    for line in table.splitlines():  # the S% table's rows ("ours (the paper's)"), the first of each method's
        if line.startswith("| "):
            row.setdefault(line.split(" | ")[0][2:], line.split(" | ")[1])
    assert row["MAAC"].split(" (")[0].endswith(" ≠") and "≠" not in row["DGN"]  # the seed alone differs in DGN's
    assert UNEQUAL_NOTE in table


def test_runs_that_differ_only_in_how_they_are_checkpointed_are_like_for_like():
    from benchmarks.paper_tables import settings_agree

    def run(seed: int, **experiment) -> dict:
        config = {"lr": 5e-5, "save_folder": f"runs/seed{seed}", "checkpoint_interval": 0, **experiment}
        return {"settings": {"seed": seed, "benchmarl": {"experiment": config}}, "provenance": provenance()}

    resumed = {"checkpoint_interval": 30000, "keep_checkpoints_num": 2, "restore_file": "runs/seed1/checkpoint.pt"}
    assert settings_agree([run(0), run(1, **resumed)])  # BenchMARL's checkpoints change what is saved only
    assert not settings_agree([run(0), run(1, lr=1e-4)])


def test_the_table_explains_the_mark_of_runs_that_predate_the_record_only_where_a_cell_carries_it(tmp_path):
    from benchmarks.paper_tables import LEGACY_NOTE

    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    argv = ["--table", "1", "--tasks", "navigation", "--seeds", "0", "--aggregate-only", "--results", str(tmp_path)]
    run = {"success_rate": 0.5, "mel": 12.0, "mean_return": 1.0, "minutes": 10.0, "seed": 0, "history": []}
    recorded = run | {"settings": {"seed": 0}, "provenance": provenance()}
    (cells / "maac-navigation3-seed0.json").write_text(json.dumps(recorded))
    main(argv)
    assert "†" not in (tmp_path / "paper_table1.md").read_text()  # every cell's runs record their code
    (cells / "dgn-navigation3-seed0.json").write_text(json.dumps(run))  # a run from before the record
    main(argv)
    table = (tmp_path / "paper_table1.md").read_text()
    assert "| DGN | 50.0 / 12.0 † (79.1)" in table and LEGACY_NOTE in table


def test_the_plan_lists_the_runs_to_go_with_their_expected_minutes_and_runs_nothing(tmp_path, capsys):
    folder = tmp_path / "results" / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    siblings = {"maddpg-line5-seed0": (20.0, cpu_model()), "maddpg-line5-seed2": (50.0, "another CPU")}
    siblings["ppo-line5-seed0"] = (30.0, "another CPU")
    siblings |= {"ppo-polygon4-seed0": (10.0, "another CPU"), "dgn-polygon4-seed0": (40.0, "another CPU")}
    recorded = {"settings": {}, "provenance": provenance()}
    for name, (minutes, cpu) in siblings.items():
        run = {"seed": int(name[-1]), "minutes": minutes, "cpus": [cpu]} | recorded
        (folder / f"{name}.json").write_text(json.dumps(run))
    argv = ["--table", "1", "--tasks", "line", "--methods", "maddpg", "ppo", "dgn", "sac", "--seeds", "0", "1", "2"]
    main([*argv, "--plan", "--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert "9 of 12 runs to go" in out and "again" not in out
    assert "maddpg-line5-seed1: 20 min" in out  # this CPU's sibling, not the other CPU's 50
    assert "ppo-line5-seed2: 30 min" in out  # any CPU's sibling where none ran here
    assert "dgn-line5-seed0: ~120 min" in out  # PPO's 30 on line, times DGN / PPO on polygon (40 / 10)
    assert "sac-line5-seed0: ? min" in out  # no SAC run anywhere to scale from
    assert "the 6 with an estimate about 440 min of one core (220 min on 2 workers)" in out
    assert sorted(p.name for p in folder.iterdir()) == sorted(f"{name}.json" for name in siblings)
    assert not (tmp_path / "runs").exists() and not (tmp_path / "results" / "paper_table1.md").exists()


def test_a_run_of_unknown_code_is_run_again_and_its_siblings_of_todays_code_estimate_the_new_run(tmp_path, capsys):
    folder = tmp_path / "results" / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    legacy = {"seed": 0, "minutes": 25.0, "cpus": [cpu_model()], "success_rate": 0.5}  # no commit, no settings
    (folder / "sac-line5-seed0.json").write_text(json.dumps(legacy))
    today = {"seed": 1, "minutes": 30.0, "cpus": [cpu_model()], "settings": {}, "provenance": provenance()}
    (folder / "sac-line5-seed1.json").write_text(json.dumps(today))
    argv = ["--table", "1", "--tasks", "line", "--methods", "sac", "--seeds", "0", "1", "--plan"]
    main([*argv, "--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert "1 of 2 runs to go (1 of them again: their JSONs record no commit and settings)" in out
    assert "sac-line5-seed0: 30 min" in out and "sac-line5-seed1" not in out  # today's sibling, not the legacy 25
    assert json.loads((folder / "sac-line5-seed0.json").read_text()) == legacy  # kept until its new run replaces it


def test_older_codes_runs_estimate_a_cell_only_where_it_has_no_run_of_todays_code(tmp_path, capsys):
    folder = tmp_path / "results" / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    here, today = cpu_model(), {"settings": {}, "provenance": provenance()}
    runs = {
        "maac-line5-seed0": {"minutes": 60.0, "cpus": [here]},  # older code on this CPU
        "maac-line5-seed1": {"minutes": 20.0, "cpus": ["another CPU"]} | today,
        "dgn-line5-seed0": {"minutes": 45.0, "cpus": [here]},  # older code only: it still estimates
    }
    for name, run in runs.items():
        (folder / f"{name}.json").write_text(json.dumps({"seed": int(name[-1])} | run))
    argv = ["--table", "1", "--tasks", "line", "--methods", "maac", "dgn", "--seeds", "0", "1", "2", "--plan"]
    main([*argv, "--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert "maac-line5-seed0: 20 min" in out and "maac-line5-seed2: 20 min" in out  # not 60, nor their mean 40
    assert "dgn-line5-seed1: 45 min" in out


def test_tasks_pick_a_task_or_one_team_size_and_an_unknown_name_is_refused(tmp_path, capsys):
    argv = ["--table", "2", "--methods", "sac", "--plan", "--results", str(tmp_path)]
    main([*argv, "--tasks", "navigation7", "navigation15"])
    out = capsys.readouterr().out
    assert "6 of 6 runs to go" in out and "sac-navigation7-seed0" in out and "navigation11" not in out
    main([*argv, "--tasks", "navigation"])
    assert "12 of 12 runs to go" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main([*argv, "--tasks", "navigation9"])
    assert "table 2 has no cell 'navigation9'" in capsys.readouterr().err


def test_each_method_has_one_colour_in_every_panel_and_the_legend_names_it(tmp_path):
    import matplotlib.pyplot as plt

    from benchmarks.paper import METHODS
    from benchmarks.paper_tables import plot

    folder = tmp_path / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    history = [{"timesteps": t, "success_rate": 0.5, "mean_return": -1.0} for t in (100, 200)]
    for name in ("maddpg-line5-seed0", "hgatsac-line5-seed0", "hgatsac-pursuit4-seed0"):  # pursuit: HGATSAC alone
        (folder / f"{name}.json").write_text(json.dumps({"seed": 0, "history": history}))
    figure = plot(1, list(METHODS), [0], "laptop", None, tmp_path)
    colours = {}
    for axis in figure.axes:
        for line in axis.get_lines():
            colours.setdefault(line.get_label(), set()).add(line.get_color())
    markers = {"paper's MAHGAC", "scripted reference"}
    assert set(colours) == {"MADDPG", "HGATSAC (MAHGAC)"} | markers
    assert all(len(c) == 1 for c in colours.values()) and colours["MADDPG"] != colours["HGATSAC (MAHGAC)"]
    legend = [t.get_text() for t in figure.legends[0].get_texts()]
    assert legend[:2] == ["MADDPG", "HGATSAC (MAHGAC)"] and set(legend[2:]) == markers
    paper_lines = [line for line in figure.axes[0].get_lines() if line.get_label() == "paper's MAHGAC"]
    assert [line.get_ydata()[0] for line in paper_lines] == [PAPER_TABLE1["hgatsac"][0][0]]  # navigation 3's
    plt.close(figure)


def test_the_glance_figure_has_a_dot_per_seed_and_the_papers_figure(tmp_path):
    import matplotlib.pyplot as plt

    from benchmarks.paper_tables import glance

    folder = tmp_path / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    for seed, success in enumerate((0.5, 0.7)):
        run = {"seed": seed, "algo": "maac", "task": "line", "n_agents": 5, "success_rate": success}
        (folder / f"maac-line5-seed{seed}.json").write_text(json.dumps(run))
    figure = glance(["maac", "hgatsac"], "laptop", tmp_path)
    line_panel = figure.axes[1]
    dots = [c for c in line_panel.collections if len(c.get_offsets()) == 2]
    assert [tuple(xy) for xy in dots[0].get_offsets()] == [(50.0, 0.0), (70.0, 0.0)]
    crosses = [tuple(c.get_offsets()[0]) for c in line_panel.collections if len(c.get_offsets()) == 1]
    assert (PAPER_TABLE1["maac"][1][0], 0.0) in crosses and (PAPER_TABLE1["hgatsac"][1][0], 1.0) in crosses
    assert (tmp_path / "paper_glance.png").is_file()
    plt.close(figure)


def test_tuned_rows_are_table_1s_and_a_leader_is_named_without_nested_parentheses():
    runs = {"tuned_maddpg-navigation3-seed0": {}, "benchmarl_mappo-navigation3-seed0": {}}
    assert table_methods(runs, 1)[-2:] == ["benchmarl_mappo", "tuned_maddpg"]
    assert "tuned_maddpg" not in table_methods(runs, 2)  # tuned on Table 1's cell, not across team sizes
    assert "benchmarl_mappo" in table_methods(runs, 2)
    assert [short_name(m) for m in ("maddpg", "sac", "tuned_maddpg", "benchmarl_mappo")] == [
        "MADDPG",
        "SAC",
        "MADDPG, tuned",
        "MAPPO, BenchMARL",
    ]


def test_the_glance_marks_a_tie_of_baselines_where_any_of_the_tied_cells_predates_the_record(tmp_path):
    from benchmarks.paper_tables import glance_markdown

    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    for name in ("maddpg-line5", "maac-line5", "hgatsac-line5"):
        for seed in (0, 1, 2):
            run = {"success_rate": 0.9 if name.startswith("hgatsac") else 0.0, "mel": 11.0, "minutes": 1.0}
            run.update(seed=seed, mean_return=-5.0, history=[])
            if name != "maac-line5":  # MAAC's runs predate the record of commit and settings
                run.update(settings={}, provenance=provenance())
            (cells / f"{name}-seed{seed}.json").write_text(json.dumps(run))
    (row,) = [line for line in glance_markdown("laptop", tmp_path).splitlines() if line.startswith("| line, 5 |")]
    assert "| 0.0 ± 0.0 (all) † |" in row  # MADDPG's cell is today's, but the tie is also MAAC's


def test_a_tie_of_baselines_shows_the_figure_of_the_tied_cell_with_the_most_seeds(tmp_path):
    from benchmarks.paper_tables import glance_markdown

    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    ran = {"g2anet-line5": (0,), "maac-line5": (0, 1, 2), "hgatsac-line5": (0, 1, 2), "maddpg-line5": (0, 1, 2)}
    for name, seeds in ran.items():
        for seed in seeds:
            run = {
                "success_rate": 0.0 if name.startswith("maddpg") else 1.0,
                "mel": 11.0,
                "minutes": 1.0,
                "seed": seed,
                "mean_return": -5.0,
            }
            run.update(history=[], settings={}, provenance=provenance())
            (cells / f"{name}-seed{seed}.json").write_text(json.dumps(run))
    (row,) = [line for line in glance_markdown("laptop", tmp_path).splitlines() if line.startswith("| line, 5 |")]
    assert "| 100.0 ± 0.0 (MAAC, G2ANet) |" in row  # MAAC's three seeds, not G2ANet's one


def test_a_plan_at_the_paper_budget_scales_the_laptop_runs_by_agent_steps_as_a_guess(tmp_path, capsys):
    folder = tmp_path / "results" / "paper_runs" / "laptop"
    folder.mkdir(parents=True)
    run = {"seed": 0, "minutes": 6.0, "cpus": [cpu_model()], "settings": {}, "provenance": provenance()}
    (folder / "maddpg-navigation3-seed0.json").write_text(json.dumps(run))
    argv = ["--table", "1", "--budget", "paper", "--tasks", "navigation3", "--methods", "maddpg", "sac", "--seeds", "0"]
    main([*argv, "--plan", "--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")])
    out = capsys.readouterr().out
    assert "maddpg-navigation3-seed0: ≈50 min" in out  # 6 min x 3.75M / 450k agent-steps
    assert "sac-navigation3-seed0: ? min" in out and "≈ from the method's laptop run" in out


def test_a_plan_at_the_paper_budget_guesses_from_a_laptop_run_by_what_another_method_took_at_both(tmp_path, capsys):
    results = tmp_path / "results"
    finished_navigation3_runs(results, [("laptop", "maddpg", 6.0), ("laptop", "ppo", 2.0), ("paper", "ppo", 16.0)])
    argv = ["--table", "1", "--budget", "paper", "--tasks", "navigation3", "--methods", "maddpg", "--seeds", "0"]
    main([*argv, "--plan", "--results", str(results), "--runs", str(tmp_path / "runs")])
    assert "maddpg-navigation3-seed0: ≈48 min" in capsys.readouterr().out  # 6 min x PPO's 16 / 2: a guess


def test_a_started_run_is_planned_at_the_pace_it_kept(tmp_path, capsys):
    started_run(tmp_path / "runs" / "paper" / "laptop" / "maddpg-navigation3-seed0", 100_000, 450_000, 10.0)
    argv = ["--table", "1", "--tasks", "navigation3", "--methods", "maddpg", "--seeds", "0", "--plan"]
    main([*argv, "--results", str(tmp_path / "results"), "--runs", str(tmp_path / "runs")])
    assert "maddpg-navigation3-seed0: 35 min to go, at its own pace (100000 of 450000 agent-steps done)" in (
        capsys.readouterr().out  # 10 min for 100k agent-steps, 350k to go; no finished run to go by
    )


def test_table_3_shows_only_the_seeds_of_known_code_where_a_row_has_any_and_the_glance_says_how_many(tmp_path):
    cells = tmp_path / "paper_runs" / "laptop"
    cells.mkdir(parents=True)
    stage = {"success_rate": 1.0, "mel": 10.0, "mean_return": 1.0, "timesteps": 100, "history": []}
    for seed, recorded in ((0, True), (1, False), (2, False)):  # seeds 1-2 from before the record
        made_by = {"settings": {}, "provenance": provenance()} if recorded else {}
        curriculum = {"stages": [stage, dict(stage, success_rate=0.9 if recorded else 0.5)]}
        run = {"curriculum": curriculum, "seed": seed, "minutes": 10.0, "history": []} | made_by
        (cells / f"hgatsac-line10-seed{seed}-curriculum.json").write_text(json.dumps(run))
        scratch = dict(stage, success_rate=0.2 if recorded else 0.6, seed=seed, minutes=10.0) | made_by
        (cells / f"hgatsac-line10-seed{seed}.json").write_text(json.dumps(scratch))
    main(["--table", "3", "--aggregate-only", "--results", str(tmp_path)])
    rows = {
        line.split(" | ")[0][2:]: line.split(" | ")[1:3]
        for line in (tmp_path / "paper_table3.md").read_text().splitlines()
        if line.startswith("| ")
    }
    assert rows["curriculum, stage N = 10"] == ["90", "90.0"]  # seed 0 alone, not mixed with seeds 1-2's 50
    assert rows["from scratch N = 10, same budget"] == ["20", "20.0"]
    glance = (tmp_path / "paper_glance.md").read_text()
    assert "| line, 5 → 10 (curriculum) | 90.0 [1 of 3 seeds] |" in glance
