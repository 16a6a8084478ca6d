"""Planning: every run a campaign defines, over its prepared instances, and why a run is skipped.

One task per (instance, solver or orienter, seed); a task's ``run_key``
(:func:`~qubo_bench.campaign.keys.run_key`) is what the store knows it by. Skip rules
(``max_n``, ``min_n``, ``families``, ``dims``, an orienter on a bare QUBO or on a dimension it
does not take) give a reason instead of a run.
"""

from __future__ import annotations

from qubo_bench.sandbox.factory import build_component
from qubo_bench.campaign.keys import run_key
from qubo_bench.campaign.spec import Campaign

__all__ = ["plan_runs"]


def _orienter_dims(spec) -> tuple | None:
    return getattr(build_component(spec.kind, spec.name, spec.params), "dims", None)


def plan_runs(campaign: Campaign, prepared: list) -> list:
    """Every run the campaign defines, as ``(task, skip_reason)`` pairs (reason None: it runs)."""
    orienter_dims = {s.label: _orienter_dims(s) for s in campaign.solvers if s.kind == "orienter"}
    plan = []
    for inst in prepared:
        for spec in campaign.solvers:
            reason = spec.skip_reason(n=inst.n, family=inst.spec.family, dim=inst.dim)
            if reason is None and spec.kind == "orienter":
                dims = orienter_dims[spec.label]
                if inst.instance is None:
                    reason = "orienters need geometry"
                elif dims is not None and inst.dim not in dims:
                    reason = f"the orienter takes dimension {list(dims)}, not {inst.dim}"
            for seed in spec.seeds:
                task = {
                    "run_key": run_key(inst.key, spec.kind, spec.name, spec.key_params, seed, spec.time_limit,
                                       spec.budget),
                    "campaign": campaign.name,
                    "instance_key": inst.key,
                    "instance": inst.spec.label,
                    "family": inst.spec.family,
                    "dim": inst.dim,
                    "n": inst.n,
                    "kind": spec.kind,
                    "solver": spec.label,
                    "solver_name": spec.name,
                    "params": spec.params,
                    "key_params": spec.key_params,
                    "seed": seed,
                    "time_limit": spec.time_limit,
                    "budget": spec.budget,
                    "hard_limit": spec.hard_limit,
                    "warmup": campaign.warmup,
                }
                plan.append((task, reason))
    return plan
