"""The wall-clock of a run that may have been killed and resumed (a session's end): what it kept.

Each attempt at a run logs its start in ``attempts.jsonl`` under the run's folder; a killed attempt
counts up to its last checkpoint (what came after was lost and done again), the last one up to its
``evaluation.json`` (the run's last write), or up to now while it has none.
"""

from __future__ import annotations

import json
import time
from pathlib import Path


def record_attempt(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with (out / "attempts.jsonl").open("a") as attempts:
        attempts.write(json.dumps({"start": time.time()}) + "\n")


def kept_seconds(out: Path) -> float:
    starts = [json.loads(line)["start"] for line in (out / "attempts.jsonl").read_text().splitlines()]
    saved = sorted(p.stat().st_mtime for p in out.rglob("model_*_steps.zip"))
    finished = out / "evaluation.json"
    seconds = (finished.stat().st_mtime if finished.is_file() else time.time()) - starts[-1]
    for start, next_start in zip(starts, starts[1:]):
        seconds += max([t - start for t in saved if start < t < next_start], default=0.0)
    return seconds
