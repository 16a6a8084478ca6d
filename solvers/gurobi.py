"""Exact minimisation with Gurobi (optional: ``pip install qubo-bench[gurobi]``).

The model is the binary quadratic program Gurobi solves fastest: x ∈ {0, 1}ⁿ with the QUBO
objective c₀ + bᵀx + Σ_{i<j} a_ij x_i x_j of :func:`solvers.cpsat.binary_form` (x = (1 + s)/2,
the same exact conversion, offset included), no constraints. OPTIMAL is a proof
(``proven_optimal``; with the default ``mip_gap = 0`` Gurobi stops only at its absolute gap
tolerance MIPGapAbs = 1e-10); TIME_LIMIT returns the incumbent with status ``timeout`` and
Gurobi's ``ObjBound`` as ``lower_bound``. Bounds are Gurobi's floating-point bounds, lowered by
the conversion's rounding bound and 1e-9 of the energy scale (not a rigorous certificate; see
:mod:`solvers.bounds` for one).

The pip wheel carries a size-limited license (offline): 2000 variables for linear models but only
200 once the objective has quadratic terms (measured with gurobipy 14.0). Larger models are
declined through :meth:`GurobiSolver.skip` with the reason, found by trying a model just above the
limit once per process.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from solvers.params import check_bool, check_float, check_int, check_choice
from solvers.base import Deadline, Solver, SolverOutput
from solvers.problem import IsingProblem

__all__ = ["GurobiSolver", "license_variable_limit"]

#: Variables allowed by gurobipy's bundled size-limited license: (linear models, models with
#: quadratic terms), as measured with gurobipy 14.0.
RESTRICTED_LIMITS = (2000, 200)
#: Gurobi's error code for "model too large for size-limited license".
_SIZE_LIMIT_ERROR = 10010


def _environment():
    import gurobipy as gp

    env = gp.Env(empty=True)
    env.setParam("OutputFlag", 0)
    env.start()
    return env


def _accepted(n: int, quadratic: bool) -> bool:
    """Whether the license accepts a model of n binaries (with a chain of products if ``quadratic``)."""
    import gurobipy as gp

    with _environment() as env, gp.Model(env=env) as model:
        x = model.addMVar(n, vtype=gp.GRB.BINARY)
        model.setObjective(x[:-1] @ x[1:] if quadratic else x.sum())
        model.setParam("TimeLimit", 1.0)
        try:
            model.optimize()
        except gp.GurobiError as exc:
            if exc.errno == _SIZE_LIMIT_ERROR:
                return False
            raise
    return True


@functools.lru_cache(maxsize=2)
def license_variable_limit(quadratic: bool = True) -> int | None:
    """Largest number of variables the installed license accepts (None: no limit found).

    Tries, once per process, a model just above the size-limited license's limit
    (:data:`RESTRICTED_LIMITS`); that license refuses it with error 10010.
    """
    limit = RESTRICTED_LIMITS[1] if quadratic else RESTRICTED_LIMITS[0]
    return None if _accepted(limit + 1, quadratic) else limit


class GurobiSolver(Solver):
    """Gurobi on the binary quadratic form; proves optimality or reports its bound.

    Parameters
    ----------
    threads : int
        Gurobi ``Threads``; the default 1 is deterministic for a given seed.
    mip_gap : float
        Relative gap ``MIPGap`` at which Gurobi stops and reports OPTIMAL (0: prove the optimum).
    presolve : {-1, 0, 1, 2}
        Gurobi ``Presolve`` (−1 automatic).
    log : bool
        Print Gurobi's log.

    Notes
    -----
    The time limit and the seed come through :meth:`solve` (Gurobi ``TimeLimit`` and ``Seed``).
    """

    name = "gurobi"
    requires = ("gurobipy",)
    exact = True

    def __init__(self, *, threads: int = 1, mip_gap: float = 0.0, presolve: int = -1, log: bool = False):
        self.threads = check_int(self.name, "threads", threads, minimum=1)
        self.mip_gap = check_float(self.name, "mip_gap", mip_gap, minimum=0.0)
        self.presolve = check_choice(self.name, "presolve", presolve, (-1, 0, 1, 2))
        self.log = check_bool(self.name, "log", log)

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        skipped, reason = super().skip(problem)  # sparse problems: binary_form needs a dense Q
        if skipped:
            return skipped, reason
        quadratic = bool(np.any(problem.Q - np.diag(np.diag(problem.Q))))
        limit = license_variable_limit(quadratic)
        if limit is not None and problem.n > limit:
            kind = "quadratic models" if quadratic else "linear models"
            return True, (f"n = {problem.n} exceeds the {limit} variables Gurobi's size-limited license (pip "
                          f"wheel) allows for {kind}; a full license lifts it")
        return False, ""

    def warm_up(self) -> None:
        license_variable_limit()
        self.solve(IsingProblem(np.array([[0.0, 1.0], [1.0, 0.0]])), seed=0)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        import gurobipy as gp
        from gurobipy import GRB

        from solvers.cpsat import binary_form

        n = problem.n
        a, b, c0, float_error = binary_form(problem)
        margin = float_error + 1e-9 * max(1.0, problem.energy_scale)
        fallback = -np.ones(n, dtype=np.int8)
        trace = []
        best = [math.inf]

        def on_event(model, where):
            if where == GRB.Callback.MIPSOL:
                x = np.asarray(model.cbGetSolution(model._x.tolist()))
                spins = np.where(x > 0.5, 1, -1).astype(np.int8)
                energy = problem.energy(spins)
                if energy < best[0]:
                    best[0] = energy
                    trace.append((deadline.elapsed(), energy))

        with _environment() as env, gp.Model(env=env) as model:
            x = model.addMVar(n, vtype=GRB.BINARY)
            model._x = x
            model.setObjective(x @ a @ x + b @ x + c0, GRB.MINIMIZE)
            model.setParam("OutputFlag", int(self.log))
            model.setParam("Threads", self.threads)
            model.setParam("MIPGap", self.mip_gap)
            model.setParam("Presolve", self.presolve)
            model.setParam("Seed", seed % (2**31 - 1))
            if deadline.time_limit is not None:
                remaining = deadline.remaining()
                if remaining <= 0.0:
                    return SolverOutput(fallback, "timeout", False, None, [], {"gurobi_status": "NOT_STARTED"})
                model.setParam("TimeLimit", remaining)
            try:
                model.optimize(on_event)
            except gp.GurobiError as exc:
                if exc.errno == _SIZE_LIMIT_ERROR:
                    raise RuntimeError(f"gurobi: the license refuses a model of n = {n}: {exc}") from None
                raise
            status = model.Status
            names = {GRB.OPTIMAL: "OPTIMAL", GRB.TIME_LIMIT: "TIME_LIMIT", GRB.INTERRUPTED: "INTERRUPTED"}
            info = {"gurobi_status": names.get(status, str(status)), "node_count": float(model.NodeCount),
                    "gurobi_runtime": float(model.Runtime), "rounding_error_bound": float_error}
            if model.SolCount > 0:
                spins = np.where(np.asarray(x.X) > 0.5, 1, -1).astype(np.int8)
            else:
                spins = fallback
            lower_bound = None
            if status in (GRB.OPTIMAL, GRB.TIME_LIMIT) and math.isfinite(model.ObjBound):
                lower_bound = float(model.ObjBound) - margin
                info["obj_bound"] = float(model.ObjBound)
                info["mip_gap"] = float(model.MIPGap) if model.SolCount > 0 else math.inf
            if status not in (GRB.OPTIMAL, GRB.TIME_LIMIT, GRB.INTERRUPTED):
                raise RuntimeError(f"gurobi: unexpected status {info['gurobi_status']} on an unconstrained model")
        optimal = status == GRB.OPTIMAL and self.mip_gap == 0.0
        if lower_bound is not None:
            lower_bound = min(lower_bound, problem.energy(spins)) if optimal else lower_bound
        return SolverOutput(spins, "ok" if status == GRB.OPTIMAL else "timeout", optimal, lower_bound, trace, info)
