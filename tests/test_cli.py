"""The sb3-hgat command line end to end, on tiny budgets and networks."""

import json
import time

import imageio.v2 as imageio
import pytest
import torch
import yaml
from conftest import killed_at_evaluation

from sb3_hgat import HGATSAC
from sb3_hgat.cli import main
from sb3_hgat.envs import make_vec_env
from sb3_hgat.experiment import DEFAULTS, ConfigError, carry_over, load_hyperparams, play_episode

TINY = {
    "n_envs": 2,
    "eval_episodes": 4,
    "eval_freq": 400,
    "algorithm": {
        "learning_starts": 200,
        "batch_size": 64,
        "policy_kwargs": {"net_arch": [16], "features_extractor_kwargs": {"embed_dim": 16, "n_heads": 2, "hops": 1}},
    },
}


@pytest.fixture
def tiny_yaml(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return str(path)


@pytest.fixture
def trained(tmp_path, tiny_yaml):
    out = tmp_path / "nav"
    argv = ["train", "--timesteps", "800", "--hyperparams", tiny_yaml, "--out", str(out), "--no-progress-bar"]
    assert main(argv) == 0
    return out


def test_train_writes_every_artefact_and_its_hyperparams_reload(capsys, trained, tmp_path):
    assert (trained / "model.zip").is_file()
    assert sorted(p.name for p in (trained / "checkpoints").iterdir()) == ["model_396_steps.zip", "model_792_steps.zip"]
    assert any((trained / "tb").rglob("events.out.tfevents.*"))
    summary = json.loads((trained / "evaluation.json").read_text())
    assert summary["n_episodes"] == 4 and summary["task"] == "navigation" and len(summary["history"]) == 2
    # the checkpoint chosen on validation games, tested on the held-out ones, beside the final model
    assert (trained / "best_model.zip").is_file() and summary["chosen_checkpoint"]["validation_seed"] == 20_000
    assert summary["chosen_checkpoint"]["checkpoint"] in ("model_396_steps.zip", "model_792_steps.zip")
    printed = capsys.readouterr().out
    assert "S% = " in printed
    # one line per evaluation, and SB3's statistics table only in TensorBoard (or with --verbose)
    assert printed.count("eval at ") == 2 and "rollout/" not in printed and "train/" not in printed
    saved = yaml.safe_load((trained / "hyperparams.yaml").read_text())
    assert saved["timesteps"] == 800 and saved["algorithm"]["batch_size"] == 64
    assert load_hyperparams(str(trained / "hyperparams.yaml")) == saved  # reloadable as it is
    again = tmp_path / "again"
    assert (
        main(
            [
                "train",
                "--hyperparams",
                str(trained / "hyperparams.yaml"),
                "--timesteps",
                "300",
                "--out",
                str(again),
                "--no-progress-bar",
            ]
        )
        == 0
    )
    assert HGATSAC.load(again / "model.zip").policy.actor.features_extractor.hgat.embed_dim == 16


def test_evaluate_a_saved_model_also_on_another_team_size(trained, tmp_path, capsys):
    assert main(["evaluate", str(trained / "model.zip"), "--episodes", "6", "--json", str(tmp_path / "e.json")]) == 0
    assert json.loads((tmp_path / "e.json").read_text())["n_episodes"] == 6
    # the games are the ones --seed names, not the training games the model was seeded with
    from sb3_hgat.evaluation import evaluate

    for seed in (0, 10_000):
        assert (
            main(
                [
                    "evaluate",
                    str(trained / "model.zip"),
                    "--episodes",
                    "6",
                    "--seed",
                    str(seed),
                    "--json",
                    str(tmp_path / f"e{seed}.json"),
                ]
            )
            == 0
        )
        model = HGATSAC.load(trained / "model.zip")
        games = make_vec_env("navigation", 3, n_envs=6, seed=seed, **model.task_config["env_kwargs"])
        expected = evaluate(model, games, 6)
        assert json.loads((tmp_path / f"e{seed}.json").read_text())["mean_return"] == expected.mean_return
    assert main(["evaluate", str(trained / "model.zip"), "--episodes", "4", "--n-agents", "4"]) == 0
    assert "navigation with 4 agents" in capsys.readouterr().out


def test_render_writes_one_frame_per_step(trained, tmp_path):
    gif = tmp_path / "episode.gif"
    assert main(["render", str(trained / "model.zip"), "--out", str(gif), "--seed", "3"]) == 0
    frames = imageio.mimread(gif)
    model = HGATSAC.load(trained / "model.zip")
    _, length = play_episode(model, {**DEFAULTS, **model.task_config}, 3)
    assert len(frames) == length and frames[0].shape[-1] in (3, 4)


def test_attention_writes_a_png(trained, tmp_path):
    png = tmp_path / "attention.png"
    assert main(["attention", str(trained / "model.zip"), "--out", str(png), "--step", "3"]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.filterwarnings("error::UserWarning")  # such as SB3's on saving into a folder not yet made
def test_curriculum_carries_the_weights_across_team_sizes(tmp_path, tiny_yaml):
    model = HGATSAC(
        "MlpPolicy", make_vec_env("line", 3, n_envs=1), seed=0, policy_kwargs=TINY["algorithm"]["policy_kwargs"]
    )
    model.task_config = {"task": "line", "n_agents": 3, "env_kwargs": {}}
    stage = load_hyperparams(None, "line", n_agents=5)
    stage["algorithm"]["train_freq"] = 2  # a next stage's own setting
    moved = carry_over(model, make_vec_env("line", 5, n_envs=1), tmp_path / "carry.zip", stage)
    assert moved.n_agents == 5 and moved.task_config["n_agents"] == 5
    assert model.train_freq.frequency == 1 and moved.train_freq.frequency == 2  # the next stage's settings
    for a, b in zip(model.policy.parameters(), moved.policy.parameters()):
        torch.testing.assert_close(a, b)
    out = tmp_path / "curriculum"
    argv = [
        "curriculum",
        "--task",
        "line",
        "--stages",
        "3,4",
        "--timesteps-per-stage",
        "400",
        "--eval-episodes",
        "4",
        "--hyperparams",
        tiny_yaml,
        "--out",
        str(out),
        "--no-progress-bar",
        "--carried-lr",
        "5e-4",
    ]
    assert main(argv) == 0
    report = json.loads((out / "curriculum.json").read_text())
    assert [row["stage"] for row in report["stages"]] == [3, 4] and report["scratch"]["n_agents"] == 4
    rates = [
        yaml.safe_load((out / f"{run}/hyperparams.yaml").read_text())["algorithm"]["learning_rate"]
        for run in ("stage-3", "stage-4", "scratch-4")
    ]
    assert rates == [1e-3, 5e-4, 1e-3]  # the run from scratch has the last team's own settings
    assert HGATSAC.load(out / "stage-4" / "model.zip").n_agents == 4
    # the carried-over weights a stage starts from are a candidate of its chosen checkpoint, at 0 agent-steps
    candidates = {n: report["stages"][i]["chosen_checkpoint"]["validation"] for i, n in enumerate((3, 4))}
    assert candidates[4][0]["timesteps"] == 0 and all(c["timesteps"] > 0 for c in candidates[3] + candidates[4][1:])
    start = HGATSAC.load(out / "stage-4" / "start.zip")
    for a, b in zip(start.policy.parameters(), HGATSAC.load(out / "stage-3" / "model.zip").policy.parameters()):
        torch.testing.assert_close(a, b)


def test_curriculum_without_the_comparison_trains_only_the_stages(tmp_path, tiny_yaml):
    out = tmp_path / "curriculum"
    argv = ["curriculum", "--task", "line", "--stages", "3,4", "--timesteps-per-stage", "400", "--eval-episodes", "4"]
    assert main([*argv, "--hyperparams", tiny_yaml, "--out", str(out), "--no-progress-bar", "--no-compare"]) == 0
    report = json.loads((out / "curriculum.json").read_text())
    assert [row["stage"] for row in report["stages"]] == [3, 4] and "scratch" not in report
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["stage-3", "stage-4"]


def test_a_curriculum_killed_in_its_run_from_scratch_resumes_there_and_keeps_its_stages(
    tmp_path, tiny_yaml, monkeypatch, capsys
):
    out = tmp_path / "curriculum"
    argv = ["curriculum", "--task", "line", "--stages", "3,4", "--timesteps-per-stage", "400", "--eval-freq", "200"]
    argv += ["--eval-episodes", "2", "--hyperparams", tiny_yaml, "--out", str(out), "--no-progress-bar"]
    killed_at_evaluation(monkeypatch, kill_at=6)  # two evaluations a stage, then the run from scratch's second
    assert main(argv) == 130  # Ctrl-C: no traceback
    stopped = capsys.readouterr().err
    assert "To go on from its last checkpoint (600 agent-steps): the same command with --resume" in stopped
    monkeypatch.undo()
    assert not (out / "curriculum.json").exists() and not (out / "scratch-4" / "evaluation.json").exists()
    stage = out / "stage-4" / "model.zip"
    trained = stage.read_bytes()
    capsys.readouterr()
    assert main([*argv, "--resume"]) == 0
    assert "resuming at 600 agent-steps" in capsys.readouterr().out  # from the run from scratch's checkpoint
    assert stage.read_bytes() == trained  # the finished stages are kept, not trained again
    report = json.loads((out / "curriculum.json").read_text())
    assert [row["stage"] for row in report["stages"]] == [3, 4] and report["scratch"]["n_agents"] == 4
    scratch = json.loads((out / "scratch-4" / "evaluation.json").read_text())
    assert scratch["timesteps"] == 808 and report["scratch"]["success_rate"] == scratch["success_rate"]
    # the kill came at 600, where a checkpoint had just been saved: the resumed run evaluates there
    assert [h["timesteps"] for h in scratch["history"]] == [200, 400, 600, 800]  # an unbroken run's schedule
    assert main([*argv, "--resume"]) == 0  # all finished: nothing trains again
    assert json.loads((out / "curriculum.json").read_text()) == report


def test_a_curriculum_given_a_time_limit_stops_at_a_checkpoint_and_resumes_to_an_unbroken_curriculums_runs(
    tmp_path, tiny_yaml, monkeypatch, capsys
):
    from sb3_hgat.checkpoints import StopAt

    calls = []

    def clock() -> float:  # the limit: stage 4's step 30 (240 agent-steps), after stage 3's 100 steps
        calls.append(None)
        return time.time() + (3600 if len(calls) >= 100 + 30 else 0)

    argv = ["curriculum", "--task", "line", "--stages", "3,4", "--timesteps-per-stage", "600", "--eval-freq", "200"]
    argv += ["--eval-episodes", "2", "--hyperparams", tiny_yaml, "--no-progress-bar"]
    out, unbroken = tmp_path / "paused", tmp_path / "unbroken"
    assert main([*argv, "--out", str(unbroken)]) == 0
    monkeypatch.setattr(StopAt, "clock", staticmethod(clock))
    assert main([*argv, "--out", str(out), "--time-limit", "30"]) == 75
    assert (
        f"paused at 240 agent-steps (the time limit) in {out / 'stage-4'}; to go on from its checkpoint: "
        "the same command with --resume" in capsys.readouterr().err
    )
    assert (out / "stage-3" / "evaluation.json").is_file() and not (out / "stage-4" / "evaluation.json").exists()
    monkeypatch.undo()
    assert main([*argv, "--out", str(out), "--resume"]) == 0
    report, expected = (json.loads((folder / "curriculum.json").read_text()) for folder in (out, unbroken))
    for kept, whole in zip(report["stages"], expected["stages"], strict=True):
        assert kept["timesteps"] == whole["timesteps"]
        assert [h["timesteps"] for h in kept["history"]] == [h["timesteps"] for h in whole["history"]]
    assert report["scratch"]["n_agents"] == expected["scratch"]["n_agents"] == 4
    assert main([*argv, "--out", str(out), "--time-limit", "0"]) == 2
    assert "--time-limit is in minutes and must be positive, got 0.0" in capsys.readouterr().err


def test_help_states_each_default_once(capsys):
    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: None)" not in text and "(default: False)" not in text
    assert "(default: the task's, navigation 3, line 5, polygon 4, pursuit 4)" in text


def test_a_larger_team_on_its_tasks_recipe_budget_is_told_to_give_more_agent_steps(tmp_path, capsys, monkeypatch):
    import sb3_hgat.cli as cli

    def stop_before_training(config, *args, **kwargs):
        raise ConfigError(f"stopped before training {config['n_agents']} agents for {config['timesteps']}")

    monkeypatch.setattr(cli, "train_once", stop_before_training)
    own_budget = tmp_path / "navigation7.yaml"
    own_budget.write_text(yaml.safe_dump({"n_agents": 7, "timesteps": 3_000_000}))
    runs = {
        ("--n-agents", "7"): True,
        ("--task", "pursuit", "--n-agents", "6"): True,
        ("--n-agents", "7", "--timesteps", "3000000"): False,
        ("--hyperparams", str(own_budget)): False,
        ("--n-agents", "3"): False,
        ("--task", "line", "--n-agents", "3"): False,
        ("--task", "line", "--n-agents", "10"): True,  # the shared 2M: HGATSAC's 4M holds at 5 agents only
    }
    errors = {}
    for argv, noted in runs.items():
        assert main(["train", *argv, "--out", str(tmp_path / "run")]) == 2
        errors[argv] = capsys.readouterr().err
        assert "stopped before training" in errors[argv]  # the note comes before the run, which goes ahead
        assert ("note:" in errors[argv]) == noted, (argv, errors[argv])
    assert errors["--n-agents", "7"].splitlines()[0] == (
        "sb3-hgat train: note: 450000 agent-steps is navigation's recipe for 3 agents; 7 agents need more: a "
        "curriculum from 3 (sb3-hgat curriculum --task navigation --stages 3,7; see benchmarks/results/curriculum_*.md "
        "in the source repository), or a larger --timesteps"
    )


def test_user_errors_are_one_clear_line(trained, tmp_path, capsys):
    assert main(["evaluate", str(tmp_path / "missing.zip")]) == 2
    assert "model file" in capsys.readouterr().err
    assert main(["evaluate", str(trained / "model.zip"), "--task", "pursuit", "--episodes", "2"]) == 2
    assert "not across tasks" in capsys.readouterr().err
    assert main(["train", "--task", "navigaton", "--no-progress-bar", "--out", str(tmp_path / "x")]) == 2
    assert "known tasks: navigation, line, polygon, pursuit" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("learning_rat: 0.1\n")
    assert main(["train", "--hyperparams", str(bad)]) == 2
    assert "unknown settings ['learning_rat']" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["train", "--bogus"])
    assert exit_info.value.code == 2


