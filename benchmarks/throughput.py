"""Throughput, measured as ratios against baselines run in the same process, on one thread.

    python -m benchmarks.throughput env [--seconds 2]                 # -> benchmarks/results/env_throughput.md
    python -m benchmarks.throughput train [--steps 20] [--threads 1 2] # -> benchmarks/results/train_throughput.md
    python -m benchmarks.throughput profile                           # -> benchmarks/results/train_profile.md
    python -m benchmarks.throughput split [--steps 200]               # -> benchmarks/results/run_split.md

``env``: agent-steps per second of the env layer (on ``sb3_hgat.physics`` and on MPE2's own world
step) vs the SuperSuit recipe vs a bare MPE2 loop, all stepping ``simple_spread_v3`` (navigation)
with the same continuous random actions; and every task's layer at 8 games, on either step.
``train``: gradient steps per second of HGATSAC vs SB3's ``SAC("MlpPolicy")`` on the same VecEnv,
the same replay contents, the same batch size (agent rows) and the same torch thread count.
``profile``: torch.profiler's table of one HGATSAC update at the paper's sizes, by operator.
``split``: a training run's VecEnv step on each task's recipe, split into the update, the rollout
action, the env step and SB3's bookkeeping, so that a speed-up is sought where the time is.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from benchmarks.attempts import cpu_model

RESULTS = Path(__file__).parent / "results"


def _rate(step: Callable[[], None], per_call: int, seconds: float) -> float:
    """Agent-steps per second of ``step``, timed for about ``seconds``."""
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        step()
        calls += 1
    return calls * per_call / (time.perf_counter() - start)


def bare_mpe2(n_agents: int, n_envs: int) -> tuple[Callable[[], None], int]:
    """MPE2's own parallel env, games stepped one after another, reset on episode end."""
    from mpe2 import simple_spread_v3

    games = [simple_spread_v3.parallel_env(N=n_agents, continuous_actions=True) for _ in range(n_envs)]
    for g, game in enumerate(games):
        game.reset(seed=g)
    rng = np.random.default_rng(0)
    names = games[0].possible_agents

    def step() -> None:
        actions = rng.random((n_envs, n_agents, 5), dtype=np.float32)
        for g, game in enumerate(games):
            _, _, terminated, truncated, _ = game.step(dict(zip(names, actions[g])))
            if any(truncated.values()) or any(terminated.values()):
                game.reset()

    return step, n_envs * n_agents


def _vec_stepper(venv) -> tuple[Callable[[], None], int]:
    venv.reset()
    rng = np.random.default_rng(0)
    space = venv.action_space
    shape = (venv.num_envs, *space.shape)
    return lambda: venv.step(rng.uniform(space.low, space.high, shape).astype(np.float32)), venv.num_envs


def supersuit(n_agents: int, n_envs: int) -> tuple[Callable[[], None], int]:
    """The PettingZoo/SuperSuit recipe: ``pettingzoo_env_to_vec_env_v1`` + ``concat_vec_envs_v1``."""
    import supersuit as ss
    from mpe2 import simple_spread_v3

    env = ss.pettingzoo_env_to_vec_env_v1(simple_spread_v3.parallel_env(N=n_agents, continuous_actions=True))
    return _vec_stepper(ss.concat_vec_envs_v1(env, n_envs, num_cpus=0, base_class="stable_baselines3"))


def ours(n_agents: int, n_envs: int, task: str = "navigation") -> tuple[Callable[[], None], int]:
    """``sb3_hgat.envs.make_vec_env(task)``: graph observations, success, SB3 infos, the array physics."""
    from sb3_hgat.envs import make_vec_env

    return _vec_stepper(make_vec_env(task, n_agents, n_envs=n_envs, seed=0))


def ours_on_mpe2_step(n_agents: int, n_envs: int, task: str = "navigation") -> tuple[Callable[[], None], int]:
    """The same VecEnv stepping MPE2's own ``World.step`` and scenario rewards (the code before
    :mod:`sb3_hgat.physics`)."""
    from unittest import mock

    from sb3_hgat.envs import make_vec_env

    with mock.patch("sb3_hgat.mpe.unsupported", lambda raw: "measuring MPE2's own step"):
        return _vec_stepper(make_vec_env(task, n_agents, n_envs=n_envs, seed=0))


