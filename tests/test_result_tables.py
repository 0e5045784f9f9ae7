"""The result tables rebuild on a machine without the runs: what was measured elsewhere is kept."""

import json
import shutil

import pytest
import yaml

import benchmarks.ablations as ablations
import benchmarks.curriculum as curriculum
from sb3_hgat.cli import main as sb3_hgat_main

TINY = {
    "n_envs": 2,
    "timesteps": 600,
    "eval_episodes": 4,
    "eval_freq": 300,
    "algorithm": {"learning_starts": 100, "batch_size": 32, "buffer_size": 10_000},
}


def test_a_rebuild_replays_the_runs_here_and_keeps_the_committed_rows_of_runs_elsewhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(ablations, "RESULTS", tmp_path / "results")
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    out = tmp_path / "runs" / "here" / "seed0"
    argv = ["train", "--hyperparams", "tiny.yaml", "--out", str(out), "--no-progress-bar"]
    assert sb3_hgat_main(argv) == 0
    (out / "wall_clock.json").write_text(json.dumps({"command_seconds": 60.0}))
    kept = "| navigation N = 3 | trained elsewhere | defaults | 0, 1, 2 | 90 / 91 / 92 | **91.0 ± 0.8** | | | | | |"
    stale = "| navigation N = 3 | trained here | defaults | 0 | 7 | **7.0 ± 0.0** | | | | | |"
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "ablations.md").write_text("\n".join(["# old", "", kept, stale, ""]))
    monkeypatch.setattr(
        ablations,
        "ROWS",
        [
            ("navigation N = 3", "trained elsewhere", "elsewhere", "defaults"),
            ("navigation N = 3", "trained here", "here", "defaults"),
            ("navigation N = 3", "never trained", "nowhere", "defaults"),
        ],
    )
    ablations.main(["--episodes", "4"])
    table = (tmp_path / "results" / "ablations.md").read_text().splitlines()
    assert kept in table  # its runs are on another machine: the committed line stays
    assert stale not in table  # its runs are here: replayed
    replayed = next(line for line in table if "| trained here |" in line).split(" | ")
    assert replayed[3] == "0" and replayed[-2] == "600" and replayed[-1] == "1.0 |"  # one seed: no spread
    assert "| never trained | defaults | – | not run |" in "\n".join(table)