def test_each_task_brings_its_own_recipe_and_the_yaml_and_command_line_override_it(tmp_path):
    from sb3_hgat.experiment import TASK_DEFAULTS, task_defaults
    from sb3_hgat.recipes import OWN_RECIPES

    line = load_hyperparams(None, "line")
    assert line["n_agents"] == 5 and line["env_kwargs"] == {"action": "force"}
    assert line["timesteps"] == OWN_RECIPES["hgatsac"]["line"]["timesteps"] == 4_000_000  # HGATSAC's own, at 5
    assert load_hyperparams(None, "line", shared=True)["timesteps"] == TASK_DEFAULTS["line"]["timesteps"]
    assert load_hyperparams(None, "line", algo="maac")["timesteps"] == TASK_DEFAULTS["line"]["timesteps"]
    assert load_hyperparams(None)["task"] == DEFAULTS["task"] == "navigation"
    assert task_defaults("pursuit")["n_agents"] == 4
    path = tmp_path / "line.yaml"
    path.write_text(yaml.safe_dump({"task": "line", "env_kwargs": {"action": "mpe"}, "n_agents": 6}))
    from_file = load_hyperparams(str(path))
    assert from_file["task"] == "line" and from_file["env_kwargs"] == {"action": "mpe"} and from_file["n_agents"] == 6
    assert from_file["timesteps"] == TASK_DEFAULTS["line"]["timesteps"]  # silent file, 6 agents: the shared budget
    assert load_hyperparams(str(path), "polygon")["task"] == "polygon"  # the command line wins


