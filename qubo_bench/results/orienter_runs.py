"""The orienter runs of a results store joined with their instance's generator parameters.

What the report's orienter comparison (:mod:`qubo_bench.report.orient_section`) reads: one flat
row per run, with the case it belongs to (base mesh or open shape, patch count K).
"""

from __future__ import annotations

import math

from qubo_bench.results.store import ResultStore

__all__ = ["orienter_runs", "orienter_rows"]


def orienter_rows(runs, instances) -> list:
    """Flat rows of the orienter runs among ``runs``.

    Parameters
    ----------
    runs : list of dict
        Run records (``ResultStore.runs()``).
    instances : dict
        ``instance_key -> record`` (``ResultStore.instances()``, with the decoded ``meta``).

    Returns
    -------
    rows : list of dict
        ``family``, ``case`` (mesh or shape), ``K``, ``seed`` (of the instance), ``orienter``,
        ``status``, ``score`` (accuracy; up to a global flip for ``open3d``), ``wall_time``, ``n``.
    """
    rows = []
    for run in runs:
        if run.get("kind") != "orienter":
            continue
        meta = (instances.get(run["instance_key"]) or {}).get("meta") or {}
        params = meta.get("params", {})
        family = run.get("family")
        score = run.get("accuracy_up_to_flip") if family == "open3d" else run.get("accuracy")
        wall_time = run.get("wall_time")
        rows.append({
            "family": family, "case": _case_name(params), "K": params.get("patches"),
            "seed": meta.get("seed"), "orienter": run["solver"], "status": run["status"],
            "score": math.nan if score is None else float(score),
            "wall_time": math.nan if wall_time is None else float(wall_time), "n": run.get("n"),
        })
    return rows


def orienter_runs(db_path) -> list:
    """:func:`orienter_rows` of the store at ``db_path``, opened read-only."""
    with ResultStore(db_path, readonly=True) as store:
        return orienter_rows(store.runs(), store.instances())


def _case_name(params: dict) -> str:
    """The base mesh or shape, with a subdivision's face factor (``pymeshlab/bunny ×16``)."""
    name = params.get("mesh") or params.get("shape") or ""
    levels = int(params.get("subdivide") or 0)
    return f"{name} ×{4 ** levels}" if levels else name