def best_of(timers: dict[str, Callable[[], float]], rounds: int = 3) -> dict[str, float]:
    """Run the timers in turn, ``rounds`` times, and keep each one's best rate, so that a slow
    spell of the machine does not land on one of them only."""
    best = dict.fromkeys(timers, 0.0)
    for _ in range(rounds):
        for name, timer in timers.items():
            best[name] = max(best[name], timer())
    return best


def markdown_table(header: list[str], rows: list[str]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|", *rows]


def timed(makers: dict[str, Callable[[], tuple[Callable[[], None], int]]], seconds: float, rounds: int) -> dict:
    """Each maker's stepper, warmed up, then timed in interleaved rounds: the best rate of each."""
    timers = {}
    for name, make in makers.items():
        step, per_call = make()
        for _ in range(10):  # warm-up
            step()
        timers[name] = lambda step=step, per_call=per_call: _rate(step, per_call, seconds / rounds)
    return best_of(timers, rounds)


def env_table(seconds: float, rounds: int = 3) -> str:
    rows, overheads = [], []
    for n_agents in (3, 7, 15):
        for n_envs in (1, 8, 32):
            makers = {f.__name__: partial(f, n_agents, n_envs) for f in (bare_mpe2, supersuit, ours_on_mpe2_step, ours)}
            best = timed(makers, seconds, rounds)
            bare, ss_rate, before, our_rate = (best[name] for name in makers)
            if n_agents == 3:
                overheads.append(bare / our_rate - 1)
            rows.append(
                f"| {n_agents} | {n_envs} | {bare:,.0f} | {ss_rate:,.0f} | {before:,.0f} | {our_rate:,.0f} "
                f"| {ss_rate / bare:.2f} | {our_rate / bare:.2f} |"
            )
            print(rows[-1], flush=True)
    header = [
        *("N", "n_envs", "bare MPE2", "SuperSuit", "sb3_hgat, MPE2's step", "sb3_hgat"),
        *("SuperSuit / bare", "sb3_hgat / bare"),
    ]
    return "\n".join(
        [
            *markdown_table(header, rows),
            "",
            f"Time per agent-step of the layer against the bare MPE2 loop at N = 3 (graph observations "
            f"included; negative is faster): {min(overheads):+.0%} to {max(overheads):+.0%}.",
        ]
    )


TASK_SIZES = (("navigation", 3), ("line", 5), ("polygon", 4), ("pursuit", 4), ("navigation", 7), ("navigation", 15))


def task_table(seconds: float, rounds: int = 3, n_envs: int = 8) -> str:
    """Every task's VecEnv at the training runs' 8 games: MPE2's step against the array physics."""
    rows = []
    for task, n_agents in TASK_SIZES:
        makers = {f.__name__: partial(f, n_agents, n_envs, task) for f in (ours_on_mpe2_step, ours)}
        best = timed(makers, seconds, rounds)
        before, after = best["ours_on_mpe2_step"], best["ours"]
        rows.append(f"| {task} | {n_agents} | {before:,.0f} | {after:,.0f} | {after / before:.1f} |")
        print(rows[-1], flush=True)
    header = ["task", "N", "MPE2's world step and rewards", "sb3_hgat.physics", "speed-up"]
    return "\n".join(markdown_table(header, rows))


def gradient_steps_per_second(model, steps: int, batch_size: int) -> float:
    model.train(2, batch_size)  # warm-up
    start = time.perf_counter()
    model.train(steps, batch_size)
    return steps / (time.perf_counter() - start)


def matmul_gflop(model, batch_size: int) -> float:
    """GFLOP of one update's matrix products, as torch's FlopCounterMode counts them."""
    from torch.utils.flop_counter import FlopCounterMode

    counter = FlopCounterMode(display=False)
    with counter:
        model.train(1, batch_size)
    return counter.get_total_flops() / 1e9


def filled_models(n_agents: int, batch_size: int, device: str) -> dict:
    """HGATSAC and SB3 SAC on their defaults, on one navigation VecEnv, replay filled with real steps."""
    from stable_baselines3 import SAC

    from sb3_hgat import HGATSAC
    from sb3_hgat.envs import make_vec_env

    env = make_vec_env("navigation", n_agents, n_envs=8, seed=0)
    models = {}
    for name, cls in (("HGATSAC", HGATSAC), ("SAC", SAC)):
        models[name] = cls("MlpPolicy", env, seed=0, learning_starts=0, batch_size=batch_size, device=device)
        models[name].learn(2 * batch_size)  # fill the replay buffer with real transitions
    return models


def train_table(steps: int, threads: list[int], device: str = "cpu", batch_size: int = 1024) -> str:
    import torch

    rows = []
    for n_agents in (3, 15):
        models = filled_models(n_agents, batch_size, device)
        gflop = {name: matmul_gflop(m, batch_size) for name, m in models.items()}
        for n_threads in threads:
            torch.set_num_threads(n_threads)
            rates = best_of(
                {name: lambda m=m: gradient_steps_per_second(m, steps, batch_size) for name, m in models.items()}
            )
            rows.append(
                f"| {n_agents} | {batch_size} | {n_threads} | {rates['HGATSAC']:.2f} | {rates['SAC']:.2f} "
                f"| {rates['SAC'] / rates['HGATSAC']:.1f} | {gflop['HGATSAC']:.2f} | {gflop['SAC']:.2f} "
                f"| {gflop['HGATSAC'] / gflop['SAC']:.1f} |"
            )
            print(rows[-1], flush=True)
    header = [
        "N",
        "batch (agent rows)",
        "torch threads (both)",
        "HGATSAC steps/s",
        "SB3 SAC steps/s",
        "HGATSAC step cost / SAC step cost",
        "HGATSAC GFLOP/step",
        "SAC GFLOP/step",
        "GFLOP ratio",
    ]
    return "\n".join(markdown_table(header, rows))


def profile_table(steps: int, batch_size: int = 1024, n_agents: int = 3) -> str:
    """torch.profiler's operator table over ``steps`` HGATSAC updates at the paper's sizes."""
    from torch.profiler import profile

    model = filled_models(n_agents, batch_size, "cpu")["HGATSAC"]
    model.train(2, batch_size)  # warm-up
    with profile() as prof:
        model.train(steps, batch_size)
    return prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=20)


