"""The one function from a results store to scored rows, used by ``run``'s summary, the report and export."""

from __future__ import annotations

import os
from dataclasses import dataclass

from qubo_bench.errors import InputError
from qubo_bench.scoring.aggregation import score_runs

__all__ = ["ScoredResults", "read_scored"]


@dataclass
class ScoredResults:
    """A results store, read and scored.

    Attributes
    ----------
    runs : list of dict
        Raw run records from the store.
    instances : dict
        ``instance_key -> record`` (only instances with a run in ``runs`` when ``labels`` was given),
        with ``lower_bound`` and ``bound_time`` where the store's ``bounds`` table has a bound.
    environments : dict
        ``environment_id -> record``.
    scored : list of dict
        ``runs`` with ``gap``, ``reached`` and ``reference_energy`` (:func:`score_runs`).
    optima : dict
        ``instance_key -> Reference``.
    """

    runs: list
    instances: dict
    environments: dict
    scored: list
    optima: dict


def read_scored(source, *, references=None, labels=None, require_runs=False) -> ScoredResults:
    """Read the runs of a results store and score them against the reference optima.

    Parameters
    ----------
    source : path or ResultStore
        A results SQLite file written by ``qubo-bench run``, or an open store.
    references : collection of str, optional
        Solvers whose runs count for the reference optimum (all when None; proofs always count).
    labels : dict, optional
        ``run_key -> solver label``: keep only these runs, under these labels (one campaign's
        runs in a shared store), and only their instances.
    require_runs : bool
        Raise :class:`InputError` when the store holds no runs.
    """
    from qubo_bench.results.bounds_table import attach_bounds
    from qubo_bench.results.store import ResultStore
    from qubo_bench.results.reference_values import attach_reference_values

    if isinstance(source, ResultStore):
        runs, instances, environments = source.runs(), source.instances(), source.environments()
        path = source.path
    else:
        path = os.fspath(source)
        if not os.path.isfile(path):
            raise InputError(f"{path}: no such results database")
        with ResultStore(path, readonly=True) as store:
            runs, instances, environments = store.runs(), store.instances(), store.environments()
        source = path
    instances = attach_bounds(instances, path)  # certified lower bounds (issue 12), where stored
    instances = attach_reference_values(instances, path)  # reference optima from outside (issue 19)
    if require_runs and not runs:
        raise InputError(f"{source}: the results database holds no runs")
    if labels is not None:
        runs = [{**r, "solver": labels[r["run_key"]]} for r in runs if r["run_key"] in labels]
        kept = {r["instance_key"] for r in runs}
        instances = {k: v for k, v in instances.items() if k in kept}
    scored, optima = score_runs(runs, instances, references)
    return ScoredResults(runs, instances, environments, scored, optima)
