"""Certified lower bounds of a campaign's instances, computed after its runs (``run --bounds``).

Each bound is computed by :func:`solvers.bounds.lower_bound` with the best spins any run found
for the instance (they prove optimality when the relaxation is tight there) and records its own
wall time. Bounds are recomputed only when missing, or when a run has since found better spins
than the ones used. They are stored in the results file's ``bounds`` table
(:mod:`qubo_bench.results.bounds_table`).
"""

from __future__ import annotations

import math
import warnings

from qubo_bench.results.bounds_table import best_spins, stored_bounds, write_bound

__all__ = ["DEFAULT_MAX_N", "compute_bounds"]

#: Largest n bounded by default (the dense, rigorous Cholesky certificate).
DEFAULT_MAX_N = 5000


def compute_bounds(db, prepared, runs, *, max_n: int = DEFAULT_MAX_N, seed: int = 0) -> dict:
    """Compute and store the bound of every prepared instance with 1 ≤ n ≤ ``max_n`` that needs one.

    Parameters
    ----------
    db : path
        The results SQLite file.
    prepared : list of PreparedInstance
        ``key``, ``n`` and ``problem`` are used.
    runs : list of dict
        Run records (the best spins of each instance are taken from them).
    max_n : int
    seed : int

    Returns
    -------
    dict
        ``instance_key -> BoundResult`` of the bounds computed now.
    """
    from solvers.bounds import BoundFailed, lower_bound

    existing = stored_bounds(db)
    computed = {}
    for inst in prepared:
        if not 1 <= inst.n <= max_n:
            continue
        energy, spins = best_spins(runs, inst.key)
        old = existing.get(inst.key)
        if old is not None and not (energy < (old["spins_energy"] if old["spins_energy"] is not None else math.inf)):
            continue
        if spins is not None and spins.shape != (inst.problem.n,):
            spins = None
        try:
            result = lower_bound(inst.problem, spins=spins, seed=seed)
        except BoundFailed as exc:  # no bound for this instance; the others still get theirs
            warnings.warn(f"instance {inst.key[:12]} (n = {inst.n}): {exc}", stacklevel=2)
            continue
        computed[inst.key] = result
        write_bound(db, inst.key, result, energy if spins is not None else None)
    return computed
