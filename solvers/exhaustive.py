"""Exhaustive search: the exact minimum, its degeneracy and a proof, by Gray-code enumeration.

The 2ⁿ assignments are enumerated in Gray-code order, one spin flip per step, with the local
fields of the enumerated spins updated incrementally; at each step the 2^5 settings of the five
lowest spins are evaluated at once from a table (see :mod:`solvers._exhaustive_kernel`). When
h = 0 the energy is symmetric under s → −s, so the last spin is fixed to +1 and the count
doubled. The remaining spins are split into a prefix (fixed per block) and a suffix (enumerated
inside the block); blocks run in parallel (numba ``prange``), each writing its own best energy,
step and count, merged afterwards. Between chunks of blocks the time limit is checked.

The degeneracy is counted over the full space {−1, +1}ⁿ (both members of each ±s pair) as the
number of assignments within ``tie_tolerance`` of the minimum.
"""

from __future__ import annotations

import numpy as np

from solvers.params import check_float, check_int
from solvers.base import Deadline, Solver, SolverOutput
from solvers.problem import IsingProblem

__all__ = ["ExhaustiveSolver"]

#: Spins enumerated inside one block: 2^20 steps, a few milliseconds.
_BLOCK_BITS = 20


def _kernel():
    from solvers import _exhaustive_kernel

    return _exhaustive_kernel


class ExhaustiveSolver(Solver):
    """Exact minimisation by parallel Gray-code enumeration (numba).

    Parameters
    ----------
    max_n : int
        Refuse problems with more variables than this (2^(n−1) steps each); default 36 (minutes on 2 cores).
    num_threads : int, optional
        numba threads; default all numba threads.
    tie_tolerance : float, optional
        Energies within this of the minimum count as optimal; default 1e-9·(Σ|J| + Σ|h|).
    """

    name = "exhaustive"
    exact = True

    def __init__(self, *, max_n: int = 36, num_threads: int | None = None, tie_tolerance: float | None = None):
        self.max_n = check_int(self.name, "max_n", max_n, minimum=0)
        self.num_threads = check_int(self.name, "num_threads", num_threads, minimum=1, allow_none=True)
        self.tie_tolerance = check_float(self.name, "tie_tolerance", tie_tolerance, minimum=0.0, allow_none=True)

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        skipped, reason = super().skip(problem)
        if skipped:
            return skipped, reason
        if problem.n > self.max_n:
            return True, (
                f"exhaustive search refuses n = {problem.n} > max_n = {self.max_n} "
                f"(2^{problem.n} assignments); raise max_n or use another solver"
            )
        return False, ""

    def warm_up(self) -> None:
        rng = np.random.default_rng(0)
        A = rng.normal(size=(4, 4))
        self.solve(IsingProblem(A + A.T), seed=0)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        import numba

        kernel = _kernel()
        n = problem.n
        J = 2.0 * problem.Q  # (n, n)
        np.fill_diagonal(J, 0.0)
        J = np.ascontiguousarray(J)
        J2 = 2.0 * J
        h = np.ascontiguousarray(problem.h)
        const = problem.offset + float(np.trace(problem.Q))
        symmetric = not problem.has_linear
        m = n - 1 if symmetric else n  # free spins
        base = np.zeros(n)
        if symmetric:
            base[n - 1] = 1.0
        r = min(m, _BLOCK_BITS)
        p = m - r
        num_blocks = 1 << p
        low = min(r, kernel.LOW_BITS)
        sigma, e_low = kernel.low_table(J, low)
        tol = self.tie_tolerance
        if tol is None:
            tol = 1e-9 * float(np.abs(np.triu(J, 1)).sum() + np.abs(h).sum())

        previous_threads = numba.get_num_threads()
        threads = min(self.num_threads or previous_threads, numba.config.NUMBA_NUM_THREADS)
        numba.set_num_threads(threads)
        try:
            best_energy = np.inf
            best_block = best_state = 0
            count = 0
            trace = []
            done = 0
            chunk = threads  # blocks per kernel call; grows while time allows
            while done < num_blocks:
                stop = min(num_blocks, done + chunk)
                energies = np.empty(stop - done)
                states = np.empty(stop - done, np.int64)
                counts = np.empty(stop - done, np.int64)
                call_start = deadline.elapsed()
                kernel.enumerate_prefixes(J, J2, h, const, base, r, p, low, sigma, e_low, done, stop, tol,
                                          energies, states, counts)
                call_time = deadline.elapsed() - call_start
                k = int(np.argmin(energies))
                if energies[k] < best_energy - tol:
                    count = 0
                if energies[k] < best_energy:
                    best_energy, best_block, best_state = float(energies[k]), done + k, int(states[k])
                    trace.append((deadline.elapsed(), best_energy))
                count += int(counts[energies <= best_energy + tol].sum())
                done = stop
                if done < num_blocks and deadline.expired():
                    break
                if deadline.time_limit is None:
                    chunk = num_blocks - done
                else:
                    # Size the next call to take about a quarter of the remaining time.
                    seconds_per_block = max(call_time, 1e-6) / len(energies)
                    target = min(0.25, deadline.remaining() / 4.0)
                    chunk = int(np.clip(target / seconds_per_block, threads, 4 * chunk))
        finally:
            numba.set_num_threads(previous_threads)

        spins = base.copy()
        kernel.set_prefix(spins, 0, r, best_state)  # bit k of the state ⇔ s_k = +1
        kernel.set_prefix(spins, r, p, best_block)
        spins = spins.astype(np.int8)
        finished = done == num_blocks
        info = {"blocks": num_blocks, "blocks_done": done, "fixed_spin": bool(symmetric), "tie_tolerance": tol}
        if finished:
            degeneracy = 2 * count if symmetric else count
            info["degeneracy"] = int(degeneracy)
            energy = problem.energy(spins)
            return SolverOutput(spins, "ok", True, energy, trace, info)
        info["degeneracy"] = None
        return SolverOutput(spins, "timeout", False, None, trace, info)