def test_hgatsacs_half_updates_hold_at_the_tasks_own_team_size_and_a_file_still_wins(tmp_path):
    def train_freq(*args, **kwargs):
        return load_hyperparams(*args, **kwargs)["algorithm"]["train_freq"]

    assert train_freq(None, "polygon") == train_freq(None, "polygon", n_agents=4) == 2  # measured at 4
    eight = load_hyperparams(None, "polygon", n_agents=8)
    assert eight["n_agents"] == 8 and eight["algorithm"]["train_freq"] == 1  # polygon 8: every step
    assert train_freq(None, "navigation", n_agents=7) == 1 and train_freq(None, "navigation", n_agents=3) == 2
    assert train_freq(None, "line") == 2 and train_freq(None, "line", n_agents=10) == 1  # line: on 4M, at 5
    assert train_freq(None, "pursuit") == 1  # every step measured best there
    path = tmp_path / "polygon8.yaml"
    path.write_text(yaml.safe_dump({"task": "polygon", "n_agents": 8}))
    assert train_freq(str(path)) == 1 and train_freq(str(path), n_agents=4) == 2  # the command line's team
    path.write_text(yaml.safe_dump({"task": "polygon", "n_agents": 8, "algorithm": {"train_freq": 2}}))
    assert train_freq(str(path)) == 2  # the file's own setting wins at any team size