SPLIT_RUNS = (("navigation", "hgatsac"), ("line", "hgatsac"), ("polygon", "hgatsac"), ("pursuit", "hgatsac"))
SPLIT_RUNS += (("navigation", "maddpg"), ("pursuit", "maddpg"))  # a cheap update, where the env shows


def filled_recipe_model(task: str, algo: str):
    """``sb3-hgat train --task task --algo algo``'s model and VecEnv, its replay filled with real steps."""
    from sb3_hgat.experiment import deep_update, make_envs, new_model, task_defaults

    config = deep_update(task_defaults(task, algo), {"algorithm": {"learning_starts": 0}})
    model = new_model(config, make_envs(config), verbose=0)
    model.learn(4 * model.batch_size)
    return model


def split_row(task: str, algo: str, steps: int, rounds: int = 3) -> str:
    """Milliseconds per VecEnv step of SB3's ``learn`` loop on ``task``'s recipe, and of its parts
    as they ran in it (the update, the rollout action, the env step, each wrapped in a timer); the
    rest is SB3's bookkeeping (the replay buffer's ``add``, infos, callbacks). The fastest of
    ``rounds`` runs of ``steps`` VecEnv steps."""
    model = filled_recipe_model(task, algo)
    env = model.get_env()
    spent: dict[str, float] = {}

    def clocked(name: str, work: Callable) -> Callable:
        def wrapper(*args, **kwargs):
            start = time.perf_counter()
            try:
                return work(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - start

        return wrapper

    model.train = clocked("update", model.train)
    model.predict = clocked("action", model.predict)
    env.step_wait = clocked("env", env.step_wait)
    best: dict[str, float] = {}
    for _ in range(rounds):
        spent.update(dict.fromkeys(("update", "action", "env"), 0.0))
        start = time.perf_counter()
        model.learn(steps * env.num_envs, reset_num_timesteps=False)
        spent["whole"] = time.perf_counter() - start
        if not best or spent["whole"] < best["whole"]:
            best = dict(spent)
    ms = {name: seconds / steps * 1e3 for name, seconds in best.items()}
    ms["rest"] = ms["whole"] - ms["update"] - ms["action"] - ms["env"]
    parts = " | ".join(f"{ms[name]:.2f} ({ms[name] / ms['whole']:.0%})" for name in ("update", "action", "env", "rest"))
    return f"| {task} | {model.n_agents} | {algo} | {model.train_freq.frequency} | {ms['whole']:.2f} | {parts} |"


def split_table(steps: int) -> str:
    rows = []
    for task, algo in SPLIT_RUNS:
        rows.append(split_row(task, algo, steps))
        print(rows[-1], flush=True)
    header = ["task", "N", "algo", "train_freq", "ms per VecEnv step", "update", "rollout action", "env step", "rest"]
    return "\n".join(markdown_table(header, rows))


def write_split(steps: int) -> None:
    text = f"""# Where a training run's time goes, per VecEnv step

Machine: {machine()}; one thread. Command: `python -m benchmarks.throughput split --steps {steps}`.
Each task's recipe (`sb3-hgat train --task T --algo A`'s settings, 8 games), replay filled with real
steps first. "ms per VecEnv step" is SB3's own `learn` loop over {steps} VecEnv steps (the fastest
of three runs); its parts are timed as they run in it, in milliseconds per VecEnv step and as
shares of it: the update (`train`, every `train_freq` VecEnv steps), the rollout action
(`predict` on every slot), the env step (`step_wait`); the rest is what is left, SB3's
bookkeeping (replay buffer, infos, callbacks). Evaluations and checkpoints (every 50 000
agent-steps in a run) are not in it.

{split_table(steps)}
"""
    (RESULTS / "run_split.md").write_text(text)
    print(text)


def machine() -> str:
    """The CPU, with the widest vector unit torch uses on it: two machines may share a model name
    ("AMD EPYC") and differ in it, and a table section is kept per machine."""
    import torch

    capability = torch.backends.cpu.get_cpu_capability()
    return f"{cpu_model()} ({capability}), {os.cpu_count()} cores, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("part", choices=["env", "train", "profile", "split"], help="what to measure")
    parser.add_argument("--seconds", type=float, default=2.0, help="env: timing window per cell")
    parser.add_argument(
        "--steps", type=int, help="train, profile: gradient steps per cell (20); split: VecEnv steps per run (200)"
    )
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="train: torch thread counts")
    parser.add_argument("--device", default="cpu", help="train: torch device of both models (cpu, cuda)")
    args = parser.parse_args(argv)
    steps = args.steps or (200 if args.part == "split" else 20)
    import torch

    check_device(parser, args.device)
    torch.set_num_threads(1)
    RESULTS.mkdir(exist_ok=True)
    if args.part == "train":
        write_train(steps, args.threads, args.device)
    elif args.part == "profile":
        write_profile(steps)
    elif args.part == "split":
        write_split(steps)
    else:
        write_env(args.seconds)


