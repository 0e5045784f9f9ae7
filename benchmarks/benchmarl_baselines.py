"""BenchMARL's own MAPPO, MASAC, MADDPG and IPPO on our task envs, scored by our ``evaluate``.

    pip install -e ".[bench]"
    python -m benchmarks.benchmarl_baselines --algos mappo masac maddpg --cells navigation3 --seeds 0 1 2

A maintained library's baselines beside our re-implementations: each run trains one of BenchMARL's
algorithms (Bettini et al., TorchRL) on a Table 1 cell's env through torchrl's
``PettingZooWrapper`` over an instance of our ``ParallelEnv`` (so reward, action, success bonus and
episode end are the cell's; the lookup by name, which fails on PettingZoo 1.28, is never used),
then plays the final policy through :class:`BenchMARLPolicy`, which gives it SB3's ``predict``, on
the same held-out games as every other row (``sb3_hgat.evaluate``, seeds 10000+). The run JSON
goes where ``benchmarks.paper`` reads the cells (``benchmarl_<algo>-<task><N>-seed<s>.json``).

BenchMARL's defaults hold (its ``base_experiment.yaml``, algorithm YAMLs and its 2 x 256 MLP for
actor and critic), except what the cell fixes: the budget (the cell's agent-steps, as BenchMARL's
team frames), the episode length (the env's), the discount (the shared settings' 0.95: pursuit's
shaping is defined with it), the CPU, and no logger, video or BenchMARL evaluation (our
evaluations every ``eval_freq`` agent-steps on the evaluation games give the learning curve).

A run killed mid-way (a session's end) goes on from its last checkpoint when it is started again;
one given a ``stop_at`` stops at a checkpoint before then (:class:`PauseOnTime`), to go on in a
later piece (``benchmarks.grid work --time-limit M --in-pieces``).
BenchMARL checkpoints (the last two kept) hold the models, our learning curve and the kept
wall-clock; an off-policy run's (MASAC, MADDPG) also the filled part of its replay buffer, which
it needs to go on as it was (BenchMARL's own buffer record is its whole preallocated storage, a
million frames whatever the run has collected), so those checkpoint every
``OFF_POLICY_CHECKPOINT_EVERY`` iterations, an on-policy run every iteration. A finished run
keeps its final policy (``policy.pt``) and drops the checkpoints.
"""

from __future__ import annotations

import argparse
import copy
import json
import pickle
import re
import shutil
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from pettingzoo import ParallelEnv
from tensordict import TensorDict

try:
    from benchmarl.algorithms import IppoConfig, MaddpgConfig, MappoConfig, MasacConfig
    from benchmarl.environments.pettingzoo.common import PettingZooClass
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.experiment.callback import Callback
    from benchmarl.models.mlp import MlpConfig
    from torchrl.envs import PettingZooWrapper
    from torchrl.envs.utils import ExplorationType, set_exploration_type
except ImportError as error:  # an optional extra: the library never needs it
    raise ImportError(f'benchmarks.benchmarl_baselines needs BenchMARL ({error}): pip install -e ".[bench]"') from error

from benchmarks.attempts import BENCHMARL_KEPT
from benchmarks.attempts import benchmarl_checkpoints as checkpoints
from benchmarks.paper import BENCHMARL_METHODS, RESULTS, as_written, cell_config
from sb3_hgat.evaluation import evaluate
from sb3_hgat.provenance import cpu_model, provenance
from sb3_hgat.registry import make_env, task_spec
from sb3_hgat.settings import EVAL_SEED, make_eval_envs
from sb3_hgat.training import TrainingPaused

PREFIX = "benchmarl_"  # a BenchMARL row's method name in the tables: benchmarl_mappo, ...
ALGORITHMS = tuple(m.removeprefix(PREFIX) for m in BENCHMARL_METHODS)
OFF_POLICY_CHECKPOINT_EVERY = 5  # iterations (6000 frames each by default) between checkpoints with a buffer
GROUP = "team"  # the one group of controlled agents (BenchMARL shares the policy within a group)
PACKAGES = ("benchmarl", "torchrl", "tensordict")