def test_train_takes_its_team_sizes_defaults_and_a_curriculum_every_step_on_the_last_teams_budget_and_teams_per_batch(
    tmp_path, monkeypatch, capsys
):
    import sb3_hgat.cli as cli

    calls = []
    monkeypatch.setattr(cli, "curriculum", lambda stages, per_stage, *args, **kwargs: calls.append((stages, per_stage)))
    out = ["--out", str(tmp_path / "curriculum"), "--no-progress-bar"]
    assert main(["curriculum", "--task", "line", "--stages", "5,10", *out]) == 0
    stages, per_stage = calls[-1]
    assert [(s["n_agents"], s["algorithm"]["train_freq"]) for s in stages] == [(5, 1), (10, 1)]
    assert [s["algorithm"]["batch_size"] for s in stages] == [256, 512]  # 51 teams at every stage
    assert per_stage == 2_000_000  # line's 2M at 5 agents is 4M at 10, over two stages: Table 3's
    assert main(["curriculum", "--task", "line", "--stages", "5,10", "--timesteps-per-stage", "1000", *out]) == 0
    assert calls[-1][1] == 1000
    assert main(["curriculum", "--task", "line", *out]) == 0 and calls[-1] == (stages, per_stage)  # 5,10: line's
    assert main(["curriculum", "--task", "navigation", *out]) == 0
    assert [s["n_agents"] for s in calls[-1][0]] == [3, 6]  # navigation's team, then twice it
    capsys.readouterr()
    assert main(["curriculum", "--hyperparams", str(tmp_path / "missing.yaml"), *out]) == 2
    assert "missing.yaml does not exist" in capsys.readouterr().err  # not taken for a bad --stages
    recipe = tmp_path / "navigation.yaml"
    recipe.write_text(yaml.safe_dump({"timesteps": 300_000}))  # navigation's own team, 3
    assert main(["curriculum", "--task", "navigation", "--stages", "3,4,6", "--hyperparams", str(recipe), *out]) == 0
    stages, per_stage = calls[-1]
    assert [s["algorithm"]["train_freq"] for s in stages] == [1, 1, 1] and per_stage == 300_000 * 6 // 3 // 3
    assert [s["algorithm"]["batch_size"] for s in stages] == [256, 341, 512]
    recipe.write_text(yaml.safe_dump({"timesteps": 300_000, "algorithm": {"train_freq": 2, "batch_size": 90}}))
    assert main(["curriculum", "--task", "navigation", "--stages", "3,4", "--hyperparams", str(recipe), *out]) == 0
    assert [s["algorithm"]["train_freq"] for s in calls[-1][0]] == [2, 2]  # the file's own setting wins
    assert [s["algorithm"]["batch_size"] for s in calls[-1][0]] == [90, 120]  # the file's batch, for 3 agents

    def stop_before_training(config, *args, **kwargs):
        raise ConfigError(f"train_freq {config['algorithm']['train_freq']}")

    monkeypatch.setattr(cli, "train_once", stop_before_training)
    assert main(["train", "--task", "polygon", "--n-agents", "8"]) == 2
    assert "train_freq 1" in capsys.readouterr().err
    assert main(["train", "--task", "polygon"]) == 2
    assert "train_freq 2" in capsys.readouterr().err


