"""The rank-2 relaxation heuristic of Burer, Monteiro and Zhang (SIAM J. Optim. 12(2), 2002).

"Rank-two relaxation heuristics for MAX-CUT and other binary quadratic programs" (the CirCut
code; MQLib's best heuristic across its instance library). Written here from the paper's
description:

1. Homogenise the problem (one extra spin carries the fields, as in :mod:`solvers.bounds`) so
   that E = const + tᵀMt, t ∈ {±1}ᵐ, M with a zero diagonal.
2. Relax each spin to an angle and minimise f(θ) = Σ M_ij cos(θ_i − θ_j) from a random start
   (a local minimiser of the rank-2 relaxation; the paper uses a gradient method, here exact
   one-angle updates, until a sweep lowers f by less than ``rtol``·|f|).
3. Procedure-CUT: the best of the m cuts of the circle by a line through the origin.
4. Improve the cut by one-flip local search.
5. Perturb the best cut found so far, θ ← π·(1 − x*)/2 + ``perturbation``·π·U(−1, 1)ᵐ, and go
   back to 2; after ``max_failures`` consecutive perturbations that give no better cut (the
   paper's N), restart from a new random θ while ``restarts`` and the time limit allow; on a
   time budget (``solve(..., budget="time")``) ``restarts`` is ignored and the restarts go on
   until the time limit.
   (Perturbing the best cut rather than the last minimiser reached the bqp250 best-known values
   several times faster, and on bqp250.5, where the other never did within 3 s.)

The kernels are in :mod:`solvers._rank2_kernel`; one restart is one set of kernel calls, and the
time limit is checked between kernel calls.
"""

from __future__ import annotations

import itertools

import numpy as np

from solvers.params import check_bool, check_float, check_int
from solvers._rank2_kernel import best_cut, coordinate_sweeps, one_flip_descent
from solvers.base import Deadline, Solver, SolverOutput
from solvers.bounds import homogenized_matrix
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["Rank2Solver", "CUT_RATE"]

#: Sweeps per kernel call (the time limit is checked between calls).
_CHUNK = 10

#: Dense entries (m²) per second of one cut (Procedure-CUT, O(m²), then the one-flip descent),
#: which no time limit interrupts: the minimisation stops while one cut is left before the limit,
#: at this rate until the first cut is measured, then at the slowest measured (a priori on purpose:
#: with contiguous row access a cut at n = 4 000 takes 0.05 s and its descent 0.1 s, but the descent's
#: flips depend on the instance). Before the kernels read rows instead of columns, at n = 10⁴ the first
#: cut took ~7 s (1.4·10⁷/s, load 5) and a 60 s limit ended at 67.5 s without the reserve.
CUT_RATE = 1e7