class ControlledTeam(ParallelEnv):
    """A PettingZoo parallel env of the controlled agents only: the others (pursuit's prey) act
    through the game's ``default_opponent``, as in :class:`sb3_hgat.vec_env.MultiAgentVecEnv`."""

    def __init__(self, env: Any, controlled: Callable[[str], bool]) -> None:
        self.env = env
        self.possible_agents = [a for a in env.possible_agents if controlled(a)]
        self.others = [a for a in env.possible_agents if not controlled(a)]
        if self.others and getattr(env, "default_opponent", None) is None:
            raise ValueError(f"agents {self.others} are not controlled and the env has no default_opponent")
        self.agents: list[str] = []
        self.metadata = env.metadata
        self.render_mode = getattr(env, "render_mode", None)
        self._observations: dict[str, np.ndarray] = {}

    def observation_space(self, agent: str) -> Any:
        return self.env.observation_space(agent)

    def action_space(self, agent: str) -> Any:
        return self.env.action_space(agent)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        self._observations, infos = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return self._team(self._observations), self._team(infos)

    def step(self, actions: Mapping[str, np.ndarray]) -> tuple[dict, ...]:
        actions = dict(actions)
        if self.others:
            actions.update(self.env.default_opponent(self.env, {a: self._observations[a] for a in self.others}))
        self._observations, *rest = self.env.step(actions)
        outputs = [self._team(self._observations), *map(self._team, rest)]
        self.agents = [a for a in self.agents if a in self.env.agents]
        return tuple(outputs)

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def state(self) -> np.ndarray:
        raise NotImplementedError("our tasks have no global state: BenchMARL's critics take the observations")

    def _team(self, per_agent: dict) -> dict:
        return {a: per_agent[a] for a in self.possible_agents if a in per_agent}


def team_env(task: str, n_agents: int, env_kwargs: dict[str, Any]) -> ControlledTeam:
    spec = task_spec(task)
    return ControlledTeam(make_env(task, n_agents, **env_kwargs), spec.is_controlled())


class GraphTask(PettingZooClass):
    """A BenchMARL task whose env is torchrl's wrapper over one of our games (``config``: the
    task, team size, env settings and episode length), all controlled agents in one group."""

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None, device: Any) -> Callable:
        config = copy.deepcopy(self.config)

        def build() -> PettingZooWrapper:
            game = team_env(config["task"], config["n_agents"], config["env_kwargs"])
            group_map = {GROUP: list(game.possible_agents)}
            return PettingZooWrapper(env=game, group_map=group_map, categorical_actions=True, seed=seed, device=device)

        return build

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_state(self) -> bool:
        return False

    def max_steps(self, env: Any) -> int:
        return int(self.config["max_cycles"])

    @staticmethod
    def env_name() -> str:
        return "sb3_hgat"


def benchmarl_task(task: str, n_agents: int, env_kwargs: dict[str, Any]) -> GraphTask:
    probe = team_env(task, n_agents, env_kwargs)
    config = {"task": task, "n_agents": n_agents, "env_kwargs": env_kwargs, "max_cycles": probe.env.max_cycles}
    return GraphTask(name=f"{task.upper()}{n_agents}", config=config)


class BenchMARLPolicy:
    """A trained BenchMARL policy with SB3's ``predict`` over our team VecEnv's rows (one per
    agent slot, ``game * n_agents + agent``), so that ``sb3_hgat.evaluate`` plays it."""

    def __init__(self, policy: Any, n_agents: int, action_space: Any) -> None:
        self.policy, self.n_agents, self.action_space = policy, n_agents, action_space

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic: bool = True
    ) -> tuple[np.ndarray, None]:
        rows = np.asarray(observation, dtype=np.float32)
        if rows.ndim != 2 or rows.shape[0] % self.n_agents:
            raise ValueError(
                f"predict takes (games * {self.n_agents} agent slots, features) rows, got shape {rows.shape}"
            )
        games = torch.as_tensor(rows).reshape(-1, self.n_agents, rows.shape[1])
        batch = TensorDict(
            {GROUP: TensorDict({"observation": games}, batch_size=games.shape[:2])}, batch_size=games.shape[:1]
        )
        mode = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
        with torch.no_grad(), set_exploration_type(mode):
            actions = self.policy(batch)[GROUP, "action"]
        return actions.reshape(rows.shape[0], -1).numpy(), None