def test_curriculum_stages_give_python_callers_the_commands_defaults(tmp_path):
    from sb3_hgat.experiment import curriculum_stages

    stages, per_stage = curriculum_stages([5, 10], "line", seed=3, eval_freq=10_000)
    assert [(s["n_agents"], s["algorithm"]["train_freq"], s["algorithm"]["batch_size"]) for s in stages] == [
        (5, 1, 256),
        (10, 1, 512),
    ]
    assert per_stage == 2_000_000 and all(s["seed"] == 3 and s["eval_freq"] == 10_000 for s in stages)
    assert curriculum_stages([5, 10], "line")[0][0]["seed"] == DEFAULTS["seed"]  # nothing kept from the call above
    held, _ = curriculum_stages([5, 10], "line", algorithm={"batch_size": 300, "learning_rate": 5e-4})
    assert [(s["algorithm"]["batch_size"], s["algorithm"]["train_freq"]) for s in held] == [(300, 1), (300, 1)]
    assert held[0]["algorithm"] is not held[1]["algorithm"] and held[1]["algorithm"]["learning_rate"] == 5e-4
    carried, _ = curriculum_stages([3, 4, 5], "line", later={"algorithm": {"learning_rate": 1e-4}}, seed=3)
    assert [s["algorithm"]["learning_rate"] for s in carried] == [1e-3, 1e-4, 1e-4]  # the stages carried over
    assert all(s["seed"] == 3 and s["algorithm"]["tau"] == 0.005 for s in carried)  # all else as given
    with pytest.raises(ConfigError, match="at least two team sizes"):
        curriculum_stages([5], "line")
    with pytest.raises(ConfigError, match=r"unknown settings \['batch'\]"):
        curriculum_stages([5, 10], "line", batch=512)
    with pytest.raises(ConfigError, match=r"unknown settings \['lr'\]"):
        curriculum_stages([5, 10], "line", later={"lr": 1e-4})


OFF_POLICY = {"learning_starts": 200, "batch_size": 64}
FLAT_POLICY = {"net_arch": [16], "features_extractor_kwargs": {"embed_dim": 16}}


@pytest.mark.parametrize(
    "algo, algorithm",
    [
        ("maddpg", {**OFF_POLICY, "policy_kwargs": {"net_arch": [16]}}),
        ("maac", {**OFF_POLICY, "policy_kwargs": FLAT_POLICY}),
        ("g2anet", {**OFF_POLICY, "policy_kwargs": FLAT_POLICY}),
        ("dgn", {**OFF_POLICY, "policy_kwargs": {"net_arch": [16], "features_extractor_kwargs": {"embed_dim": 8}}}),
        ("sac", {**OFF_POLICY, "policy_kwargs": {"net_arch": [16]}}),
        ("ppo", {"n_steps": 64, "batch_size": 64, "policy_kwargs": {"net_arch": [16]}}),
    ],
)
def test_every_algo_trains_evaluates_and_records_itself(tmp_path, capsys, algo, algorithm):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump({"n_envs": 2, "eval_episodes": 4, "eval_freq": 400, "algorithm": algorithm}))
    out = tmp_path / algo
    argv = ["train", "--algo", algo, "--timesteps", "800", "--hyperparams", str(path), "--out", str(out)]
    assert main([*argv, "--no-progress-bar"]) == 0
    assert yaml.safe_load((out / "hyperparams.yaml").read_text())["algo"] == algo
    assert json.loads((out / "evaluation.json").read_text())["algo"] == algo
    capsys.readouterr()
    assert main(["evaluate", str(out / "model.zip"), "--episodes", "4"]) == 0  # the file says which class
    assert "S% = " in capsys.readouterr().out
    again = load_hyperparams(str(out / "hyperparams.yaml"))
    assert (
        again["algo"] == algo
        and again["algorithm"] == yaml.safe_load((out / "hyperparams.yaml").read_text())["algorithm"]
    )


