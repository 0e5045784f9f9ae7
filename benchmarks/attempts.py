"""The wall-clock of a run that may have been killed and resumed (a session's end): what it kept.

Each attempt at a run logs its start in ``attempts.jsonl`` under the run's folder; a killed attempt
counts up to its last checkpoint (what came after was lost and done again), the last one up to its
``evaluation.json`` (the run's last write), or up to now while it has none. Each attempt also
names the CPU it ran on: runs resumed across sessions may change machines, and minutes from
different CPUs do not compare. A checkpoint's time is the one its zip archive records for its
members (SB3 writes them as it saves), so a run folder copied without its files' times keeps it.
A BenchMARL run keeps its wall-clock in its checkpoints instead (:func:`benchmarl_pace`).
"""

from __future__ import annotations

import json
import math
import pickle
import time
import zipfile
from pathlib import Path

import torch

from sb3_hgat.checkpoints import checkpoints_of
from sb3_hgat.provenance import cpu_model

__all__ = [
    "BENCHMARL_KEPT",
    "attempt_cpus",
    "benchmarl_checkpoints",
    "benchmarl_pace",
    "cpu_model",
    "kept_seconds",
    "pace",
    "record_attempt",
    "written_wall_clock",
]

BENCHMARL_KEPT = "sb3_hgat_evaluations"  # our part of a BenchMARL checkpoint (benchmarl_baselines.Evaluations)


def record_attempt(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with (out / "attempts.jsonl").open("a") as attempts:
        attempts.write(json.dumps({"start": time.time(), "cpu": cpu_model()}) + "\n")


def written_wall_clock(folder: Path) -> tuple[float, list[str]]:
    """A finished run's minutes and CPUs, from the ``wall_clock.json`` benchmarks.main_job writes
    (older files name no CPU)."""
    wall_clock = json.loads((folder / "wall_clock.json").read_text())
    return wall_clock["command_seconds"] / 60, wall_clock.get("cpus", [])


def attempt_cpus(out: Path) -> list[str]:
    """The CPUs a run's attempts ran on, first one first (attempts that predate the record: none)."""
    cpus = [json.loads(line).get("cpu") for line in (out / "attempts.jsonl").read_text().splitlines()]
    return list(dict.fromkeys(cpu for cpu in cpus if cpu))


def saved_at(checkpoint: Path) -> float:
    """When a checkpoint was written: the latest time its archive records for a member (local time,
    to 2 s), else the file's modification time (an archive that does not read)."""
    try:
        with zipfile.ZipFile(checkpoint) as archive:
            return time.mktime(max(member.date_time for member in archive.infolist()) + (0, 0, -1))
    except (OSError, ValueError, zipfile.BadZipFile):
        return checkpoint.stat().st_mtime


def kept_seconds(out: Path) -> float:
    starts, saved = attempt_starts(out), checkpoint_times(out)
    finished = out / "evaluation.json"
    seconds = (finished.stat().st_mtime if finished.is_file() else time.time()) - starts[-1]
    return seconds + to_last_checkpoints(starts[:-1], starts[1:], saved)


def pace(out: Path) -> tuple[int, float] | None:
    """A started run's agent-steps at its last checkpoint and the seconds its attempts took to get
    there (each up to its own last checkpoint); None for a run with no checkpoint to go by."""
    if not (out / "attempts.jsonl").is_file() or not (found := checkpoints_of(out)):
        return None
    starts = attempt_starts(out)
    seconds = to_last_checkpoints(starts, starts[1:] + [math.inf], checkpoint_times(out))
    return (found[-1][0], seconds) if found[-1][0] > 0 and seconds > 0 else None


def attempt_starts(out: Path) -> list[float]:
    return [json.loads(line)["start"] for line in (out / "attempts.jsonl").read_text().splitlines()]


def checkpoint_times(out: Path) -> list[float]:
    return sorted(saved_at(p) for p in out.rglob("model_*_steps.zip"))


def to_last_checkpoints(starts: list[float], ends: list[float], saved: list[float]) -> float:
    """The seconds from each attempt's start to its last checkpoint before it ended."""
    return sum(max([t - start for t in saved if start < t < end], default=0.0) for start, end in zip(starts, ends))


def benchmarl_checkpoints(out: Path) -> list[Path]:
    """A BenchMARL run folder's checkpoints, newest first."""
    found = out.glob("*/checkpoints/checkpoint_*.pt")
    return sorted(found, key=lambda path: int(path.stem.removeprefix("checkpoint_")), reverse=True)


def benchmarl_pace(out: Path) -> tuple[int, float] | None:
    """A started BenchMARL run's frames at its newest checkpoint that loads and the seconds its
    attempts kept to get there (written into it by ``Evaluations``); None for a run with none.
    Read memory-mapped: only the few numbers are read of a checkpoint that holds the replay buffer."""
    for checkpoint in benchmarl_checkpoints(out):
        try:
            kept = torch.load(checkpoint, map_location="cpu", mmap=True, weights_only=True)[BENCHMARL_KEPT]
        except (RuntimeError, EOFError, pickle.UnpicklingError, KeyError):  # cut short by a kill mid-write
            continue
        return int(checkpoint.stem.removeprefix("checkpoint_")), float(kept["seconds"])
    return None
