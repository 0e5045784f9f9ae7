"""Optuna's storages against Ray as the grid's engine: the same smoke grid through each, measured here.

    pip install ray                      # not a dependency: this comparison is why
    python -m benchmarks.engines [--seeds 0 1 2 3]

The grid is HGATSAC on navigation 3 at the smoke budget, one run per seed, two at a time on two
cores, each run :func:`benchmarks.paper.run_cell` (train, evaluate, write its JSON; a killed run
goes on from its last checkpoint). Each way of running it is a separate process, timed from outside:

- ``pool``: ``benchmarks.paper --workers 2``, the one-host default (the baseline of the ratios);
- ``optuna``: ``benchmarks.grid`` on a journal file, two ``work`` processes;
- ``ray``: a driver that starts Ray on this host (``ray.init(num_cpus=2)``) and runs each run as a
  task (``num_cpus=1``, Ray's default retries on a worker's death);
- ``ray, a worker killed``: the same, with the worker process of one run SIGKILLed after that
  run's first checkpoint (the grid's test does this to an Optuna worker: ``tests/test_grid.py``).

Reported: wall-clock end to end and its ratio to the pool's, Ray's start-up and the resident
memory of its own processes, whether every run finished exactly once and the killed one went on
from its checkpoint. Writes ``engines.md`` and ``engines.json`` under ``benchmarks/results/``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from benchmarks.paper import RESULTS, finished_runs, grid, job_name, run_cell
from sb3_hgat.provenance import provenance

ROOT = Path(__file__).parents[1]
GRID = ["--budget", "smoke", "--methods", "hgatsac", "--tasks", "navigation"]
WAYS = ("pool", "optuna", "ray", "ray, workers at nice 0", "ray, nice 0, a worker killed")


def rss_mb(pid: int) -> float:
    """A process's resident memory (MB), 0 where it is gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0.0
    return next((int(line.split()[1]) / 1024 for line in status.splitlines() if line.startswith("VmRSS")), 0.0)


def ray_processes() -> list[int]:
    """The pids of Ray's own processes on this host (GCS, raylet, agents, idle workers)."""
    pids = []
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            try:
                cmdline = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if "site-packages/ray" in cmdline or cmdline.startswith("ray::"):
                pids.append(int(proc.name))
    return pids


def ray_driver(seeds: list[int], results: Path, runs: Path, kill_one: bool, niceness: int | None) -> dict[str, Any]:
    """The grid as Ray tasks on a Ray started here; with ``kill_one``, the worker of the first run
    to reach a checkpoint is SIGKILLed there (Ray retries the task: the run goes on from it);
    ``niceness``: that of Ray's workers (None: Ray's default, 15)."""
    import ray

    os.environ["PYTHONPATH"] = str(ROOT)  # Ray's workers import benchmarks from the checkout
    if niceness is not None:
        os.environ["RAY_worker_niceness"] = str(niceness)
    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR")
    started = time.perf_counter() - start
    idle_mb = sum(rss_mb(pid) for pid in ray_processes())

    @ray.remote(num_cpus=1)
    def run(job: tuple) -> str:
        out = runs / "paper" / job[4] / job_name(job)
        out.mkdir(parents=True, exist_ok=True)
        (out / "pid").write_text(str(os.getpid()))
        return run_cell(job, results, runs)

    killed: list[str] = []

    def kill_after_first_checkpoint() -> None:
        while not killed:
            for folder in sorted((runs / "paper" / "smoke").glob("*")):
                if any(folder.glob("checkpoints/*.zip")) and (folder / "pid").is_file():
                    os.kill(int((folder / "pid").read_text()), signal.SIGKILL)
                    killed.append(folder.name)
                    return
            time.sleep(0.05)

    if kill_one:
        threading.Thread(target=kill_after_first_checkpoint, daemon=True).start()
    jobs = grid(1, ["hgatsac"], seeds, "smoke", ["navigation"])
    tasks = [run.remote(job) for job in jobs]
    time.sleep(1.0)
    nice = sorted({int(Path(f"/proc/{pid}/stat").read_text().split()[18]) for pid in ray_processes() if rss_mb(pid)})
    done = ray.get(tasks)
    peak_mb = sum(rss_mb(pid) for pid in ray_processes())
    ray.shutdown()
    return {
        "done": done,
        "killed": killed,
        "ray_init_seconds": started,
        "ray_idle_mb": idle_mb,
        "ray_mb": peak_mb,
        "niceness_seen": nice,
    }


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def outcome(results: Path, runs: Path, seeds: list[int]) -> dict[str, Any]:
    """Whether every run finished exactly once, and the attempts each took."""
    names = [job_name(job) for job in grid(1, ["hgatsac"], seeds, "smoke", ["navigation"])]
    attempts = {
        name: len((runs / "paper" / "smoke" / name / "attempts.jsonl").read_text().splitlines()) for name in names
    }
    return {"all_finished": sorted(finished_runs("smoke", results)) == sorted(names), "attempts": attempts}


