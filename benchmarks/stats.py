"""The one way the benchmarks write a result over seeds."""

from __future__ import annotations

import numpy as np


def mean_std(values: list[float], scale: float = 1.0, digits: int = 1) -> str:
    """``mean ± std`` of the finite ``values`` times ``scale``; ``n/a`` if there are none."""
    array = scale * np.array(values, dtype=float)
    array = array[np.isfinite(array)]
    return f"{array.mean():.{digits}f} ± {array.std():.{digits}f}" if array.size else "n/a"
