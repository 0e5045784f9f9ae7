"""BenchMARL's rows: its algorithms see our games unchanged, and our evaluate plays its policies."""

import json

import numpy as np
import pytest
import torch

pytest.importorskip("benchmarl", reason='BenchMARL is the optional [bench] extra: pip install -e ".[bench]"')

from benchmarl.experiment.callback import Callback  # noqa: E402
from tensordict import TensorDict  # noqa: E402
from tensordict.nn import TensorDictModule  # noqa: E402

from benchmarks import benchmarl_baselines as bench  # noqa: E402
from benchmarks.paper import minutes_to_go  # noqa: E402
from sb3_hgat.envs import make_vec_env  # noqa: E402
from sb3_hgat.training import TrainingPaused  # noqa: E402

SMALL = dict(  # BenchMARL's batches cut to a smoke run's few hundred frames
    on_policy_collected_frames_per_batch=100,
    on_policy_n_envs_per_worker=2,
    on_policy_minibatch_size=50,
    on_policy_n_minibatch_iters=2,
    off_policy_collected_frames_per_batch=100,
    off_policy_n_envs_per_worker=2,
    off_policy_n_optimizer_steps=5,
    off_policy_train_batch_size=32,
)


@pytest.mark.parametrize("task, n_agents", [("navigation", 3), ("pursuit", 3)])
def test_benchmarl_sees_the_cells_game_step_for_step(task, n_agents):
    """torchrl's wrapper over our game gives the observations, rewards and episode end of our
    VecEnv on the same seed and actions (pursuit: the prey is the scripted opponent in both)."""
    kwargs = {"action": "force", "success_bonus": 10.0} if task == "navigation" else {"action": "force"}
    wrapped = bench.benchmarl_task(task, n_agents, kwargs).get_env_fun(1, True, 0, "cpu")()
    ours = make_vec_env(task, n_agents, n_envs=1, seed=0, **kwargs)
    assert wrapped.group_map == {bench.GROUP: ours.controlled}
    td = wrapped.reset(seed=0)  # the seed of our first game: the same start
    obs = ours.reset()
    np.testing.assert_allclose(td[bench.GROUP, "observation"].numpy(), obs, rtol=1e-6)
    rng = np.random.default_rng(0)
    for step in range(ours.get_attr("max_cycles")[0]):
        actions = rng.uniform(-1, 1, (n_agents, 2)).astype(np.float32)
        td[bench.GROUP, "action"] = torch.as_tensor(actions)
        td = wrapped.step(td)["next"]
        obs, rewards, dones, _ = ours.step(actions)
        np.testing.assert_allclose(td[bench.GROUP, "reward"].numpy().ravel(), rewards, rtol=1e-5, atol=1e-6)
        assert bool(td["done"]) == bool(dones[0]), f"the episode ends at another step ({step + 1})"
        if not dones[0]:
            np.testing.assert_allclose(td[bench.GROUP, "observation"].numpy(), obs, rtol=1e-5, atol=1e-6)
    assert dones.all()


def test_predict_gives_each_agent_slot_its_own_action():
    """A policy that acts with its observation's first two features: predict's rows must come
    back in our VecEnv's slot order (game * n_agents + agent)."""
    policy = TensorDictModule(
        lambda obs: obs[..., :2], in_keys=[(bench.GROUP, "observation")], out_keys=[(bench.GROUP, "action")]
    )
    env = make_vec_env("navigation", 3, n_envs=4, seed=0, action="force")
    rows = env.reset()
    actions, _ = bench.BenchMARLPolicy(policy, 3, env.action_space).predict(rows)
    np.testing.assert_array_equal(actions, rows[:, :2])
    with pytest.raises(ValueError, match="agent slots"):
        bench.BenchMARLPolicy(policy, 3, env.action_space).predict(rows[:5])


def test_a_run_writes_a_cell_the_tables_can_adopt(tmp_path):
    summary = bench.run("masac", "navigation", 3, 0, "smoke", tmp_path / "results", tmp_path / "runs", SMALL)
    written = json.loads((tmp_path / "results/paper_runs/smoke/benchmarl_masac-navigation3-seed0.json").read_text())
    assert written == json.loads(json.dumps(summary))
    assert written["timesteps"] == 600 and written["n_episodes"] == 4 and written["eval_seed"] == 10_000
    assert [h["timesteps"] for h in written["history"]] == [300, 600]
    assert written["provenance"]["versions"]["benchmarl"] != "not installed"
    assert written["settings"]["benchmarl"]["experiment"]["gamma"] == 0.95  # the cell's discount


def test_bad_cells_and_algorithms_are_refused_with_the_fix(tmp_path):
    with pytest.raises(SystemExit):
        bench.main(["--cells", "navigation"])
    with pytest.raises(ValueError, match="not one of BenchMARL's"):
        bench.algorithm_config("qmix")
    with pytest.raises(ValueError, match="has no setting 'max_frames'"):
        bench.experiment_config(100, 0.95, tmp_path, {"max_frames": 1})


class Killed(Exception):
    """What a session's end does to a run, in a test."""


class KillAtIteration(Callback):
    """A BenchMARL callback that kills the run when its ``iteration``-th collection comes in."""

    def __init__(self, iteration: int) -> None:
        super().__init__()
        self.iteration = iteration

    def __getstate__(self):  # BenchMARL pickles its callbacks, the experiment left out
        return {"iteration": self.iteration}

    def on_batch_collected(self, batch):
        if self.experiment.n_iters_performed == self.iteration:
            raise Killed


