"""A certified lower bound on min E for the orienter's statement of quality (the hook to :mod:`solvers.bounds`)."""

from __future__ import annotations

import numpy as np

__all__ = ["certified_lower_bound"]


def certified_lower_bound(problem, spins=None) -> float | None:
    """A rigorously certified lower bound on min E (:func:`solvers.bounds.lower_bound`), else None.

    Given the best spins found, the bound's multipliers come from their local fields: one
    Cholesky factorisation, cheap at the sizes ``auto`` hands to the heuristic, and tight where
    the relaxation is (nearly gauge-ferromagnetic instances such as gaps and cracks). Bounds
    that are not rigorous (Lanczos above the dense limit) are not offered.
    """
    from solvers.bounds import BoundFailed, lower_bound

    try:
        result = lower_bound(problem, spins=spins)
    except BoundFailed:
        return None
    if not result.rigorous or not np.isfinite(result.lower_bound):
        return None
    return float(result.lower_bound)