def test_an_unknown_algo_is_one_clear_line(capsys):
    assert main(["train", "--algo", "qmix", "--timesteps", "10"]) == 2
    assert "algo 'qmix' is unknown; known: hgatsac, maddpg, maac, dgn, g2anet, sac, ppo" in capsys.readouterr().err


def test_a_killed_run_resumes_from_its_last_checkpoint_with_its_replay_buffer(tmp_path, tiny_yaml, capsys, monkeypatch):
    out = tmp_path / "run"
    argv = ["train", "--timesteps", "1200", "--eval-freq", "400", "--hyperparams", tiny_yaml, "--out", str(out)]
    killed_at_evaluation(monkeypatch, kill_at=2)
    assert main([*argv, "--save-replay-buffer", "--no-progress-bar"]) == 130  # Ctrl-C: no traceback
    stopped = capsys.readouterr().err
    assert f"interrupted at 804 agent-steps; the model so far is {out}/model.zip" in stopped
    assert f"its last checkpoint (792 agent-steps): sb3-hgat train --resume {out}" in stopped
    monkeypatch.undo()
    checkpoints = out / "checkpoints"
    assert (out / "model.zip").exists() and not (out / "evaluation.json").exists()  # the model so far, unfinished
    # the checkpoint at 792 agent-steps came before the kill at 804; only the latest buffer is kept
    assert [p.name for p in checkpoints.glob("*.pkl")] == ["model_replay_buffer_792_steps.pkl"]
    capsys.readouterr()
    assert main(["train", "--resume", str(out), "--no-progress-bar"]) == 0
    assert "empty replay buffer" not in capsys.readouterr().out
    resumed = json.loads((out / "evaluation.json").read_text())
    assert resumed["timesteps"] == 1200  # the same total budget
    assert [h["timesteps"] for h in resumed["history"]] == [402, 804]  # the schedule of an unbroken run
    assert HGATSAC.load(out / "model.zip").num_timesteps == 1200
    # the replay buffer went on from the saved one: 1200 agent-steps stored, as in an unbroken run
    from stable_baselines3.common.save_util import load_from_pkl

    buffer = load_from_pkl(out / "replay_buffer.pkl")
    assert buffer.pos * buffer.n_envs == 1200 and not buffer.full
    assert main(["train", "--resume", str(out), "--seed", "3"]) == 2
    assert "--resume takes every setting but --timesteps from the run's hyperparams.yaml; drop --seed" in (
        capsys.readouterr().err
    )
    assert main(["train", "--resume", str(tmp_path / "nothing")]) == 2


def test_a_ppo_run_killed_mid_rollout_resumes_to_an_unbroken_runs_count(tmp_path, monkeypatch):
    # rollouts of 32 steps x 6 slots = 192 agent-steps; the checkpoint at 792 comes 4 steps into
    # the fifth, whose update had not run: the run goes on from 768 and ends at 1152, as unbroken
    settings = {"n_envs": 2, "eval_episodes": 2, "eval_freq": 400, "algorithm": {"n_steps": 32, "batch_size": 64}}
    path = tmp_path / "ppo.yaml"
    path.write_text(yaml.safe_dump(settings))
    out = tmp_path / "run"
    argv = ["train", "--algo", "ppo", "--timesteps", "1152", "--hyperparams", str(path), "--out", str(out)]
    killed_at_evaluation(monkeypatch, kill_at=2)
    assert main([*argv, "--no-progress-bar"]) == 130
    monkeypatch.undo()
    assert main(["train", "--resume", str(out), "--no-progress-bar"]) == 0
    assert json.loads((out / "evaluation.json").read_text())["timesteps"] == 1152


