"""Swept interpolation grids for straight joint-space motions."""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np


def num_segments(max_step: float, resolution: float) -> int:
    """Segments so that samples are at most ``resolution`` apart in the max-norm."""
    return max(1, math.ceil(max_step / resolution - 1e-12))


@lru_cache(maxsize=4096)
def bisection_order(n: int) -> np.ndarray:
    """Sample indices 0..n, the far endpoint first, then the start, then by bisection.

    Collisions usually occupy an interval of the motion, so probing its middle
    early finds them sooner than a sweep from one end would.
    """
    order = [n, 0] if n > 0 else [0]
    seen = set(order)
    step = n
    while step > 1:
        half = step // 2 if step % 2 == 0 else (step + 1) // 2
        for k in range(half, n, step):
            if k not in seen:
                seen.add(k)
                order.append(k)
        step = half
    # Odd splits can leave gaps: add whatever is left, in order.
    order.extend(k for k in range(n + 1) if k not in seen)
    out = np.array(order, dtype=np.int64)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=4096)
def _fractions(n: int) -> np.ndarray:
    """The motion fractions k / n of :func:`bisection_order`, as a read-only column."""
    t = (bisection_order(n) / n)[:, None]
    t.setflags(write=False)
    return t


def motion_samples(q0: np.ndarray, q1: np.ndarray, resolution: float) -> np.ndarray:
    """Configurations along q0 -> q1 (endpoints included) in bisection order.

    For several arms moving at once, pass their joints side by side: the
    max-norm then makes the grid fine enough for the arm that moves most, the
    common grid of an arm-arm check.
    """
    dq = q1 - q0
    # The max-norm over a Python list: a numpy reduction costs more for a few joints.
    step = max(map(abs, dq.tolist()), default=0.0)
    return q0 + _fractions(num_segments(step, resolution)) * dq


def many_motion_samples(q0: np.ndarray, q1: np.ndarray, resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """The samples of every motion ``q0[k] -> q1[k]`` (rows), stacked.

    Each motion gets the grid :func:`motion_samples` gives it (the same
    configurations, in order along the motion rather than by bisection).
    Returns (samples, starts): motion k's samples are rows
    ``starts[k]:starts[k+1]``.
    """
    q0 = np.asarray(q0, dtype=float).reshape(len(q0), -1)
    dq = np.asarray(q1, dtype=float).reshape(q0.shape) - q0
    step = np.abs(dq).max(axis=1, initial=0.0)
    n = np.maximum(1, np.ceil(step / resolution - 1e-12)).astype(np.int64)
    starts = np.concatenate(([0], np.cumsum(n + 1)))
    owner = np.repeat(np.arange(len(q0)), n + 1)
    t = (np.arange(starts[-1]) - starts[owner]) / n[owner]
    return q0[owner] + t[:, None] * dq[owner], starts