def algorithm_config(algo: str) -> Any:
    configs = {"mappo": MappoConfig, "masac": MasacConfig, "maddpg": MaddpgConfig, "ippo": IppoConfig}
    if algo not in configs:
        raise ValueError(f"algo {algo!r} is not one of BenchMARL's here: {', '.join(configs)}")
    return configs[algo].get_from_yaml()


def experiment_config(frames: int, gamma: float, out: Path, overrides: dict[str, Any] | None = None) -> Any:
    """BenchMARL's default experiment, with what a cell fixes (see the module's docstring)."""
    config = ExperimentConfig.get_from_yaml()
    fixed = dict(
        max_n_frames=frames,
        gamma=gamma,
        sampling_device="cpu",
        train_device="cpu",
        buffer_device="cpu",
        loggers=[],
        render=False,
        evaluation=False,
        create_json=False,
        checkpoint_at_end=False,
        checkpoint_interval=0,  # set by checkpointed() unless overridden
        keep_checkpoints_num=2,  # the one before the newest, should a kill cut the newest short
        exclude_buffer_from_checkpoint=True,  # the filled part goes in instead (Evaluations)
        save_folder=str(out),
    )
    for key, value in {**fixed, **(overrides or {})}.items():
        if not hasattr(config, key):
            raise ValueError(f"BenchMARL's ExperimentConfig has no setting {key!r}")
        setattr(config, key, value)
    return config


def checkpointed(config: Any, on_policy: bool) -> Any:
    """``config`` with its checkpoints' interval (see the module's docstring) unless it sets one."""
    if config.checkpoint_interval == 0:
        every = 1 if on_policy else OFF_POLICY_CHECKPOINT_EVERY
        config.checkpoint_interval = every * config.collected_frames_per_batch(on_policy)
    return config


class Evaluations(Callback):
    """Our evaluation every ``eval_freq`` agent-steps on the evaluation games: the learning curve."""

    KEY = BENCHMARL_KEPT  # its part of a BenchMARL checkpoint

    def __init__(self, env: Any, n_agents: int, eval_freq: int, episodes: int, history: list, label: str) -> None:
        super().__init__()
        self.env, self.n_agents, self.eval_freq, self.episodes = env, n_agents, eval_freq, episodes
        self.history, self.label = history, label
        self.kept_seconds, self.started = 0.0, time.perf_counter()

    def __getstate__(self) -> dict[str, Any]:  # BenchMARL pickles its callbacks; the games stay out
        return {k: v for k, v in self.__dict__.items() if k not in ("env", "experiment")}

    def seconds(self) -> float:
        """The run's wall-clock up to now: this attempt's and, where it resumed, the kept part of those before."""
        return self.kept_seconds + time.perf_counter() - self.started

    def on_state_dict(self, state_dict: dict[str, Any]) -> None:
        buffers = {}
        if not self.experiment.on_policy:  # what the buffers hold (in the order written until the storage wraps)
            # as plain tensors: BenchMARL loads checkpoints with torch.load's weights_only; cloned, since
            # torch.save writes a view's whole storage (the buffer's million rows, filled or not)
            buffers = {
                g: b.storage[: len(b)].clone().to_dict() for g, b in self.experiment.replay_buffers.items() if len(b)
            }
        state_dict[self.KEY] = {"history": list(self.history), "seconds": self.seconds(), "buffers": buffers}

    def on_load_state_dict(self, state_dict: dict[str, Any]) -> None:
        kept = state_dict.get(self.KEY)
        if kept is None:
            raise ValueError("the checkpoint holds no learning curve: it is not one of this script's runs")
        self.history[:] = kept["history"]
        self.kept_seconds, self.started = kept["seconds"], time.perf_counter()
        for group, data in kept["buffers"].items():
            filled = len(next(iter(TensorDict(data).values(include_nested=True, leaves_only=True))))
            self.experiment.replay_buffers[group].extend(TensorDict(data, batch_size=[filled]))

    def on_train_end(self, training_td: Any, group: str) -> None:
        steps = self.experiment.total_frames * self.n_agents
        last = self.history[-1]["timesteps"] if self.history else 0
        if steps // self.eval_freq > last // self.eval_freq:
            self.env.seed(EVAL_SEED)
            result = evaluate(
                BenchMARLPolicy(self.experiment.policy, self.n_agents, self.env.action_space), self.env, self.episodes
            )
            self.history.append({"timesteps": int(steps), **result.as_dict()})
            print(f"{self.label}: {steps} agent-steps: {result}", flush=True)