def test_a_finished_run_goes_on_to_a_larger_budget_with_its_replay_buffer(tmp_path, tiny_yaml, capsys):
    out = tmp_path / "run"
    argv = ["train", "--timesteps", "600", "--eval-freq", "400", "--hyperparams", tiny_yaml, "--out", str(out)]
    assert main([*argv, "--save-replay-buffer", "--no-progress-bar"]) == 0
    capsys.readouterr()
    assert main(["train", "--resume", str(out)]) == 2  # finished: nothing to go on with
    assert "has finished its 600 agent-steps; give --timesteps with a larger total" in capsys.readouterr().err
    assert main(["train", "--resume", str(out), "--timesteps", "300"]) == 2
    assert "is at 600 agent-steps, past a total budget of 300" in capsys.readouterr().err
    assert json.loads((out / "evaluation.json").read_text())["timesteps"] == 600  # refused runs lose nothing
    assert main(["train", "--resume", str(out), "--timesteps", "1200", "--no-progress-bar"]) == 0
    assert "empty replay buffer" not in capsys.readouterr().out
    extended = json.loads((out / "evaluation.json").read_text())
    assert extended["timesteps"] == HGATSAC.load(out / "model.zip").num_timesteps == 1200
    assert [h["timesteps"] for h in extended["history"]] == [402, 804]  # the schedule of an unbroken 1200 run
    assert yaml.safe_load((out / "hyperparams.yaml").read_text())["timesteps"] == 1200
    from stable_baselines3.common.save_util import load_from_pkl

    buffer = load_from_pkl(out / "replay_buffer.pkl")
    assert buffer.pos * buffer.n_envs == 1200  # the first 600 agent-steps' transitions kept


def test_a_run_on_a_learning_rate_schedule_refuses_a_new_budget(tmp_path, capsys):
    settings = {**TINY, "algorithm": {**TINY["algorithm"], "learning_rate": "lin_1e-3"}}
    out = tmp_path / "run"
    out.mkdir()
    (out / "hyperparams.yaml").write_text(yaml.safe_dump({**settings, "timesteps": 600}))
    assert main(["train", "--resume", str(out), "--timesteps", "1200"]) == 2
    assert "learning rate 'lin_1e-3' is a schedule over its 600 agent-steps" in capsys.readouterr().err


def test_a_learning_rate_of_lin_decays_to_zero_over_the_run_and_bad_text_is_one_clear_line(tmp_path, capsys):
    settings = {**TINY, "algorithm": {**TINY["algorithm"], "learning_rate": "lin_2e-3"}}
    (tmp_path / "lin.yaml").write_text(yaml.safe_dump(settings))
    out = tmp_path / "run"
    argv = ["train", "--timesteps", "600", "--hyperparams", str(tmp_path / "lin.yaml"), "--no-progress-bar"]
    assert main([*argv, "--out", str(out)]) == 0
    model = HGATSAC.load(out / "model.zip")
    assert model.lr_schedule(1.0) == 2e-3 and model.lr_schedule(0.25) == pytest.approx(5e-4)
    # the last update ran at the rate of its progress, the end of the schedule
    assert model.actor.optimizer.param_groups[0]["lr"] < 2e-4
    settings["algorithm"]["learning_rate"] = "1e-3"  # YAML reads 1e-3 as text: it is the number
    (tmp_path / "text.yaml").write_text(yaml.safe_dump(settings))
    text = ["train", "--timesteps", "300", "--hyperparams", str(tmp_path / "text.yaml"), "--no-progress-bar"]
    assert main([*text, "--out", str(out)]) == 0
    assert HGATSAC.load(out / "model.zip").lr_schedule(0.5) == 1e-3
    settings["algorithm"]["learning_rate"] = "fast"
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(settings))
    capsys.readouterr()
    assert main(["train", "--timesteps", "300", "--hyperparams", str(tmp_path / "bad.yaml")]) == 2
    assert "learning_rate 'fast': give a positive number, or lin_<number>" in capsys.readouterr().err


def test_shaping_with_another_discount_than_the_learners_is_one_clear_line(tmp_path, capsys):
    settings = {**TINY, "task": "pursuit", "env_kwargs": {"shaping": 10.0}}
    settings["algorithm"] = {**TINY["algorithm"], "gamma": 0.99}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(settings))
    assert main(["train", "--timesteps", "300", "--hyperparams", str(tmp_path / "bad.yaml")]) == 2
    err = capsys.readouterr().err
    assert "reward shaping assumes gamma 0.95 but the algorithm's gamma is 0.99" in err
    assert "set env_kwargs: {shaping_gamma: 0.99} too" in err


