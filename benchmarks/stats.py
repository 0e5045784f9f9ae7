"""The one way the benchmarks write a result over seeds: mean ± sample standard deviation."""

from __future__ import annotations

import numpy as np

MIN_SUCCESSES_FOR_MEL = 10  # a mean episode length over fewer successful episodes is not shown


def mean_std(values: list[float], scale: float = 1.0, digits: int = 1) -> str:
    """``mean ± std`` of the finite ``values`` times ``scale``, the std the sample's (ddof 1); the
    mean alone where one value is finite (no spread to state), ``n/a`` where none is."""
    array = scale * np.array(values, dtype=float)
    array = array[np.isfinite(array)]
    if array.size < 2:
        return f"{array.mean():.{digits}f}" if array.size else "n/a"
    return f"{array.mean():.{digits}f} ± {array.std(ddof=1):.{digits}f}"


def mel_over_runs(runs: list[dict]) -> str:
    """The mean episode length of the runs' successful episodes, mean ± std over runs, or "–"
    where the runs have fewer than MIN_SUCCESSES_FOR_MEL successful episodes in all."""
    successes = sum(round(r["success_rate"] * r.get("n_episodes", 100)) for r in runs)
    return mean_std([r["mel"] for r in runs]) if successes >= MIN_SUCCESSES_FOR_MEL else "–"
