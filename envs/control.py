"""Steering that knows every position, shared by the scripted teams: assign, then PD control."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment


def steer_to_slots(
    pos: np.ndarray, vel: np.ndarray, slots: np.ndarray, gain: float = 3.0, damping: float = 0.8
) -> np.ndarray:
    """Forces ``(N, 2)`` that steer agents at ``pos``/``vel (N, 2)`` to ``slots (M, 2)``
    under the assignment of least total distance (an agent left without a slot holds its place),
    by a force ``gain * error - damping * velocity`` clipped to [-1, 1]."""
    agents, chosen = linear_sum_assignment(np.linalg.norm(pos[:, None] - slots[None], axis=-1))
    targets = pos.copy()
    targets[agents] = slots[chosen]
    return np.clip(gain * (targets - pos) - damping * vel, -1.0, 1.0)