def test_an_out_folder_that_cannot_be_made_is_one_line_and_exit_code_2(tmp_path, tiny_yaml, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    argv = ["train", "--timesteps", "200", "--hyperparams", tiny_yaml, "--out", str(blocker / "run")]
    assert main([*argv, "--no-progress-bar"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"error: cannot create the run folder {blocker / 'run'}: Not a directory" in err


def test_checkpoints_hold_a_normaliser_and_the_replay_buffer_whole(tmp_path):
    import pickle

    from stable_baselines3 import SAC

    from sb3_hgat import GraphVecNormalize, make_vec_env
    from sb3_hgat.checkpoints import Checkpoints

    env = GraphVecNormalize(make_vec_env("navigation", 3, n_envs=1, seed=0))
    model = SAC("MlpPolicy", env, learning_starts=10, batch_size=8, buffer_size=1000, seed=0)
    saving = Checkpoints(10, str(tmp_path), "model", save_replay_buffer=True, save_vecnormalize=True)
    model.learn(60, callback=saving)  # 20 VecEnv steps of 3 agent slots: checkpoints at 30 and 60 agent-steps
    names = sorted(p.name for p in tmp_path.iterdir())  # no partial file left, one replay buffer kept
    assert names == [
        "model_30_steps.zip", "model_60_steps.zip", "model_replay_buffer_60_steps.pkl",
        "model_vecnormalize_30_steps.pkl", "model_vecnormalize_60_steps.pkl",
    ]  # fmt: skip
    restored = pickle.loads((tmp_path / "model_vecnormalize_60_steps.pkl").read_bytes())
    assert isinstance(restored, GraphVecNormalize) and restored.obs_rms.count == env.obs_rms.count


def test_an_error_that_is_no_configuration_error_keeps_its_type_and_traceback(monkeypatch, tmp_path):
    from sb3_hgat.experiment import load_model

    model = HGATSAC(
        "MlpPolicy", make_vec_env("navigation", 3, n_envs=1), policy_kwargs=TINY["algorithm"]["policy_kwargs"]
    )
    model.save(tmp_path / "model")

    def broken(*args, **kwargs):
        raise ValueError("a bug inside load")

    monkeypatch.setattr(HGATSAC, "load", broken)
    with pytest.raises(ValueError, match="a bug inside load") as raised:
        load_model(str(tmp_path / "model.zip"))
    assert not isinstance(raised.value, ConfigError)  # a bug is not reported as the user's settings


def test_render_without_the_render_extra_says_what_to_install(trained, monkeypatch, capsys):
    import builtins

    real_import = builtins.__import__

    def without_imageio(name, *args, **kwargs):
        if name.startswith("imageio"):
            raise ModuleNotFoundError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", without_imageio)
    assert main(["render", str(trained / "model.zip")]) == 2
    assert "render needs the render extra: pip install 'sb3-hgat[render]'" in capsys.readouterr().err


def test_a_run_given_a_time_limit_stops_at_a_checkpoint_and_resumes_to_an_unbroken_runs_count(
    tmp_path, tiny_yaml, capsys, monkeypatch
):
    from sb3_hgat.checkpoints import StopAt

    calls = []

    def clock() -> float:  # the limit comes at step 140: 840 agent-steps (2 games x 3 agents)
        calls.append(None)
        return time.time() + (3600 if len(calls) >= 140 else 0)

    monkeypatch.setattr(StopAt, "clock", staticmethod(clock))
    out = tmp_path / "run"
    argv = ["train", "--timesteps", "1200", "--eval-freq", "400", "--hyperparams", tiny_yaml, "--out", str(out)]
    assert main([*argv, "--save-replay-buffer", "--time-limit", "30", "--no-progress-bar"]) == 75
    assert (
        f"paused at 840 agent-steps (the time limit); to go on from its checkpoint: sb3-hgat train --resume {out}"
        in (capsys.readouterr().err)
    )
    assert not (out / "evaluation.json").exists()
    assert [p.name for p in (out / "checkpoints").glob("*.pkl")] == ["model_replay_buffer_840_steps.pkl"]
    monkeypatch.undo()
    assert main(["train", "--resume", str(out), "--no-progress-bar"]) == 0
    resumed = json.loads((out / "evaluation.json").read_text())
    assert resumed["timesteps"] == 1200 and [h["timesteps"] for h in resumed["history"]] == [402, 804]
    from stable_baselines3.common.save_util import load_from_pkl

    buffer = load_from_pkl(out / "replay_buffer.pkl")
    assert buffer.pos * buffer.n_envs == 1200  # every agent-step stored once, as in an unbroken run
    assert main([*argv, "--time-limit", "0"]) == 2
    assert "--time-limit is in minutes and must be positive, got 0.0" in capsys.readouterr().err


@pytest.mark.parametrize(("algo", "name"), [("hgatsac", "HGATSAC"), ("ppo", "PPO")])
def test_an_algorithm_setting_its_class_does_not_take_is_refused_with_the_ones_it_does(algo, name):
    from sb3_hgat.experiment import deep_update
    from sb3_hgat.models import new_model
    from sb3_hgat.settings import make_envs

    config = deep_update(DEFAULTS, {"algo": algo, "n_envs": 1, "algorithm": {"lr": 1e-3}})
    if algo == "ppo":
        config["algorithm"] = {"lr": 1e-3, "policy_kwargs": {"net_arch": [16]}}
    env = make_envs(config)
    with pytest.raises(
        ConfigError, match=rf"bad algorithm setting for {algo}: lr is not an argument of {name}; known: .*learning_rate"
    ):
        new_model(config, env, verbose=0)
