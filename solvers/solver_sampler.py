"""Any qubo-bench solver as a ``dimod.Sampler``: :class:`SolverSampler` and :func:`as_sampler`."""

from __future__ import annotations

import dimod
import numpy as np

from solvers.formats import bqm_to_problem

__all__ = ["SolverSampler", "as_sampler"]


class SolverSampler(dimod.Sampler):
    """A qubo-bench solver as a ``dimod.Sampler`` (one sample: the solver's best spins).

    Parameters
    ----------
    solver : Solver or str
        An instance, or a registry name (made with its default parameters).

    ``sample(bqm, *, time_limit=None, seed=None, **solver_params)`` accepts the solver's
    parameters (unknown ones are refused, not just warned about) and returns a one-row
    ``SampleSet`` whose energy dimod computes from ``bqm``; ``info`` holds the
    :class:`~solvers.result.Result` fields (without the spins).
    """

    def __init__(self, solver):
        if isinstance(solver, str):
            from solvers.registry import make_solver

            solver = make_solver(solver)
        self.solver = solver

    @property
    def parameters(self) -> dict:
        params = {name: [] for name in self.solver.parameter_names()}
        params.update(time_limit=[], seed=[])
        return params

    @property
    def properties(self) -> dict:
        return {"solver": self.solver.name, "exact": bool(self.solver.exact)}

    def sample(self, bqm, *, time_limit=None, seed=None, **solver_params):
        from solvers.harness import checked_solve

        solver = self.solver.with_params(**solver_params) if solver_params else self.solver
        problem, labels = bqm_to_problem(bqm)
        result = checked_solve(solver, problem, time_limit=time_limit, seed=seed, catch_errors=False)
        values = result.spins.astype(np.int8)
        if bqm.vartype is dimod.BINARY:
            values = (values + 1) // 2
        info = result.to_dict(spins=False)
        return dimod.SampleSet.from_samples_bqm((values.reshape(1, -1), labels), bqm, info=info)


def as_sampler(solver, **params):
    """``solver`` (instance or registry name, with ``params``) as a ``dimod.Sampler``."""
    if isinstance(solver, str):
        from solvers.registry import make_solver

        solver = make_solver(solver, **params)
    elif params:
        solver = solver.with_params(**params)
    return SolverSampler(solver)