def check_device(parser: argparse.ArgumentParser, device: str) -> None:
    """Refuse a device this torch cannot use before any timing: SB3 would quietly put both models
    on the CPU and the table would come out under the GPU's name."""
    import torch

    try:
        kind = torch.device(device).type
    except RuntimeError as error:
        parser.error(f"--device {device!r} is no torch device ({error}); give cpu or cuda")
    if kind == "cuda" and not torch.cuda.is_available():
        parser.error(
            f"--device {device}: this torch ({torch.__version__}) sees no CUDA device; run it on a machine "
            "with a GPU and a CUDA build of torch, or leave --device out to time the CPU"
        )


def device_name(device: str) -> str:
    import torch

    if device.startswith("cuda"):
        return torch.cuda.get_device_name(torch.device(device))
    return machine()


TRAIN_HEADER = """# Training throughput: gradient steps per second, HGATSAC vs SB3 SAC

Navigation, 8 games, both algorithms on their defaults (HGATSAC: HGAT 128-dim, 4 heads, 3 hops,
one encoder shared by actor and critic, central attention critic, [128, 128] heads; SAC:
[256, 256] MLPs), the same batch of 1024 agent rows (HGATSAC: 1024 // N whole teams), replay
filled with 2048 real agent-steps first. Each row gives both sides the same torch thread count;
the two are timed in turn, three rounds of gradient steps each, and each keeps its best rate.
GFLOP/step counts the matrix products of one update (torch's `FlopCounterMode`): the step-cost
ratio cannot fall much below the GFLOP ratio unless HGATSAC's products run faster than SAC's.
One section per device: a run replaces its own device's section and keeps the others.
"""


