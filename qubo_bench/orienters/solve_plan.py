"""Which QUBO solver orients a mesh of n patches, decided from n alone, and the one call that solves.

``--solver auto`` (the default of ``qubo-bench orient``) is exact where that is cheap and a
heuristic with a stated quality elsewhere:

- n ≤ :data:`EXHAUSTIVE_MAX_N`: exhaustive search (proves optimality; its time doubles with every
  spin: 0.03 s at n = 24, 0.3 s at n = 28, ~1 s at n = 30 on one core, docs/orient.md);
- n ≤ :data:`CPSAT_MAX_N`: CP-SAT within :data:`CPSAT_TIME_LIMIT` seconds (a proof if it gets
  one); when it does not prove optimality, :data:`HEURISTIC_RESTARTS` simulated-annealing restarts
  run as well, the lower of the two energies is kept and CP-SAT's bound gives a certified gap;
- n ≤ :data:`NEAL_MAX_N`: the simulated-annealing restarts alone, reported as "not proven" with the
  best energy and how many restarts reached it, unless :func:`certified_lower_bound` has a bound to offer;
- above: one restart of the rank-2 relaxation heuristic (``rank2``: O(n²) per sweep on the dense Q and
  8(n + 1)² bytes; neal's BQM costs ~1 µs and ~50 bytes per coupling to build, minutes past 10³ patches).

:func:`plan_solver` runs before any assembly, so a solver that refuses the size (say
``--solver exhaustive`` on 52 patches) says so at once. :func:`solve` is the single place a
solver runs (:func:`run_solver_call`): built-in solvers in process, plugins through the sandbox
the caller passes (``qubo-bench orient``: a worker process with a hard wall-clock limit).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qubo_bench.errors import InputError

__all__ = [
    "EXHAUSTIVE_MAX_N", "CPSAT_MAX_N", "CPSAT_TIME_LIMIT", "HEURISTIC_RESTARTS", "HEURISTIC_SWEEPS",
    "HEURISTIC_WORK", "HEURISTIC_MIN_SWEEPS", "heuristic_sweeps", "NEAL_MAX_N", "LARGE_SOLVER",
    "SolvePlan", "SolveOutcome", "plan_solver", "solve", "run_solver_call", "certified_lower_bound",
]

#: Largest patch count ``auto`` solves by exhaustive search.
EXHAUSTIVE_MAX_N = 26
#: Largest patch count ``auto`` gives to CP-SAT.
CPSAT_MAX_N = 64
#: CP-SAT's time limit under ``auto`` (seconds), unless ``time_limit`` is smaller.
CPSAT_TIME_LIMIT = 1.0
#: Simulated-annealing restarts (neal reads) and the most sweeps per restart of the heuristic stage.
HEURISTIC_RESTARTS = 16
HEURISTIC_SWEEPS = 500
#: Coupling updates the heuristic stage may spend (restarts × sweeps × n²): fewer sweeps for large n,
#: never fewer than :data:`HEURISTIC_MIN_SWEEPS`.
HEURISTIC_WORK = 1.6e9
HEURISTIC_MIN_SWEEPS = 50
#: Largest patch count ``auto`` gives to neal; above it, :data:`LARGE_SOLVER` with its parameters.
NEAL_MAX_N = 2048
LARGE_SOLVER = ("rank2", {"restarts": 1})


def heuristic_sweeps(n: int) -> int:
    """Sweeps per restart for ``n`` spins: HEURISTIC_SWEEPS, fewer where n² makes them costly."""
    budget = HEURISTIC_WORK / (HEURISTIC_RESTARTS * max(1, int(n)) ** 2)
    return int(min(HEURISTIC_SWEEPS, max(HEURISTIC_MIN_SWEEPS, budget)))


@dataclass
class SolvePlan:
    """What will solve the problem, decided from the patch count.

    Attributes
    ----------
    stages : list of (solver name, params, time limit)
        Run in order; a stage that proves optimality ends the list.
    reason : str
        Why, for the summary.
    requested : str
        The solver the user asked for (``"auto"`` or a registry name).
    """

    stages: list
    reason: str
    requested: str = "auto"

    @property
    def label(self) -> str:
        return " then ".join(name for name, _, _ in self.stages)


@dataclass
class SolveOutcome:
    """The best spins over the plan's stages and a statement of their quality.

    Attributes
    ----------
    spins : (n,) int8
    energy : float
        Recomputed from the problem.
    proven_optimal : bool
    lower_bound : float or None
        A certified lower bound on the minimum energy, when a stage gave one.
    status : str
        ``ok`` or ``timeout`` (of the last stage).
    solver : str
        The stage whose spins were kept.
    quality : str
        One line: "proven optimal", "certified gap ...", or "not proven: ...".
    stage_results : list of dict
        Per stage: ``solver``, ``energy``, ``status``, ``proven_optimal``, ``wall_time``.
    """

    spins: np.ndarray
    energy: float
    proven_optimal: bool
    lower_bound: float | None
    status: str
    solver: str
    quality: str
    stage_results: list = field(default_factory=list)


def _heuristic_stage(n, time_limit):
    return ("neal", {"num_reads": HEURISTIC_RESTARTS, "num_sweeps": heuristic_sweeps(n)}, time_limit)


def plan_solver(n: int, solver: str = "auto", solver_params: dict | None = None,
                time_limit: float | None = None) -> SolvePlan:
    """Choose the solver for ``n`` patches before anything is assembled.

    Parameters
    ----------
    n : int
        Patch count.
    solver : str
        ``"auto"`` or a registered solver name.
    solver_params : dict, optional
        Parameters of a named solver (not allowed with ``auto``).
    time_limit : float, optional
        Overall solver time limit in seconds; under ``auto`` it caps CP-SAT's stage too.

    Raises
    ------
    InputError
        A named solver that refuses ``n`` (e.g. exhaustive above its ``max_n``), or parameters
        given with ``auto``.
    """
    n = int(n)
    if solver != "auto":
        from solvers.registry import make_solver

        built = make_solver(solver, **(solver_params or {}))  # unknown names/params fail here
        max_n = getattr(built, "max_n", None)
        if max_n is not None and n > max_n:
            raise InputError(
                f"solver {solver!r} takes at most max_n = {max_n} spins and the mesh has {n} "
                f"patch{'es' if n != 1 else ''}; "
                "use --solver auto (the default), cpsat or neal"
            )
        return SolvePlan([(solver, dict(solver_params or {}), time_limit)], f"--solver {solver}", solver)
    if solver_params:
        raise InputError("--param needs a named --solver; 'auto' chooses its own parameters")
    if n <= EXHAUSTIVE_MAX_N:
        return SolvePlan([("exhaustive", {}, time_limit)],
                         f"{n} ≤ {EXHAUSTIVE_MAX_N} patches: exhaustive search is exact and cheap")
    cpsat_limit = CPSAT_TIME_LIMIT if time_limit is None else min(CPSAT_TIME_LIMIT, time_limit)
    if n <= CPSAT_MAX_N:
        import importlib.util

        if importlib.util.find_spec("ortools") is not None:  # without importing it (slow)
            return SolvePlan(
                [("cpsat", {}, cpsat_limit), _heuristic_stage(n, time_limit)],
                f"{EXHAUSTIVE_MAX_N} < {n} ≤ {CPSAT_MAX_N} patches: CP-SAT for {cpsat_limit:g} s "
                f"(a proof if it finds one), else the better of it and {HEURISTIC_RESTARTS} annealing restarts",
            )
    if n > NEAL_MAX_N:
        name, params = LARGE_SOLVER
        return SolvePlan([(name, dict(params), time_limit)],
                         f"{n} > {NEAL_MAX_N} patches: one restart of the rank-2 relaxation heuristic "
                         "(O(n²) per sweep on the dense Q; annealing's model would take minutes to build)")
    return SolvePlan([_heuristic_stage(n, time_limit)],
                     f"{n} > {CPSAT_MAX_N} patches: {HEURISTIC_RESTARTS} simulated-annealing restarts "
                     f"(neal, {heuristic_sweeps(n)} sweeps each)")


#: Hard wall-clock limit (seconds) of a sandboxed plugin solve without a time limit; with one, the
#: limit is ``SANDBOX_GRACE_FACTOR * time_limit + SANDBOX_GRACE``.
SANDBOX_HARD_LIMIT = 600.0
SANDBOX_GRACE_FACTOR = 2.0
SANDBOX_GRACE = 30.0


def run_solver_call(name: str, params: dict, problem, *, time_limit=None, seed=None, sandbox=None):
    """Solve ``problem`` with the registered solver ``name``: the one call orient makes.

    Built-in solvers (``solvers.registry.BUILTIN_SOLVERS``, the ones ``auto`` uses) run in this
    process, which costs no worker start-up. Any other solver (a plugin) runs through ``sandbox``
    when one is given: ``qubo-bench orient`` passes ``qubo_bench.campaign.sandbox.run_sandboxed``
    (a worker process with a hard wall-clock limit), so that a plugin that hangs or crashes its
    process cannot take orient with it. (The campaign layer sits above the orienters, hence the
    injection; a campaign's orienter already runs inside a sandboxed worker.)

    Parameters
    ----------
    sandbox : callable, optional
        ``sandbox(problem, name, params, *, seed, time_limit, hard_limit) -> dict`` with ``status``,
        ``message`` and, when the solver returned, ``result`` (``run_sandboxed``'s contract).

    Returns
    -------
    solvers.result.Result
        Checked, energy recomputed; a solver error, a kill or a crash becomes ``status="error"`` or
        ``"timeout"`` without spins (``info["error"]`` says why).
    """
    from solvers.harness import run
    from solvers.registry import BUILTIN_SOLVERS, make_solver

    if name in BUILTIN_SOLVERS or sandbox is None:
        return run(make_solver(name, **params), problem, time_limit=time_limit, seed=seed)
    from solvers.result import Result

    hard = SANDBOX_HARD_LIMIT if time_limit is None else SANDBOX_GRACE_FACTOR * time_limit + SANDBOX_GRACE
    row = sandbox(problem, name, params, seed=seed, time_limit=time_limit, hard_limit=hard)
    if row.get("result") is not None:
        return row["result"]
    return Result(np.zeros(0, np.int8), float("nan"), float("nan"), status=row.get("status", "error"),
                  info={"error": row.get("message") or row.get("status", "error")}, solver=name)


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


def _gap_text(energy: float, bound: float) -> str:
    gap = max(0.0, energy - bound)
    relative = gap / abs(energy) if energy != 0 else float("inf") if gap > 0 else 0.0
    return f"certified gap {gap:.4g} ({100 * relative:.2g} % of |E|; lower bound {bound:.10g})"


def solve(problem, plan: SolvePlan, *, seed=None, sandbox=None) -> SolveOutcome:
    """Run the plan's stages on ``problem`` and keep the lowest energy.

    ``sandbox`` is passed to :func:`run_solver_call` (plugins only).

    Raises
    ------
    InputError
        Every stage failed (the message gives the reasons).
    """
    best = None
    bound = None
    stage_results, failures = [], []
    for name, params, limit in plan.stages:
        result = run_solver_call(name, params, problem, time_limit=limit, seed=seed, sandbox=sandbox)
        stage_results.append({"solver": name, "energy": float(result.energy) if np.isfinite(result.energy) else None,
                              "status": result.status, "proven_optimal": bool(result.proven_optimal),
                              "wall_time": float(result.wall_time)})
        if result.status not in ("ok", "timeout") or result.spins is None or len(result.spins) != problem.n:
            failures.append(f"{name}: {result.info.get('reason') or result.info.get('error') or result.status}")
            continue
        if result.lower_bound is not None and np.isfinite(result.lower_bound):
            bound = float(result.lower_bound) if bound is None else max(bound, float(result.lower_bound))
        if best is None or result.energy < best[1].energy - 1e-12 * max(1.0, abs(result.energy)):
            best = (name, result)
        if result.proven_optimal:
            break
    if best is None:
        raise InputError(f"no solver could solve the {problem.n} patches ({'; '.join(failures)})")
    name, result = best
    spins = np.asarray(result.spins, dtype=np.int8)
    energy = float(problem.energy(spins))
    proven = bool(result.proven_optimal) or (bound is not None and energy - bound <= 1e-9 * max(1.0, abs(energy)))
    if proven:
        quality = "proven optimal"
    else:
        if bound is None:
            bound = certified_lower_bound(problem, spins)
        if bound is not None and energy - bound <= 1e-9 * max(1.0, abs(energy)):
            proven, quality = True, f"certified optimal by the lower bound {bound:.10g}"
        elif bound is not None:
            quality = _gap_text(energy, bound)
        else:
            reads = np.asarray(result.info.get("read_energies", []), dtype=np.float64)
            if len(reads):
                reached = int(np.sum(reads <= energy + 1e-9 * max(1.0, abs(energy))))
                quality = f"not proven: best energy of {len(reads)} restarts, reached by {reached}"
            else:
                quality = "not proven"
    return SolveOutcome(spins, energy, proven, bound, result.status, name, quality, stage_results)