def test_a_row_with_some_seeds_here_takes_the_others_from_its_summary(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    results = tmp_path / "results"
    results.mkdir()
    monkeypatch.setattr(ablations, "RESULTS", results)
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    out = tmp_path / "runs" / "partly" / "seed0"
    argv = ["train", "--hyperparams", "tiny.yaml", "--out", str(out), "--no-progress-bar"]
    assert sb3_hgat_main(argv) == 0
    (out / "wall_clock.json").write_text(json.dumps({"command_seconds": 60.0}))
    (tmp_path / "runs" / "other_games").symlink_to(tmp_path / "runs" / "partly")
    elsewhere = {  # seed 1 ran on another machine: its summary holds it
        "seed": 1, "timesteps": 600, "n_episodes": 4, "success_rate": 0.5, "mean_return": -1.0,
        "within": {"0.1": 0.5, "0.2": 0.75}, "command_minutes": 2.0,
    }  # fmt: skip
    (results / "partly.json").write_text(json.dumps({"runs": [elsewhere]}))
    (results / "other_games.json").write_text(json.dumps({"runs": [{**elsewhere, "n_episodes": 100}]}))
    trained = "| navigation N = 3 | partly here, trained actor | defaults | 0, 1 | 1 / 2 | **1.5 ± 0.5** | | | | | |"
    other = "| navigation N = 3 | seed 1 on other games | defaults | 0, 1 | 3 / 4 | **3.5 ± 0.5** | | | | | |"
    (results / "ablations.md").write_text("\n".join(["# old", "", trained, other, ""]))
    monkeypatch.setattr(
        ablations,
        "ROWS",
        [
            ("navigation N = 3", "partly here", "partly", "defaults"),
            ("navigation N = 3", "partly here, trained actor", "partly", "defaults", "trained"),
            ("navigation N = 3", "seed 1 on other games", "other_games", "defaults"),
        ],
    )
    ablations.main(["--episodes", "4"])
    table = (results / "ablations.md").read_text().splitlines()
    row = next(line for line in table if "| partly here |" in line).split(" | ")
    here = ablations.evaluate_runs("partly", 4)[0]
    assert row[3] == "0, 1" and row[4] == f"{100 * here['success_rate']:.0f} / 50"
    assert row[7] == ablations.mean_std([here["within"]["0.2"], 0.75], 100)
    assert row[-1] == "1.5 ± 0.7 |"  # seed 0's minute here, seed 1's two from its summary
    # the summary holds the averaged actor's evaluation, or one on other games: the lines stay
    assert trained in table and other in table


def test_the_task_table_rebuilds_from_the_committed_summaries_alone(tmp_path, monkeypatch):
    import benchmarks.tasks as tasks

    monkeypatch.chdir(tmp_path)  # no runs/ here: the run folders stayed on the machine that trained them
    shutil.copy(tasks.RESULTS / "main_job_line5.json", tmp_path)
    monkeypatch.setattr(tasks, "RESULTS", tmp_path)
    tasks.main(["--names", "main_job_line5"])
    line = next(row for row in (tmp_path / "tasks.md").read_text().splitlines() if row.startswith("| line | 5 |"))
    assert "| 100 / 98 / 100 | **99.3 ± 1.2** | 100 / 99 / 100: **99.7 ± 0.6** |" in line


@pytest.mark.slow
def test_the_committed_task_table_is_what_its_command_builds_from_the_committed_summaries(tmp_path, monkeypatch):
    import benchmarks.tasks as tasks

    monkeypatch.chdir(tmp_path)  # no runs/: the table must not need the run folders
    for name in tasks.TABLE:
        shutil.copy(tasks.RESULTS / f"{name}.json", tmp_path)
    committed = (tasks.RESULTS / "tasks.md").read_text()
    monkeypatch.setattr(tasks, "RESULTS", tmp_path)
    tasks.main([])  # `python -m benchmarks.tasks`
    assert (tmp_path / "tasks.md").read_text() == committed


def test_the_train_throughput_table_keeps_other_machines_sections(tmp_path, monkeypatch):
    import benchmarks.throughput as throughput

    monkeypatch.setattr(throughput, "RESULTS", tmp_path)
    monkeypatch.setattr(throughput, "train_table", lambda steps, threads, device: f"| table of {steps} steps |")
    for machine, steps in [("Xeon, 2 cores", 20), ("EPYC, 2 cores", 20), ("Xeon, 2 cores", 30)]:
        monkeypatch.setattr(throughput, "device_name", lambda device, machine=machine: machine)
        throughput.write_train(steps, [1], "cpu")
    text = (tmp_path / "train_throughput.md").read_text()
    assert text.startswith(throughput.TRAIN_HEADER)
    assert text.count("## Xeon, 2 cores") == 1 and text.count("## EPYC, 2 cores") == 1
    assert "| table of 30 steps |" in text.split("## Xeon, 2 cores")[1] and text.count("| table of 20 steps |") == 1
    assert "| table of 20 steps |" in text.split("## EPYC, 2 cores")[1].split("## ")[0]


def test_the_train_benchmark_refuses_a_device_it_cannot_use_before_timing(tmp_path, monkeypatch, capsys):
    import torch

    import benchmarks.throughput as throughput

    monkeypatch.setattr(throughput, "RESULTS", tmp_path)
    monkeypatch.setattr(throughput, "train_table", lambda *args: pytest.fail("timed on a device it was not given"))
    refused = [("gpu0", "is no torch device")]
    if not torch.cuda.is_available():  # SB3 would put both models on the CPU, under the GPU's name
        refused.append(("cuda", "sees no CUDA device"))
    for device, message in refused:
        with pytest.raises(SystemExit) as exit_:
            throughput.main(["train", "--device", device])
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_the_run_split_times_each_part_inside_the_learn_loop_once():
    import benchmarks.throughput as throughput

    row = throughput.split_row("navigation", "hgatsac", steps=4, rounds=1)
    cells = [cell.strip() for cell in row.strip("|").split("|")]
    assert cells[:4] == ["navigation", "3", "hgatsac", "2"]
    whole = float(cells[4])
    parts = [float(cell.split(" (")[0]) for cell in cells[5:]]
    assert len(parts) == 4 and all(part > 0 for part in parts[:3])
    assert parts[3] >= 0 and abs(sum(parts) - whole) < 0.02  # update, action and env nested in the loop, none twice


@pytest.mark.slow
def test_the_curriculum_summary_holds_each_stage_its_untrained_transfer_and_seeds_run_elsewhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    results = tmp_path / "results"
    results.mkdir()
    monkeypatch.setattr(curriculum, "RESULTS", results)
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    args = ["--task", "navigation", "--stages", "2,3", "--hyperparams", "tiny.yaml", "--name", "tiny"]
    curriculum.main([*args, "--seeds", "0", "--carried-lr", "5e-4"])
    summary = json.loads((results / "tiny.json").read_text())
    run = summary["runs"][0]
    stage_3 = json.loads((tmp_path / "runs" / "tiny" / "seed0" / "stage-3" / "evaluation.json").read_text())
    assert [stage["n_agents"] for stage in run["stages"]] == [2, 3]
    assert run["stages"][1]["success_rate"] == stage_3["success_rate"]
    assert run["stages"][1]["timesteps"] == stage_3["timesteps"]
    assert [stage["batch_size"] for stage in run["stages"]] == [21, 32]  # as many whole teams as 32 rows of 3
    untrained = run["zero_shot"]["2"]["3"]  # stage 2's final model on 3 agents, before training there
    assert list(run["zero_shot"]) == ["2"] and untrained["n_episodes"] == 100
    row = next(line for line in (results / "tiny.md").read_text().splitlines() if line.startswith("| 0 |"))
    assert f"| {100 * untrained['success_rate']:.0f} | – |" in row
    assert "--hyperparams tiny.yaml" in summary["command"]
    assert "--carried-lr 0.0005" in summary["command"] and summary["carried_lr"] == 5e-4
    stage_3_algorithm = yaml.safe_load((tmp_path / "runs/tiny/seed0/stage-3/hyperparams.yaml").read_text())["algorithm"]
    assert stage_3_algorithm["learning_rate"] == 5e-4  # the stage after the first

    # on a machine without the run folders a rebuild keeps the seed as the summary holds it
    shutil.rmtree(tmp_path / "runs")
    curriculum.main(["--name", "tiny", "--aggregate-only"])
    rebuilt = json.loads((results / "tiny.json").read_text())
    assert rebuilt["runs"] == summary["runs"] and rebuilt["command"] == summary["command"]
    assert rebuilt["carried_lr"] == 5e-4
    with pytest.raises(SystemExit, match="stages \\[2, 3\\], not navigation over \\[2, 4\\]"):
        curriculum.main(["--stages", "2,4", "--name", "tiny", "--seeds", "1"])
    with pytest.raises(SystemExit, match="--carried-lr 0.0005, not 0.001"):  # seeds of one summary share it
        curriculum.main(["--stages", "2,3", "--name", "tiny", "--seeds", "1", "--carried-lr", "1e-3"])
    for other in (["--carried-lr", "1e-3"], ["--hyperparams", "other.yaml"]):  # a rebuild keeps what the runs used
        with pytest.raises(SystemExit, match=f"made with {other[0]} .*, not"):
            curriculum.main(["--name", "tiny", "--aggregate-only", *other])
        assert json.loads((results / "tiny.json").read_text()) == rebuilt
