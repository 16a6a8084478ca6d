"""One problem solved in a fresh sandboxed worker: what ``solve`` and ``orient`` do with a solver."""

from __future__ import annotations

from qubo_bench.sandbox.limits import DEFAULT_SETUP_LIMIT
from qubo_bench.sandbox.limits import hard_limit as hard_limit_of
from qubo_bench.sandbox.process import Sandbox

__all__ = ["solve_in_sandbox"]


def solve_in_sandbox(problem, solver_name: str, params: dict | None = None, *, seed=None, time_limit=None,
                     budget=None, hard_limit=None, setup_limit: float = DEFAULT_SETUP_LIMIT, warmup: bool = False) -> dict:
    """Solve ``problem`` once in a fresh worker process, as a campaign run would be.

    For commands that solve one problem (``solve``, ``orient``): a solver that hangs past
    ``hard_limit`` is killed, one that crashes its process (segfault, ``os._exit``) cannot take
    the caller with it.

    Parameters
    ----------
    problem : solvers.problem.IsingProblem
    solver_name : str
        Registry name or plugin path ``module:Class``.
    params : dict, optional
        Solver parameters.
    seed : int, optional
    time_limit : float, optional
        Seconds given to the solver (it should stop by itself).
    budget : {"work", "time"}, optional
        The kind of budget (:data:`solvers.base.BUDGETS`; default work).
    hard_limit : float, optional
        Wall-clock seconds after the solver starts at which its process is killed; default
        :func:`~qubo_bench.sandbox.limits.hard_limit` of ``time_limit``.
    setup_limit : float
        Seconds for the worker to start, build the solver and (with ``warmup``) warm it up.
    warmup : bool
        Warm the solver up first (untimed), as a campaign does.

    Returns
    -------
    dict
        ``status`` (ok, timeout, error, ...) and ``message``; when the solver returned, also
        ``result``, the harness's :class:`solvers.result.Result` (energy recomputed from the
        problem). A run killed at ``hard_limit`` or the setup limit has status ``timeout``, a
        dead worker status ``error``, without ``result``.
    """
    if hard_limit is None:
        hard_limit = hard_limit_of(time_limit)
    task = {"instance_key": "solve_in_sandbox", "kind": "solver", "solver_name": solver_name,
            "params": dict(params or {}), "seed": seed, "time_limit": time_limit, "budget": budget, "hard_limit": hard_limit,
            "warmup": warmup, "raw_result": True}
    payload = {"instance_key": "solve_in_sandbox", "problem": problem, "instance": None, "patches": None}
    sandbox = Sandbox(setup_limit=setup_limit)
    try:
        row = sandbox.execute(task, payload)
    finally:
        sandbox.close()
    row.pop("environment", None)
    return row
