"""Exact minimisation with OR-Tools CP-SAT on the binary (QUBO) form of the problem.

With x = (1 + s)/2 and J = 2·offdiag(Q), E(s) = c₀ + Σ_i b_i x_i + Σ_{i<j} a_ij x_i x_j where
a_ij = 4 J_ij, b_i = 2 h_i − 2 Σ_{j≠i} J_ij and c₀ = trace(Q) + offset + Σ_{i<j} J_ij − Σ_i h_i.

Each product x_i x_j becomes a Boolean y_ij constrained on one side only, chosen by the sign of
its coefficient: a > 0 needs y ≥ x_i ∧ x_j (clause ¬x_i ∨ ¬x_j ∨ y), a < 0 needs y ≤ x_i and
y ≤ x_j (two implications). Either way the model objective is ≥ the true one at every feasible
point and equal at the best y, so the two minima coincide. When h = 0, E(s) = E(−s) and the last
spin is fixed to +1, halving the search.

**Scaling and the rounding bound.** CP-SAT needs integer coefficients. They are multiplied by a
power of two S and rounded. When every scaled coefficient is an integer (for example OR-Library
files) nothing is rounded. Otherwise S is the largest power of two keeping every scaled
coefficient within ``max_coefficient`` in magnitude, and for every x

    |Ẽ(x) − E(x)| ≤ δ = Σ_terms |S·c − round(S·c)| / S  (+ the float error of b and c₀),

where Ẽ is the model objective divided by S, plus c₀. Hence the spins CP-SAT proves optimal for
Ẽ are within 2δ of the true minimum, and the reported ``lower_bound`` (CP-SAT's objective bound
divided by S, plus c₀, minus δ, rounded down) is a valid bound on the true minimum. δ is in
``info['rounding_error_bound']``; it is 0 for integer-valued problems, where "proven optimal"
is exact. The reported energy is always the exact float energy of the returned spins.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from ortools.sat.python import cp_model

from solvers.params import ParameterError, check_bool, check_float, check_int
from solvers.base import Deadline, Solver, SolverOutput
from solvers.memory import InsufficientMemory, format_bytes, require_memory
from solvers.problem import IsingProblem

__all__ = ["CPSATSolver", "binary_form", "integer_scaling", "BYTES_PER_PRODUCT", "BUILD_RATE"]

#: Memory of one product term in the model and in CP-SAT's presolved copies (a Boolean, one or
#: two constraints, an objective term, and their LP rows at linearization level 2); measured
#: order of magnitude, used to decline models that cannot fit.
BYTES_PER_PRODUCT = 1000

#: Product terms per second of the model build, optimistic (twice the ~2·10⁴/s measured): the
#: build is interrupted when its projection overruns the limit, so a run is declined a priori
#: (:meth:`CPSATSolver.skip_time_limit`) only when even this rate cannot build the model in time.
BUILD_RATE = 4e4


def binary_form(problem: IsingProblem):
    """The problem as min c₀ + bᵀx + Σ_{i<j} a_ij x_i x_j over x ∈ {0, 1}ⁿ (see module doc).

    Returns
    -------
    a : (n, n) float64
        Strictly upper triangular.
    b : (n,) float64
        Each correctly rounded (``math.fsum``).
    c0 : float
        Correctly rounded.
    float_error : float
        Bound on Σ|b_i − b̂_i| + |c₀ − ĉ₀| from rounding the sums to floats.
    """
    n = problem.n
    J = 2.0 * problem.Q
    np.fill_diagonal(J, 0.0)
    h = problem.h
    a = 4.0 * np.triu(J, 1)
    b = np.empty(n)
    float_error = 0.0
    for i in range(n):
        terms = np.concatenate(([2.0 * h[i]], -2.0 * J[i]))  # exact scalings, summed exactly
        b[i] = math.fsum(terms)
        float_error += abs(math.fsum(np.concatenate((terms, [-b[i]]))))
    upper = J[np.triu_indices(n, 1)]
    terms = np.concatenate((np.diag(problem.Q), [problem.offset], upper, -h))
    c0 = math.fsum(terms)
    float_error += abs(math.fsum(np.concatenate((terms, [-c0]))))
    return a, b, c0, float_error * (1.0 + 2.0**-50)


def integer_scaling(coefficients, max_coefficient: int) -> tuple[int, float]:
    """Power-of-two exponent k and rounding bound δ·S for scaling ``coefficients`` by S = 2^k.

    The smallest k making every coefficient an integer is used when it keeps them within
    ``max_coefficient``; otherwise the largest k that does. Returns (k, Σ|S·c − round(S·c)|).
    """
    coefficients = np.asarray(coefficients, dtype=np.float64)
    nonzero = coefficients[coefficients != 0.0]
    if nonzero.size == 0:
        return 0, 0.0
    largest = float(np.abs(nonzero).max())
    k_max = math.floor(math.log2(max_coefficient / largest))
    while largest * 2.0**k_max > max_coefficient:
        k_max -= 1
    for k in range(min(k_max, 0), k_max + 1):
        scaled = np.ldexp(nonzero, k)
        if np.all(scaled == np.rint(scaled)):
            return k, 0.0
    scaled = np.ldexp(nonzero, k_max)
    return k_max, math.fsum(np.abs(scaled - np.rint(scaled))) * (1.0 + 2.0**-50)


def _float_below(value: Fraction) -> float:
    """The largest float ≤ ``value``."""
    result = float(value)
    if Fraction(result) > value:
        result = math.nextafter(result, -math.inf)
    return result


class _Progress(cp_model.CpSolverSolutionCallback):
    """Records (time, exact energy) each time CP-SAT finds a better solution."""

    def __init__(self, problem, x, deadline):
        super().__init__()
        self.problem, self.x, self.deadline = problem, x, deadline
        self.trace = []
        self.best = math.inf

    def on_solution_callback(self):
        spins = np.array([2 * int(self.boolean_value(v)) - 1 for v in self.x], dtype=np.int8)
        energy = self.problem.energy(spins)
        if energy < self.best:
            self.best = energy
            self.trace.append((self.deadline.elapsed(), energy))


class CPSATSolver(Solver):
    """OR-Tools CP-SAT on the linearized binary form; proves optimality or reports a bound.

    Parameters
    ----------
    num_workers : int
        CP-SAT search workers. The default 1 is deterministic for a given seed; more workers
        (a portfolio) usually prove faster but are not reproducible.
    hint : (n,) array of ±1, optional
        A known good solution, given to CP-SAT as a hint.
    max_coefficient : int
        Largest scaled integer coefficient when coefficients must be rounded (module doc).
    linearization_level : {0, 1, 2}
        CP-SAT's LP relaxation; 2 (the default here, CP-SAT's own is 1) adds the product
        linearizations to the LP and proves bqp50/bqp100 instances orders of magnitude faster.
    log_search : bool
        Print CP-SAT's search log.
    deterministic_time : float, optional
        CP-SAT's ``max_deterministic_time``: a work budget in CP-SAT's deterministic units
        (roughly seconds on a quiet machine) after which it stops, the same on any machine
        and under any load with ``num_workers = 1``. The time limit stays a safety net.
    max_products : int
        Decline (``skip``) problems whose model has more product terms x_i x_j than this
        (n ≈ 700 dense). The model is built at ~2·10⁴ products per second of Python on the
        development machine: at n = 1 000 dense (5·10⁵ products) the build took half of a 60 s
        limit and CP-SAT then found no solution at all, overrunning the limit by 9 s in its
        presolve; beyond, the model alone takes minutes and gigabytes.
    """

    name = "cpsat"
    requires = ("ortools",)
    exact = True

    def __init__(self, *, num_workers: int = 1, hint=None, max_coefficient: int = 2**30, linearization_level: int = 2,
                 log_search: bool = False, deterministic_time: float | None = None, max_products: int = 250_000):
        self.num_workers = check_int(self.name, "num_workers", num_workers, minimum=1)
        self.deterministic_time = check_float(self.name, "deterministic_time", deterministic_time, positive=True,
                                              allow_none=True)
        self.max_products = check_int(self.name, "max_products", max_products, minimum=0, maximum=None)
        if hint is not None:
            hint = np.asarray(hint)
            if hint.ndim != 1 or not np.all((hint == 1) | (hint == -1)):
                raise ParameterError("cpsat: parameter hint must be a 1-D array of ±1 spins")
            hint = hint.astype(np.int8)
        self.hint = hint
        self.max_coefficient = check_int(self.name, "max_coefficient", max_coefficient, minimum=1, maximum=None)
        if self.max_coefficient > 2**40:
            raise ParameterError("cpsat: parameter max_coefficient must be ≤ 2**40 (int64 objective sums)")
        self.linearization_level = check_int(self.name, "linearization_level", linearization_level, minimum=0)
        if self.linearization_level > 2:
            raise ParameterError(f"cpsat: parameter linearization_level must be 0, 1 or 2, got {linearization_level}")
        self.log_search = check_bool(self.name, "log_search", log_search)

    def count_products(self, problem: IsingProblem) -> int:
        """Product terms of the model: the non-zero off-diagonal pairs i < j of Q."""
        n = problem.n
        if problem.is_sparse:
            return int((problem.nnz - np.count_nonzero(problem.diagonal())) // 2)
        count = 0
        block = max(1, (1 << 22) // max(n, 1))
        for start in range(0, n, block):
            rows = problem.Q[start : start + block]
            count += int(np.count_nonzero(rows)) - int(np.count_nonzero(np.diagonal(problem.Q)[start : start + block]))
        return count // 2

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        skipped, reason = super().skip(problem)
        if skipped:
            return skipped, reason
        products = self.count_products(problem)
        if products > self.max_products:
            return True, (
                f"cpsat: the model of n = {problem.n} would have {products} product terms "
                f"(~{format_bytes(products * BYTES_PER_PRODUCT)}), more than max_products = {self.max_products}"
            )
        try:
            require_memory(products * BYTES_PER_PRODUCT + 5 * 8.0 * problem.n**2,
                           f"cpsat: the model of n = {problem.n} ({products} product terms)")
        except InsufficientMemory as exc:
            return True, str(exc)
        return False, ""

    def skip_time_limit(self, problem: IsingProblem, time_limit: float) -> tuple[bool, str]:
        """Decline when the model's product terms cannot be built in ``time_limit`` even at the
        optimistic :data:`BUILD_RATE` (CP-SAT would report NOT_STARTED)."""
        products = self.count_products(problem)
        if products / BUILD_RATE <= time_limit:
            return False, ""
        return True, (f"cpsat: building the model's {products} product terms takes at least "
                      f"~{products / BUILD_RATE:.3g} s (at {BUILD_RATE:.3g}/s), more than the time limit of {time_limit:g} s")

    def warm_up(self) -> None:
        self.solve(IsingProblem(np.array([[0.0, 1.0], [1.0, 0.0]])), seed=0)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        n = problem.n
        if self.hint is not None and self.hint.shape != (n,):
            raise ParameterError(f"cpsat: hint has {self.hint.size} spins, problem has n = {n}")
        a, b, c0, float_error = binary_form(problem)
        rows, cols = np.nonzero(a)
        k, scaled_error = integer_scaling(np.concatenate((a[rows, cols], b)), self.max_coefficient)
        S = 2.0**k
        delta = scaled_error / S + float_error
        A = np.rint(np.ldexp(a[rows, cols], k)).astype(np.int64)  # (m,)
        B = np.rint(np.ldexp(b, k)).astype(np.int64)  # (n,)

        model = cp_model.CpModel()
        x = [model.new_bool_var("") for _ in range(n)]
        not_x = [v.Not() for v in x]
        variables, weights = [], []
        for i in np.flatnonzero(B):
            variables.append(x[i])
            weights.append(int(B[i]))
        fallback = self.hint if self.hint is not None else -np.ones(n, np.int8)
        symmetric = not problem.has_linear
        if symmetric:
            # E(s) = E(−s): fixing the last spin to +1 halves the search and loses no optimum.
            model.add(x[n - 1] == 1)
            if fallback[n - 1] < 0:
                fallback = -fallback
        hint_x = (fallback + 1) // 2
        build_start = deadline.elapsed()
        for t, (i, j, coef) in enumerate(zip(rows.tolist(), cols.tolist(), A.tolist())):
            if coef == 0:
                continue
            y = model.new_bool_var("")
            if coef > 0:
                model.add_bool_or([not_x[i], not_x[j], y])
            else:
                model.add_implication(y, x[i])
                model.add_implication(y, x[j])
            if self.hint is not None:
                model.add_hint(y, int(hint_x[i] * hint_x[j]))
            variables.append(y)
            weights.append(coef)
            if t % 2048 == 2047 and deadline.time_limit is not None:
                # Give up as soon as the model is not expected to be built in time.
                projected = (deadline.elapsed() - build_start) * len(A) / (t + 1)
                if build_start + projected >= deadline.time_limit:
                    info = {"cp_sat_status": "NOT_STARTED", "reason": "the time limit ends before the model is built"}
                    trace = [(deadline.elapsed(), problem.energy(fallback))]  # what is returned, held from the start
                    return SolverOutput(fallback.copy(), "timeout", False, None, trace, info)
        if self.hint is not None:
            for i in range(n):
                model.add_hint(x[i], int(hint_x[i]))
        model.minimize(cp_model.LinearExpr.weighted_sum(variables, weights))
        build_seconds = deadline.elapsed()

        solver = cp_model.CpSolver()
        solver.parameters.num_workers = self.num_workers
        solver.parameters.random_seed = seed % 2**31
        solver.parameters.linearization_level = self.linearization_level
        solver.parameters.log_search_progress = self.log_search
        if deadline.time_limit is not None:
            solver.parameters.max_time_in_seconds = max(deadline.remaining(), 1e-3)
        if self.deterministic_time is not None:
            solver.parameters.max_deterministic_time = self.deterministic_time
        progress = _Progress(problem, x, deadline)
        status = solver.solve(model, progress)
        solve_seconds = deadline.elapsed() - build_seconds
        status_name = solver.status_name(status)
        if status in (cp_model.MODEL_INVALID, cp_model.INFEASIBLE):
            raise RuntimeError(f"cpsat: CP-SAT returned {status_name} on an unconstrained model")

        info = {"cp_sat_status": status_name, "deterministic_time": solver.deterministic_time,
                "timing": {"build_seconds": build_seconds, "solve_seconds": solve_seconds}, "scale": S, "rounding_error_bound": delta, "fixed_spin": symmetric,
                "exact_coefficients": delta == 0.0, "num_products": len(A)}
        trace = progress.trace
        if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            spins = np.array([2 * int(solver.boolean_value(v)) - 1 for v in x], dtype=np.int8)
            energy = problem.energy(spins)
            if not trace or energy < trace[-1][1]:  # a final solution the callback did not see
                trace.append((deadline.elapsed(), energy))
        else:
            spins = fallback.copy()
            # No solution found: the fallback (hint or all −1) is returned, and was held from the
            # moment the model was built; without this point the trace would be empty.
            trace = [(build_seconds, problem.energy(spins))]
        lower_bound = None
        bound = solver.best_objective_bound
        if status in (cp_model.OPTIMAL, cp_model.FEASIBLE) and math.isfinite(bound):
            bound_int = math.floor(bound + 1e-6)  # the objective is integral
            lower_bound = _float_below(Fraction(bound_int) / Fraction(2) ** k + Fraction(c0) - Fraction(delta))
            energy = problem.energy(spins)
            info["gap"] = energy - lower_bound
            info["relative_gap"] = info["gap"] / max(1.0, abs(energy))
        optimal = status == cp_model.OPTIMAL
        return SolverOutput(spins, "ok" if optimal else "timeout", optimal, lower_bound, trace, info)