class PauseOnTime(Callback):
    """Stop a run at its last checkpoint before ``stop_at`` (a ``time.time()``): when the iteration
    under way would leave no time for another, its end writes a checkpoint (BenchMARL's interval set
    to one iteration, then back), and the next iteration raises :class:`TrainingPaused` before it trains."""

    def __init__(self, stop_at: float, out: Path, n_agents: int) -> None:
        super().__init__()
        self.stop_at, self.out, self.n_agents = stop_at, out, n_agents
        self.last_batch: float | None = None  # when the iteration before began
        self.interval: int | None = None  # BenchMARL's, while a checkpoint is asked for
        self.saved_frames: int | None = None

    def __getstate__(self) -> dict[str, Any]:  # BenchMARL pickles its callbacks, the experiment left out
        return {k: v for k, v in self.__dict__.items() if k != "experiment"}

    def on_batch_collected(self, batch: Any) -> None:
        if self.saved_frames is not None:
            raise TrainingPaused(self.out, self.saved_frames * self.n_agents)
        now = time.time()
        iteration = 0.0 if self.last_batch is None else now - self.last_batch
        self.last_batch = now
        if self.interval is None and now + 2 * iteration >= self.stop_at:  # this one ends the last in time
            config = self.experiment.config
            self.interval = config.checkpoint_interval
            config.checkpoint_interval = config.collected_frames_per_batch(self.experiment.on_policy)

    def on_state_dict(self, state_dict: dict[str, Any]) -> None:
        if self.interval is not None:  # the checkpoint asked for: the schedule as it was, the run to stop
            self.experiment.config.checkpoint_interval = self.interval
            self.saved_frames = self.experiment.total_frames


def run_name(algo: str, task: str, n_agents: int, seed: int) -> str:
    return f"{PREFIX}{algo}-{task}{n_agents}-seed{seed}"