def measure(seeds: list[int]) -> dict[str, Any]:
    python = [sys.executable, "-m"]
    seed_args = ["--seeds", *map(str, seeds)]
    rows: dict[str, dict[str, Any]] = {}
    for way in WAYS:
        with tempfile.TemporaryDirectory() as tmp:
            results, runs = Path(tmp) / "results", Path(tmp) / "runs"
            where = ["--results", str(results), "--runs", str(runs)]
            row: dict[str, Any] = {}
            if way == "pool":
                row["seconds"] = timed([*python, "benchmarks.paper", "--table", "1", *GRID, *seed_args, *where])
            elif way == "optuna":
                storage = ["--storage", str(Path(tmp) / "grid.log")]
                start = time.perf_counter()
                subprocess.run([*python, "benchmarks.grid", "submit", *storage, *GRID, *seed_args, *where], cwd=ROOT)
                work = [*python, "benchmarks.grid", "work", *storage, *GRID, *seed_args, *where]
                workers = [subprocess.Popen(work, cwd=ROOT, stdout=subprocess.DEVNULL) for _ in range(2)]
                for worker in workers:
                    worker.wait()
                row["seconds"] = time.perf_counter() - start
            else:
                report = Path(tmp) / "ray.json"
                options = (["--kill-one"] if "killed" in way else []) + (["--niceness", "0"] if "nice 0" in way else [])
                driver = [*python, "benchmarks.engines", "ray-driver", *seed_args, *where, "--report", str(report)]
                row["seconds"] = timed(driver + options)
                row.update(json.loads(report.read_text()))
            row.update(outcome(results, runs, seeds))
            rows[way] = row
            print(f"{way}: {row['seconds']:.1f} s, every run once: {row['all_finished']}", flush=True)
    return rows


def markdown(rows: dict[str, dict[str, Any]], seeds: list[int], record: dict[str, Any]) -> str:
    base = rows["pool"]["seconds"]
    lines = [
        "# The grid's engine: Optuna's storages against Ray",
        "",
        f"The same smoke grid ({len(seeds)} HGATSAC runs, navigation 3, two at a time on two cores), each way in its",
        f"own process, timed from outside; on {record['cpu']}, commit {record['commit'][:8]},"
        f" ray {record['versions'].get('ray', '?')}, optuna {record['versions'].get('optuna', '?')}; the host's load"
        f" average at the start: {record['load_average']:.1f} (other processes on its {os.cpu_count()} cores).",
        "",
        "| engine | wall-clock (s) | ratio to the pool | every run finished once | attempts per run"
        " | Ray's start-up (s) | Ray's own memory (MB) | Ray's workers' niceness |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for way, row in rows.items():
        attempts = " / ".join(str(n) for n in row["attempts"].values())
        init = f"{row['ray_init_seconds']:.1f}" if "ray_init_seconds" in row else "–"
        memory = f"{row['ray_idle_mb']:.0f} idle, {row['ray_mb']:.0f} at the end" if "ray_mb" in row else "–"
        lines.append(
            f"| {way} | {row['seconds']:.1f} | {row['seconds'] / base:.2f} | {'yes' if row['all_finished'] else 'NO'}"
            f" | {attempts} | {init} | {memory} | {max(row['niceness_seen']) if 'niceness_seen' in row else '–'} |"
        )
    killed = rows[WAYS[-1]].get("killed", [])
    lines += [
        "",
        f"Killed: {', '.join(killed) or 'nothing (no run reached a checkpoint first)'}; 2 attempts in its folder"
        " is that run going on from its checkpoint in the worker Ray started again.",
        "",
        "Command: `python -m benchmarks.engines --seeds " + " ".join(map(str, seeds)) + "`.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", nargs="?", default="measure", choices=["measure", "ray-driver"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--runs", type=Path, default=Path("runs"))
    parser.add_argument("--report", type=Path, help="ray-driver: where its JSON report goes")
    parser.add_argument("--kill-one", action="store_true", help="ray-driver: kill one run's worker mid-run")
    parser.add_argument("--niceness", type=int, help="ray-driver: Ray's workers' niceness (default: Ray's, 15)")
    args = parser.parse_args(argv)
    if args.command == "ray-driver":
        report = ray_driver(args.seeds, args.results, args.runs, args.kill_one, args.niceness)
        args.report.write_text(json.dumps(report))
        return
    if importlib.util.find_spec("ray") is None:
        parser.error("the comparison needs Ray: pip install ray")
    record = provenance(("ray",))
    record["load_average"] = os.getloadavg()[0]  # other work on the host's cores changes what Ray's niceness costs
    rows = measure(args.seeds)
    command = "python -m benchmarks.engines --seeds " + " ".join(map(str, args.seeds))
    written = {"command": command, "seeds": args.seeds, "rows": rows, "provenance": record}
    (args.results / "engines.json").write_text(json.dumps(written, indent=2))
    (args.results / "engines.md").write_text(markdown(rows, args.seeds, record))
    print(markdown(rows, args.seeds, record))


if __name__ == "__main__":
    main()
