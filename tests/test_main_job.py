"""benchmarks.main_job: a seed killed mid-way goes on from its checkpoint to the same budget."""

import json
import os
import time
import zipfile

import pytest
import yaml
from conftest import killed_at_evaluation

from benchmarks.attempts import cpu_model, kept_seconds
from benchmarks.main_job import run_seed, summarise
from sb3_hgat.cli import main

TINY = {
    "n_envs": 2,
    "timesteps": 1200,
    "eval_episodes": 4,
    "eval_freq": 400,
    "algorithm": {
        "learning_starts": 200,
        "batch_size": 64,
        "buffer_size": 10_000,
        "policy_kwargs": {"net_arch": [16], "features_extractor_kwargs": {"embed_dim": 16, "n_heads": 2, "hops": 1}},
    },
}


@pytest.mark.slow
def test_a_killed_seed_resumes_with_its_buffer_and_keeps_its_wall_clock(tmp_path, monkeypatch):
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(TINY))
    out = tmp_path / "runs" / "seed0"
    began = time.time()
    with monkeypatch.context() as kill:  # the first attempt, as main_job starts it, killed at 804
        killed_at_evaluation(kill, kill_at=2)
        argv = ["train", "--hyperparams", str(tmp_path / "tiny.yaml"), "--out", str(out), "--save-replay-buffer"]
        assert main([*argv, "--no-progress-bar"]) == 130  # Ctrl-C
    (out / "attempts.jsonl").write_text(json.dumps({"start": began}) + "\n")
    run_seed(None, 0, out, str(tmp_path / "tiny.yaml"), keep_buffer=True)  # goes on in a subprocess
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert evaluation["timesteps"] == 1200 and [h["timesteps"] for h in evaluation["history"]] == [402, 804]
    assert len((out / "attempts.jsonl").read_text().splitlines()) == 2
    summary = summarise(tmp_path / "runs", None, str(tmp_path / "tiny.yaml"))
    # the work kept: the first attempt up to its checkpoint at 792, then all of the second
    kept = json.loads((out / "wall_clock.json").read_text())["command_seconds"]  # rounded to 0.1 s
    assert 0 < kept <= round(time.time() - began, 1)  # rounding keeps the order of kept < elapsed
    assert summary["seeds"] == [0] and summary["runs"][0]["command_minutes"] == round(kept / 60, 2)
    assert summary["runs"][0]["cpus"] == [cpu_model()]  # the attempt that predates the record names none
    # the run's own settings, not only the command that started it
    assert summary["runs"][0]["algorithm"]["batch_size"] == TINY["algorithm"]["batch_size"]
    assert summary["runs"][0]["algorithm"]["train_freq"] == 2  # the main job's default under the tiny file


def test_a_seed_killed_after_its_evaluation_only_gets_its_wall_clock(tmp_path, monkeypatch):
    import benchmarks.main_job as main_job

    out = tmp_path / "seed0"
    out.mkdir()
    began = time.time() - 60
    (out / "attempts.jsonl").write_text(json.dumps({"start": began}) + "\n")
    (out / "evaluation.json").write_text("{}")
    os.utime(out / "evaluation.json", (began + 30, began + 30))  # finished 30 s in, then killed
    monkeypatch.setattr(main_job.subprocess, "run", None)  # nothing may run again
    run_seed(None, 0, out, None, keep_buffer=True)
    assert json.loads((out / "wall_clock.json").read_text())["command_seconds"] == 30.0
    assert len((out / "attempts.jsonl").read_text().splitlines()) == 1


