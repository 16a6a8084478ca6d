"""Planning: every run a campaign defines over its prepared instances, and the runs its rules exclude.

One task per (instance, solver or orienter, seed) that applies; a task's ``run_key``
(:func:`~qubo_bench.campaign.keys.run_key`) is what the store knows it by, and it carries the
entry's budget resolved at the instance's n (:mod:`qubo_bench.campaign.budgets`): the limits and
parameters the run gets, which are the ones stored with it. Skip rules known before running
(``max_n``, ``min_n``, ``families``, ``dims``, an orienter on a bare QUBO or on a dimension it
does not take) exclude a run here: it is counted once per rule in :attr:`Plan.not_applicable`,
never stored.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from qubo_bench.campaign.keys import run_key, solver_key_params
from qubo_bench.campaign.spec import Campaign
from qubo_bench.sandbox.factory import build_component

__all__ = ["Plan", "plan_runs"]


@dataclass
class Plan:
    """The runs of a campaign.

    Attributes
    ----------
    tasks : list of dict
        One per run that applies, in campaign order (instances outer, solvers, seeds inner).
    not_applicable : collections.Counter
        ``(solver label, rule) -> runs`` excluded by the campaign's rules before running.
    """

    tasks: list = field(default_factory=list)
    not_applicable: Counter = field(default_factory=Counter)

    def describe_not_applicable(self) -> str:
        """``"3 runs excluded by the campaign's rules (hanging: n above max_n = 3 ×1, ...)"``, or ""."""
        if not self.not_applicable:
            return ""
        parts = [f"{label}: {rule} ×{count}" for (label, rule), count in sorted(self.not_applicable.items())]
        return f"{sum(self.not_applicable.values())} runs excluded by the campaign's rules ({'; '.join(parts)})"


def _orienter_dims(spec) -> tuple | None:
    return getattr(build_component(spec.kind, spec.name, spec.params), "dims", None)


def _run_settings(spec, n: int, cache: dict) -> tuple:
    """(params, key_params, time_limit, hard_limit) of ``spec`` on ``n`` variables."""
    if not spec.per_n:
        return spec.params, spec.key_params, spec.time_limit, spec.hard_limit
    settings = spec.at_n(n)
    key = (spec.label, n)
    if key not in cache:
        solver = build_component(spec.kind, spec.name, settings["params"])
        cache[key] = solver_key_params(solver, settings["params"])
    return settings["params"], cache[key], settings["time_limit"], settings["hard_limit"]


def plan_runs(campaign: Campaign, prepared: list) -> Plan:
    """Every run of ``campaign`` on the ``prepared`` instances that its rules let through."""
    orienter_dims = {s.label: _orienter_dims(s) for s in campaign.solvers if s.kind == "orienter"}
    plan = Plan()
    key_params_cache = {}
    for inst in prepared:
        for spec in campaign.solvers:
            reason = spec.skip_reason(n=inst.n, family=inst.spec.family, dim=inst.dim)
            if reason is None and spec.kind == "orienter":
                dims = orienter_dims[spec.label]
                if inst.instance is None:
                    reason = "orienters need geometry"
                elif dims is not None and inst.dim not in dims:
                    reason = f"the orienter takes dimension {list(dims)}"
            if reason is not None:
                plan.not_applicable[(spec.label, reason)] += len(spec.seeds)
                continue
            params, key_params, time_limit, hard_limit = _run_settings(spec, inst.n, key_params_cache)
            for seed in spec.seeds:
                plan.tasks.append({
                    "run_key": run_key(inst.key, spec.kind, spec.name, key_params, seed, time_limit, spec.budget),
                    "campaign": campaign.name,
                    "instance_key": inst.key,
                    "instance": inst.spec.label,
                    "family": inst.spec.family,
                    "dim": inst.dim,
                    "n": inst.n,
                    "kind": spec.kind,
                    "solver": spec.label,
                    "solver_name": spec.name,
                    "params": params,
                    "key_params": key_params,
                    "seed": seed,
                    "time_limit": time_limit,
                    "budget": spec.budget,
                    "hard_limit": hard_limit,
                    "warmup": campaign.warmup,
                })
    return plan