class Rank2Solver(Solver):
    """Burer–Monteiro–Zhang rank-2 relaxation with Procedure-CUT and local search.

    Parameters
    ----------
    restarts : int
        Independent random starts (each runs until ``max_failures`` perturbations fail): the
        work budget. On a time budget the restarts go on until the time limit.
    max_failures : int
        Consecutive perturbations without a better cut before a restart ends (the paper's N).
    perturbation : float
        Size of each angle perturbation, in units of π.
    max_sweeps : int
        Sweeps over the angles per minimisation of the relaxation at most.
    rtol : float
        A minimisation stops when a sweep lowers f by less than ``rtol``·|f|.
    local_search : bool
        Polish every cut by one-flip descent.
    """

    name = "rank2"
    reaches_small_optima = True
    supports_time_budget = True

    def __init__(self, *, restarts: int = 10, max_failures: int = 10, perturbation: float = 0.5,
                 max_sweeps: int = 100, rtol: float = 1e-4, local_search: bool = True):
        self.restarts = check_int(self.name, "restarts", restarts, minimum=1)
        self.max_failures = check_int(self.name, "max_failures", max_failures, minimum=0)
        self.perturbation = check_float(self.name, "perturbation", perturbation, minimum=0.0)
        self.max_sweeps = check_int(self.name, "max_sweeps", max_sweeps, minimum=1)
        self.rtol = check_float(self.name, "rtol", rtol, minimum=0.0)
        self.local_search = check_bool(self.name, "local_search", local_search)

    def warm_up(self) -> None:
        # One restart: the kernels compile on the first, and a campaign may ask for unbounded restarts.
        self.with_params(restarts=1).solve(IsingProblem(np.array([[0.0, 1.0, 0.5], [1.0, 0.0, -1.0], [0.5, -1.0, 0.0]]), [0.1, 0, 0]), seed=0)

    def skip_time_limit(self, problem: IsingProblem, time_limit: float) -> tuple[bool, str]:
        """Decline when one cut of the homogenised matrix cannot fit (a priori, :data:`CUT_RATE`)."""
        m = problem.n + (1 if problem.has_linear else 0)
        seconds = float(m) ** 2 / CUT_RATE
        if seconds <= time_limit:
            return False, ""
        return True, (f"rank2: one cut (Procedure-CUT and descent on {m} × {m}) is expected to take ~{seconds:.3g} s "
                      f"(at {CUT_RATE:.3g} entries/s), more than the time limit of {time_limit:g} s")

    def _minimize(self, M, theta, deadline, reserve: float) -> None:
        """Sweeps in chunks while a chunk and one cut (``reserve`` seconds) fit before the limit."""
        left, slowest = self.max_sweeps, 0.0
        while left > 0 and deadline.remaining() > reserve + slowest:
            began = deadline.elapsed()
            chunk = min(left, _CHUNK)
            _, done = coordinate_sweeps(M, theta, chunk, self.rtol)
            slowest = max(slowest, deadline.elapsed() - began)
            left -= done
            if done < chunk:
                break

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        n = problem.n
        require_memory(8.0 * (n + 1) ** 2, f"rank2 on {n} spins (dense float64)")
        M = homogenized_matrix(problem)  # (m, m)
        m = M.shape[0]
        homogeneous = m == n + 1
        constant = float(np.trace(problem.Q)) + problem.offset
        rng = np.random.default_rng(seed)
        best_value = np.inf
        best_t = np.ones(m)
        trace = []
        cuts = 0
        status = "ok"
        cut_seconds = float(m) ** 2 / CUT_RATE  # a priori until a cut is measured
        measured = []
        restarts = itertools.count() if deadline.time_budget else range(self.restarts)
        for restart in restarts:
            theta = rng.uniform(0.0, 2.0 * np.pi, m)
            failures = 0
            while failures <= self.max_failures:
                self._minimize(M, theta, deadline, max(measured) if measured else cut_seconds)
                began = deadline.elapsed()
                t, value = best_cut(M, theta)
                if self.local_search:
                    value, _ = one_flip_descent(M, t)
                measured.append(deadline.elapsed() - began)
                cuts += 1
                if not trace or value < best_value - 1e-12 * (1.0 + abs(best_value)):
                    best_value, best_t = value, t.copy()
                    trace.append((deadline.elapsed(), constant + value))
                    failures = 0
                else:
                    failures += 1
                if deadline.time_limit is not None and deadline.remaining() <= max(measured):
                    status = "timeout"  # another cut is not expected to end in time
                    break
                # Perturb the best cut found so far (its angles are 0 or π).
                theta = np.where(best_t > 0, 0.0, np.pi) + self.perturbation * np.pi * rng.uniform(-1.0, 1.0, m)
            if status == "timeout":
                break
        spins = best_t[1:] * best_t[0] if homogeneous else best_t
        spins = np.where(spins > 0, 1, -1).astype(np.int8)
        if trace:  # the trace holds float sums; the last entry is the exact energy of the spins
            trace[-1] = (trace[-1][0], problem.energy(spins))
        return SolverOutput(spins, status, False, None, trace, {"cuts": cuts, "restarts_done": restart + 1})