class BufferAtStart(Callback):
    """Records how much the replay buffer holds when a run's first batch after its start comes in."""

    seen: list[int] = []

    def on_batch_collected(self, batch):
        self.seen.append(len(self.experiment.replay_buffers[bench.GROUP]))

    def __getstate__(self):
        return {}


@pytest.mark.parametrize("algo", ["masac", "mappo"])
def test_a_killed_run_goes_on_from_its_last_checkpoint(algo, tmp_path):
    """Killed in its second iteration, the run starts again from the first one's checkpoint (a
    newest one cut short by the kill is skipped), keeps the evaluation made before the kill, and
    finishes with the budget and curve of a run never stopped; the checkpoints go when it is done."""
    results, runs = tmp_path / "results", tmp_path / "runs"
    every_iteration = dict(SMALL, checkpoint_interval=100)  # off-policy runs checkpoint every 5 by default
    with pytest.raises(Killed):
        bench.run(algo, "navigation", 3, 0, "smoke", results, runs, every_iteration, callbacks=[KillAtIteration(1)])
    folder = runs / "benchmarl/smoke/" / bench.run_name(algo, "navigation", 3, 0)
    (saved,) = bench.checkpoints(folder)
    assert saved.name == "checkpoint_100.pt"
    torn = saved.with_name("checkpoint_200.pt")
    torn.write_bytes(saved.read_bytes()[:1000])  # a newer checkpoint the kill cut short
    filled = torch.load(saved, weights_only=False)[bench.Evaluations.KEY]["buffers"]
    assert {k: len(v["done"]) for k, v in filled.items()} == ({} if algo == "mappo" else {bench.GROUP: 100})
    for group in filled.values():  # the filled rows only, not the buffer's million (torch.save writes a view's storage)
        leaves = TensorDict(group).values(include_nested=True, leaves_only=True)
        assert all(leaf.untyped_storage().nbytes() == leaf.numel() * leaf.element_size() for leaf in leaves)
    BufferAtStart.seen.clear()
    summary = bench.run(algo, "navigation", 3, 0, "smoke", results, runs, every_iteration, callbacks=[BufferAtStart()])
    if algo == "masac":  # the resumed run samples from what the first attempt collected
        assert BufferAtStart.seen[0] == 100
    assert summary["resumed_from_frames"] == 100 and summary["timesteps"] == 600
    assert [h["timesteps"] for h in summary["history"]] == [300, 600]
    assert bench.checkpoints(folder) == [] and (folder / "policy.pt").is_file()


def test_a_run_past_its_stop_time_pauses_at_a_checkpoint_and_goes_on_from_it(tmp_path):
    """Given a ``stop_at`` already past, the run writes a checkpoint at its first iteration's end
    and stops before the next trains, with no JSON; started again it goes on from there to the
    budget and curve of a run never stopped, its checkpoint schedule as BenchMARL's was."""
    results, runs = tmp_path / "results", tmp_path / "runs"
    with pytest.raises(TrainingPaused) as paused:
        bench.run("masac", "navigation", 3, 0, "smoke", results, runs, SMALL, stop_at=0.0)
    assert paused.value.steps == 300  # the first iteration's 100 frames of 3 agents
    folder = runs / "benchmarl/smoke/" / bench.run_name("masac", "navigation", 3, 0)
    assert [c.name for c in bench.checkpoints(folder)] == ["checkpoint_100.pt"]  # not BenchMARL's every 500
    assert not (results / "paper_runs").exists()
    to_go = minutes_to_go(("benchmarl_masac", "navigation", 3, 0, "smoke", "benchmarl"), runs)  # --plan's, grid's
    assert to_go is not None and to_go[1:] == (300, 600) and to_go[0] > 0  # at the pace its checkpoint kept
    summary = bench.run("masac", "navigation", 3, 0, "smoke", results, runs, SMALL)
    assert summary["resumed_from_frames"] == 100 and summary["timesteps"] == 600
    assert [h["timesteps"] for h in summary["history"]] == [300, 600]
    assert summary["settings"]["benchmarl"]["experiment"]["checkpoint_interval"] == 500


def test_the_grid_queues_and_runs_benchmarls_rows_as_its_own(tmp_path, monkeypatch, capsys):
    """``benchmarks.grid`` takes BenchMARL's methods like the project's: queued once, run by a
    worker through BenchMARL, collected where ``--aggregate-only`` reads them."""
    from benchmarks import grid

    small = bench.run
    # the worker's, in this process
    monkeypatch.setattr(bench, "run", lambda *args, **kwargs: small(*args, overrides=SMALL, **kwargs))
    results, runs, storage = tmp_path / "results", tmp_path / "runs", str(tmp_path / "grid.log")
    argv = ["--storage", storage, "--budget", "smoke", "--tasks", "navigation3", "--seeds", "0"]
    argv += ["--methods", "benchmarl_mappo", "sac", "--results", str(results), "--runs", str(runs)]
    grid.main(["submit", *argv])
    grid.main(["submit", *argv])  # queued already: nothing new
    out = capsys.readouterr().out
    assert "queued 2 runs: benchmarl_mappo-navigation3-seed0, sac-navigation3-seed0" in out
    assert "queued 0 runs" in out
    grid.main(["work", *argv])
    (results / "paper_runs" / "smoke" / "benchmarl_mappo-navigation3-seed0.json").unlink()
    grid.main(["collect", *argv])  # the trial's result is the run's JSON
    written = json.loads((results / "paper_runs/smoke/benchmarl_mappo-navigation3-seed0.json").read_text())
    assert written["algo"] == "benchmarl_mappo" and written["timesteps"] == 600 and written["provenance"]["commit"]
    assert "this worker finished 2 runs" in capsys.readouterr().out