def run(
    algo: str,
    task: str,
    n_agents: int,
    seed: int,
    budget: str = "laptop",
    results: Path = RESULTS,
    runs: Path = Path("runs"),
    overrides: dict[str, Any] | None = None,
    callbacks: list[Any] | None = None,
    stop_at: float | None = None,
) -> dict[str, Any]:
    """Train BenchMARL's ``algo`` on the cell, evaluate it as every other row is, write its JSON;
    a run folder with checkpoints goes on from the newest one that loads.

    ``overrides`` change BenchMARL's experiment settings (the smoke test's small batches);
    ``callbacks`` are BenchMARL callbacks added to the run's own. With ``stop_at`` (a
    ``time.time()``) a run still training then has stopped at a checkpoint before it and raises
    :class:`sb3_hgat.training.TrainingPaused`, writing no JSON."""
    torch.set_num_threads(1)
    cell = cell_config("sac", task, n_agents, seed, budget)  # the cell's task, env, budget and evaluation
    frames = cell["timesteps"] // n_agents
    out = runs / "benchmarl" / budget / run_name(algo, task, n_agents, seed)
    out.mkdir(parents=True, exist_ok=True)
    eval_env = make_eval_envs(cell, cell["eval_episodes"])
    bm_task = benchmarl_task(task, n_agents, cell["env_kwargs"])
    history: list[dict[str, Any]] = []
    evaluations = Evaluations(eval_env, n_agents, cell["eval_freq"], cell["eval_episodes"], history, out.name)
    algorithm = algorithm_config(algo)
    config = checkpointed(experiment_config(frames, cell["algorithm"]["gamma"], out, overrides), algorithm.on_policy())
    pause = [] if stop_at is None else [PauseOnTime(stop_at, out, n_agents)]
    experiment, resumed_from = None, None
    for checkpoint in [*checkpoints(out), None]:  # the newest that loads; None: from the start
        config.restore_file = None if checkpoint is None else str(checkpoint)
        try:
            experiment = Experiment(
                task=bm_task,
                algorithm_config=algorithm,
                model_config=MlpConfig.get_from_yaml(),
                critic_model_config=MlpConfig.get_from_yaml(),
                seed=seed,
                config=config,
                callbacks=[evaluations, *pause, *(callbacks or [])],
            )
        except (RuntimeError, EOFError, pickle.UnpicklingError) as error:  # cut short by a kill mid-write
            print(f"{out.name}: {checkpoint} does not load ({error}); trying the one before", flush=True)
            continue
        resumed_from = checkpoint
        break
    assert experiment is not None
    if resumed_from is not None:
        print(f"{out.name}: going on from {resumed_from.name} ({experiment.total_frames} frames)", flush=True)
    experiment.run()
    seconds = evaluations.seconds()
    torch.save(experiment.policy.state_dict(), out / "policy.pt")
    eval_env.seed(EVAL_SEED)
    result = evaluate(
        BenchMARLPolicy(experiment.policy, n_agents, eval_env.action_space), eval_env, cell["eval_episodes"]
    )
    settings = as_written({k: v for k, v in cell.items() if k != "algorithm"})
    settings.update(
        algo=PREFIX + algo, benchmarl={"experiment": _plain(config), "algorithm": _plain(experiment.algorithm_config)}
    )
    record = provenance(PACKAGES)
    summary = {
        **result.as_dict(),
        "task": task,
        "n_agents": n_agents,
        "algo": PREFIX + algo,
        "timesteps": int(experiment.total_frames * n_agents),
        "train_seconds": round(seconds, 1),
        "resumed_from_frames": None if resumed_from is None else int(resumed_from.stem.removeprefix("checkpoint_")),
        "eval_seed": EVAL_SEED,
        "history": history,
        "seed": seed,
        "budget": budget,
        "minutes": seconds / 60,
        "cpus": [cpu_model()],
        "settings": settings,
        "provenance": record,
    }
    path = results / "paper_runs" / budget / f"{run_name(algo, task, n_agents, seed)}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(summary, indent=2))
    for folder in {checkpoint.parents[1] for checkpoint in checkpoints(out)}:  # done: the JSON and policy.pt stay
        shutil.rmtree(folder)
    return summary


def _plain(config: Any) -> dict[str, Any]:
    """A BenchMARL config dataclass as JSON-able values (the run's record of what it learned with)."""
    from dataclasses import asdict

    return json.loads(json.dumps(asdict(config), default=str))


def parse_cell(name: str) -> tuple[str, int]:
    match = re.fullmatch(r"([a-z_]+?)(\d+)", name)
    if match is None:
        raise argparse.ArgumentTypeError(
            f"a cell is a task and its team size, like navigation3 or pursuit4; got {name!r}"
        )
    task, n = match.group(1), int(match.group(2))
    try:
        task_spec(task)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return task, n


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algos", nargs="+", default=["mappo", "masac", "maddpg"], choices=ALGORITHMS)
    parser.add_argument("--cells", nargs="+", type=parse_cell, default=[("navigation", 3)], metavar="CELL")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--budget", default="laptop", choices=["smoke", "laptop", "paper"])
    parser.add_argument("--results", type=Path, default=RESULTS, help="where the run JSONs go")
    parser.add_argument("--runs", type=Path, default=Path("runs"), help="where BenchMARL's run folders go")
    parser.add_argument("--redo", action="store_true", help="run cells that already have a JSON again")
    args = parser.parse_args(argv)
    for task, n in args.cells:
        for algo in args.algos:
            for seed in args.seeds:
                name = run_name(algo, task, n, seed)
                if (args.results / "paper_runs" / args.budget / f"{name}.json").is_file() and not args.redo:
                    print(f"{name}: done already (--redo runs it again)")
                    continue
                summary = run(algo, task, n, seed, args.budget, args.results, args.runs)
                print(f"{name}: S% {100 * summary['success_rate']:.0f} in {summary['minutes']:.1f} min", flush=True)


if __name__ == "__main__":
    main()
