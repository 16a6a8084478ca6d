"""Task execution inside the worker: warm a solver up, run one task, and score the result.

A solver's result goes through the harness (:func:`solvers.harness.checked_solve`, which recomputes the
energy) and becomes the run's columns (:func:`result_columns`, from :meth:`Result.to_dict
<solvers.result.Result.to_dict>`); an orienter's face flips become spins where they flip whole
patches (:func:`qubo_bench.orientation.spins_of_flips`). Both are scored against the ground truth.
"""

from __future__ import annotations

import numpy as np

__all__ = ["execute_task", "result_columns", "warm_up", "ORIENTER_WARMUP_INSTANCES"]

#: Small instances orienters are warmed up on, per dimension: (family, parameters).
ORIENTER_WARMUP_INSTANCES = {2: ("gaps2d", {"segments": 16, "pieces": 2}), 3: ("gaps3d", {"faces": 80, "patches": 2})}


def warm_up(kind: str, solver, time_limit: float, dim: int | None = None) -> None:
    """Run the solver once, untimed, so that JIT compilation never lands in a measurement.

    A solver or orienter with a ``warm_up()`` method (BenchOpt style) is trusted to do it itself.
    Any other solver solves a small random problem; any other orienter orients a small generated
    instance of dimension ``dim`` (imports, JIT compilation and caches are then ready).
    """
    if hasattr(solver, "warm_up"):
        solver.warm_up()
        return
    if kind != "solver":
        if dim in ORIENTER_WARMUP_INSTANCES:
            from qubo_bench.generators import generate

            family, params = ORIENTER_WARMUP_INSTANCES[dim]
            solver.orient(generate(family, seed=0, **params), seed=0)
        return
    from solvers.harness import checked_solve
    from solvers.random_problems import random_ising_problem

    checked_solve(solver, random_ising_problem(6, seed=0), time_limit=2.0 if time_limit is None else min(time_limit, 2.0),
        seed=0, catch_errors=False)


def _spins_to_flips(payload, spins):
    """Face flips of a solver's spins, the global sign chosen by the winding number."""
    from qubo_bench.orientation import face_flips, outward_spins

    patches = payload["patches"]
    outward, _ = outward_spins(payload["instance"], patches, spins)
    return face_flips(patches, outward)


def _flips_to_spins(payload, flipped):
    """Spins of an orienter's output when it flips whole patches; None when it splits one."""
    from qubo_bench.orientation import spins_of_flips

    if payload["patches"] is None:
        return None
    spins, exact = spins_of_flips(payload["patches"], flipped)
    return spins if exact else None


def _truth_scores(payload, flipped) -> dict:
    from qubo_bench.scoring import face_measures, ground_truth_scores

    instance = payload["instance"]
    if instance is None or instance.truth_flipped is None or flipped is None:
        return {}
    weights = face_measures(instance.vertices, instance.faces)
    return ground_truth_scores(flipped, instance.truth_flipped, weights)


def _spin_truth_scores(payload, spins) -> dict:
    """:func:`_truth_scores` of a spin vector, remembered per instance: most runs of a campaign
    find the same few solutions, and the winding-number sign vote is the costly part."""
    cache = payload.setdefault("_truth_scores_by_spins", {})
    key = np.asarray(spins, dtype=np.int8).tobytes()
    if key not in cache:
        cache[key] = _truth_scores(payload, _spins_to_flips(payload, spins))
    return dict(cache[key])


def result_columns(result) -> dict:
    """The run's columns of a harness :class:`~solvers.result.Result`.

    The values of ``result.to_dict(strict=False)`` (a lower bound of −inf stays a float, for the
    store's REAL column), except: the error or skip reason moves from ``info`` to ``message``, a
    missing energy (NaN) is None, and a run without spins (error, skipped) has ``spins`` None.
    """
    row = result.to_dict(spins=False, strict=False)
    info = row["info"]
    return {
        "status": row["status"],
        "message": info.pop("error", None) or info.pop("reason", None),
        "energy": row["energy"] if np.isfinite(row["energy"]) else None,
        "spins": result.spins if row["status"] in ("ok", "timeout") else None,
        "wall_time": row["wall_time"],
        "proven_optimal": row["proven_optimal"],
        "lower_bound": row["lower_bound"],
        "trace": row["trace"],
        "info": info,
    }


def execute_task(task: dict, payload: dict, solver) -> dict:
    """Run one task and score it; returns the run's result columns.

    Parameters
    ----------
    task : dict
        ``kind``, ``seed``, ``time_limit``, optionally ``budget`` (see
        :class:`~qubo_bench.sandbox.process.Sandbox`).
    payload : dict
        :meth:`~qubo_bench.campaign.prepared.PreparedInstance.payload`.
    solver
        Built by :func:`~qubo_bench.sandbox.factory.build_component`.
    """
    if task["kind"] == "solver":
        from solvers.harness import checked_solve

        result = checked_solve(solver, payload["problem"], time_limit=task["time_limit"], seed=task["seed"],
                     budget=task.get("budget"))
        row = result_columns(result)
        if task.get("raw_result"):  # solve_in_sandbox: the caller wants the harness's Result itself
            row["result"] = result
            return row
        spins = row["spins"]
        if payload["instance"] is not None and spins is not None and row["status"] in ("ok", "timeout"):
            row.update(_spin_truth_scores(payload, spins))
        return row
    if payload["instance"] is None:
        from qubo_bench.errors import InputError

        raise InputError("orienters need geometry; this instance is a bare QUBO problem")
    outcome = solver.orient(payload["instance"], seed=task["seed"])
    flipped = np.asarray(outcome.flipped, dtype=bool)
    spins = _flips_to_spins(payload, flipped)
    row = {
        "status": "ok",
        "energy": None if spins is None else payload["problem"].energy(spins),
        "spins": spins,
        "wall_time": float(outcome.wall_time),
        "proven_optimal": False,
        "info": dict(outcome.info or {}),
    }
    row.update(_truth_scores(payload, flipped))
    return row
