"""The joint-space metric of the plan semantics: Manhattan (L1) distance."""

from __future__ import annotations

import numpy as np


def l1(q0: np.ndarray, q1: np.ndarray) -> float:
    """L1 joint distance between two configurations."""
    return float(np.abs(np.asarray(q1) - np.asarray(q0)).sum())


def l1_to(points: np.ndarray, q: np.ndarray) -> np.ndarray:
    """L1 distance from every row of ``points`` to ``q``."""
    return np.abs(points - q).sum(axis=1)


def path_length(configs: np.ndarray) -> float:
    """L1 length of a waypoint sequence (rows are configurations)."""
    configs = np.asarray(configs)
    if len(configs) < 2:
        return 0.0
    return float(np.abs(np.diff(configs, axis=0)).sum())