def test_a_killed_attempt_counts_up_to_its_checkpoint_even_in_a_folder_copied_without_its_times(tmp_path):
    out = tmp_path / "seed0"
    (out / "checkpoints").mkdir(parents=True)
    began = float(int(time.time()) // 2 * 2 - 600)  # a zip's times have 2 s steps
    starts = [{"start": began}, {"start": began + 100}]  # killed, then resumed 100 s on
    (out / "attempts.jsonl").write_text("".join(json.dumps(start) + "\n" for start in starts))
    with zipfile.ZipFile(out / "checkpoints" / "model_800_steps.zip", "w") as checkpoint:  # saved 40 s in
        checkpoint.writestr(zipfile.ZipInfo("data", time.localtime(began + 40)[:6]), "{}")
    (out / "evaluation.json").write_text("{}")
    os.utime(out / "evaluation.json", (began + 130, began + 130))  # the resumed attempt took 30 s
    # the copy gave the checkpoint today's modification time; the work kept is 40 + 30 s all the same
    assert kept_seconds(out) == 70.0


def test_the_runs_are_named_after_the_settings_files_task_and_a_missing_file_stops_every_seed(tmp_path, monkeypatch):
    import benchmarks.main_job as main_job

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(main_job, "RESULTS", tmp_path / "results")
    started = []

    def fake_seed(task, seed, folder, hyperparams, save_replay_buffer):
        started.append(str(folder))
        folder.mkdir(parents=True)
        (folder / "wall_clock.json").write_text("{}")

    monkeypatch.setattr(main_job, "run_seed", fake_seed)
    monkeypatch.setattr(main_job, "summarise", lambda runs, task, hyperparams, elsewhere: {"runs": str(runs)})
    (tmp_path / "pursuit3.yaml").write_text(yaml.safe_dump({"task": "pursuit", "n_agents": 3}))
    main_job.main(["--hyperparams", "pursuit3.yaml", "--seeds", "0"])
    assert started == ["runs/main_job_pursuit3/seed0"]
    assert (tmp_path / "results" / "main_job_pursuit3.json").is_file()
    with pytest.raises(SystemExit, match="hyper-parameter file missing.yaml does not exist"):
        main_job.main(["--hyperparams", "missing.yaml", "--seeds", "0"])
    assert started == ["runs/main_job_pursuit3/seed0"]  # nothing ran, nothing was summarised
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["main_job_pursuit3.json"]


def test_a_seed_run_here_joins_the_seeds_a_summary_holds_from_elsewhere_only_with_their_settings(tmp_path, monkeypatch):
    import benchmarks.main_job as main_job
    from sb3_hgat.experiment import load_hyperparams

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(main_job, "RESULTS", tmp_path / "results")
    config = load_hyperparams(None, None)

    def fake_seed(task, seed, folder, hyperparams, save_replay_buffer):  # a finished run's files
        folder.mkdir(parents=True)
        (folder / "hyperparams.yaml").write_text(yaml.safe_dump(load_hyperparams(hyperparams, task)))
        evaluation = {"task": "navigation", "n_agents": 3, "timesteps": 450_000, "success_rate": 0.5, "mel": 12.0}
        evaluation["mean_return"] = 1.0
        (folder / "evaluation.json").write_text(json.dumps(evaluation))
        (folder / "wall_clock.json").write_text(json.dumps({"command_seconds": 120.0, "cpus": ["here"]}))

    monkeypatch.setattr(main_job, "run_seed", fake_seed)
    elsewhere = {"seed": 1, "task": "navigation", "n_agents": 3, "timesteps": 450_000, "success_rate": 1.0}
    elsewhere["mel"] = 10.0
    elsewhere.update(mean_return=3.0, command_minutes=4.0, cpus=["there"], env_kwargs=config["env_kwargs"])
    elsewhere["algorithm"] = config["algorithm"]
    (tmp_path / "results").mkdir()
    summary_path = tmp_path / "results" / "main_job_navigation3.json"
    summary_path.write_text(json.dumps({"runs": [elsewhere]}))
    main_job.main(["--seeds", "0"])
    summary = json.loads(summary_path.read_text())
    assert summary["seeds"] == [0, 1] and [run["cpus"] for run in summary["runs"]] == [["here"], ["there"]]
    assert summary["success_rate_percent"] == "75.00 ± 35.36" and summary["command_minutes"] == "3.00 ± 1.41"

    # seeds that trained with other settings are not mixed in: nothing runs, the summary stays
    every_step = {**elsewhere, "algorithm": {**config["algorithm"], "train_freq": 1}}
    summary_path.write_text(json.dumps({"runs": [every_step]}))
    with pytest.raises(SystemExit, match=r"seed 1 trained with other algorithm .*algorithm.train_freq: 1 against 2\)"):
        main_job.main(["--seeds", "0", "2"])
    assert not (tmp_path / "runs" / "main_job_navigation3" / "seed2").exists()
    assert json.loads(summary_path.read_text()) == {"runs": [every_step]}

    # nor seeds run here: seed 0 ran the default budget
    summary_path.unlink()
    (tmp_path / "short.yaml").write_text(yaml.safe_dump({"timesteps": 1000}))
    with pytest.raises(SystemExit, match="main_job_navigation3/seed0 trained with other timesteps"):
        main_job.main(["--seeds", "2", "--hyperparams", "short.yaml"])
    # a budget that is no multiple of a VecEnv step (8 games x 3 agents) ends at the next one
    (tmp_path / "results" / "short.json").write_text(json.dumps({"runs": [{**elsewhere, "timesteps": 1008}]}))
    main_job.main(["--seeds", "1", "3", "--hyperparams", "short.yaml", "--name", "short"])
    assert json.loads((tmp_path / "results" / "short.json").read_text())["seeds"] == [1, 3]
    assert not (tmp_path / "runs" / "short" / "seed1").exists()  # held by the summary: not run again
    (tmp_path / "results" / "other.json").write_text(json.dumps({"runs": [{**elsewhere, "timesteps": 1008}]}))
    main_job.main(["--seeds", "1", "--hyperparams", "short.yaml", "--name", "other"])  # nothing to run
    assert json.loads((tmp_path / "results" / "other.json").read_text()) == {"runs": [{**elsewhere, "timesteps": 1008}]}