def replace_section(text: str, heading: str, section: str) -> str:
    """``text`` with its ``## heading`` section replaced by ``section`` (appended if new)."""
    parts = text.split("\n## ")
    kept = [part for part in parts[1:] if part.split("\n", 1)[0] != heading]
    return "\n## ".join([parts[0].rstrip("\n") + "\n", *kept, section]).rstrip("\n") + "\n"


def write_train(steps: int, threads: list[int], device: str) -> None:
    table = train_table(steps, threads, device)
    heading = device_name(device)
    command = f"python -m benchmarks.throughput train --steps {steps} --threads {' '.join(map(str, threads))}"
    command += "" if device == "cpu" else f" --device {device}"
    section = f"{heading}\n\nCommand: `{command}` ({time.strftime('%Y-%m-%d')}).\n\n{table}\n"
    path = RESULTS / "train_throughput.md"
    old = path.read_text() if path.is_file() else ""
    sections = old[old.find("\n## ") :] if "\n## " in old else ""  # the header is always today's
    text = replace_section(TRAIN_HEADER + sections, heading, section)
    path.write_text(text)
    print(section)


PROFILE_TABLE = "## torch.profiler table"


def write_profile(steps: int) -> None:
    """Rewrite train_profile.md's header and table; the written analysis between them stays."""
    table = profile_table(steps)
    path = RESULTS / "train_profile.md"
    analysis = ""
    if path.is_file():
        text = path.read_text()
        start, end = text.find("## Summary"), text.find(PROFILE_TABLE)
        analysis = text[start:end] if 0 <= start < end else ""
    text = f"""# Where an HGATSAC update spends its time

`python -m benchmarks.throughput profile --steps {steps}` on {machine()}, one torch thread:
torch.profiler over {steps} updates at the paper's sizes (navigation N = 3, batch 1024 agent
rows, HGAT 128-dim, 4 heads, 3 hops, shared encoder, central critic), operators by self time.

{analysis}{PROFILE_TABLE}

```
{table}
```
"""
    path.write_text(text)
    print(text)


def write_env(seconds: float) -> None:
    tasks = task_table(seconds)
    table = env_table(seconds)
    text = f"""# Env throughput: agent-steps per second of the VecEnv, on every task and by team size

Machine: {machine()}; one thread. Command: `python -m benchmarks.throughput env --seconds {seconds}`.
Random continuous actions; games reset at the end of each 25-step episode. Each cell times them
in turn, three rounds of {seconds / 3:.1f} s each, and keeps each one's best rate. Ratios > 1 are faster
than a bare MPE2 loop (`parallel_env.step` per game, MPE2's own observations, no SB3 bookkeeping).
sb3_hgat builds graph observations, checks success and fills SB3's infos, and steps the world
with `sb3_hgat.physics` (MPE2's `World.step` as array arithmetic over the entities, the same state
to the last bit, tested) instead of going through PettingZoo's AEC-to-parallel conversion;
"sb3_hgat, MPE2's step" is the same layer on MPE2's own `World.step` and scenario rewards.

Every task at 8 games, agent-steps per second (random actions in the task's action space):

{tasks}

Navigation by team size and number of games:

{table}
"""
    (RESULTS / "env_throughput.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
