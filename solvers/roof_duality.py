"""Roof duality (dwave-preprocessing): spins whose optimal value is certified, and a lower bound.

``dwave.preprocessing.roof_duality`` solves the roof-dual LP as a max-flow problem. With
``strict=True`` it fixes exactly the spins that take the same value in *every* minimiser (strong
persistency) and returns a lower bound on the minimum energy; both are certificates.

Without fields, E(s) = E(−s), so no spin has the same value in every minimiser and strict roof
duality can fix nothing. The global flip is therefore removed first: the last spin is set to +1
(this loses no optimum, only its mirror image), the rest becomes a problem with fields, and the
fixings are reported for that half of the minimisers (``symmetry_fixed`` in the result).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from solvers.base import check_problem
from solvers.formats.bqm import problem_to_bqm
from solvers.problem import IsingProblem

__all__ = ["RoofDuality", "roof_duality", "condition_last_spin"]


@dataclass
class RoofDuality:
    """What roof duality certifies about one problem.

    Parameters
    ----------
    fixed : dict
        ``index -> ±1``: spins whose value is the same in every minimiser (with the last spin
        fixed to +1 when ``symmetry_fixed``).
    lower_bound : float
        Roof-dual lower bound on min E.
    n : int
    symmetry_fixed : bool
        The last spin was fixed to +1 to remove the global flip (it is not counted in ``fixed``).
    wall_time : float
    """

    fixed: dict
    lower_bound: float
    n: int
    symmetry_fixed: bool
    wall_time: float

    @property
    def n_fixed(self) -> int:
        return len(self.fixed)

    @property
    def fraction_fixed(self) -> float:
        free = self.n - int(self.symmetry_fixed)
        return self.n_fixed / free if free > 0 else 1.0


def condition_last_spin(problem: IsingProblem) -> IsingProblem:
    """The problem in the first n − 1 spins with the last one set to +1 (same energies)."""
    n = problem.n
    Q = problem.Q
    h = problem.h[:-1] + 2.0 * Q[:-1, -1]  # s_iQ_{i,n}s_n twice, with s_n = +1
    offset = problem.offset + problem.h[-1] + Q[-1, -1]
    return IsingProblem(Q[:-1, :-1], h, offset, name=problem.name, meta=problem.meta) if n > 1 else \
        IsingProblem(np.zeros((0, 0)), None, offset, name=problem.name)


def roof_duality(problem: IsingProblem, *, strict: bool = True) -> RoofDuality:
    """Run roof duality on ``problem`` (global flip removed first when there are no fields).

    Parameters
    ----------
    problem : IsingProblem
    strict : bool
        Strong persistency only (every minimiser agrees); False adds weak persistency (some
        minimiser agrees).

    Returns
    -------
    RoofDuality
    """
    from dwave.preprocessing import roof_duality as dwave_roof_duality

    start = time.perf_counter()
    check_problem(problem)
    symmetric = problem.n > 0 and not problem.has_linear
    reduced = condition_last_spin(problem) if symmetric else problem
    if reduced.n == 0:
        return RoofDuality({}, reduced.offset, problem.n, symmetric, time.perf_counter() - start)
    bound, fixed = dwave_roof_duality(problem_to_bqm(reduced), strict=strict)
    fixed = {int(k): int(v) for k, v in fixed.items()}
    return RoofDuality(fixed, float(bound), problem.n, symmetric, time.perf_counter() - start)
