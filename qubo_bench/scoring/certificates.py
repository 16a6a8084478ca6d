"""Certified gaps: solver energies measured against a proven lower bound instead of the best found.

A campaign stores one certified lower bound per instance (:mod:`qubo_bench.results.bounds_table`,
computed by :func:`solvers.bounds.lower_bound`). With it:

- the **certified gap** of a run is ``(E − LB)/|E|`` (``/scale`` when |E| is below the absolute
  tolerance of :mod:`qubo_bench.scoring`), never rounded to zero;
- a run is **certified optimal** when that gap is ≤ :data:`CERTIFIED_RTOL` (1e-9);
- an instance's reference optimum E* counts as proven when its bound certifies it.

:func:`apply_bounds` is the one call :func:`qubo_bench.scoring.aggregation.score_runs` makes; the tables of
the report (certified share per family and size, exact solvers' proof rate, the largest n
certified per family and how) are :func:`certificate_rows` and :func:`largest_certified`.
"""

from __future__ import annotations

import dataclasses
import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from qubo_bench.scoring.metrics import ENERGY_ATOL, reached_reference

__all__ = ["CERTIFIED_RTOL", "CertifiedGap", "certified_gap", "apply_bounds", "certificate_rows",
           "largest_certified", "CERTIFICATE_COLUMNS", "LARGEST_COLUMNS"]

#: Relative certified gap at or below which an energy is "certified optimal".
CERTIFIED_RTOL = 1e-9
#: Exact solvers by registry name: a proof of theirs certifies E* (their proof rate is reported).
EXACT_SOLVERS = ("exhaustive", "cpsat", "gurobi")


@dataclass(frozen=True)
class CertifiedGap:
    """E − LB, relative, and whether it certifies optimality."""

    absolute: float
    relative: float
    certified_optimal: bool


def certified_gap(energy: float, lower_bound: float, scale: float | None = None) -> CertifiedGap:
    """The certified gap of ``energy`` above the proven ``lower_bound``.

    Parameters
    ----------
    energy, lower_bound : float
    scale : float, optional
        The instance's energy scale (Σ|Q| + Σ|h| + |offset|); the denominator when |E| is
        below 1e-12 of it. Default max(|E|, |LB|, 1).
    """
    if energy is None or lower_bound is None or not (math.isfinite(energy) and math.isfinite(lower_bound)):
        return CertifiedGap(math.nan, math.nan, False)
    if scale is None:
        scale = max(abs(energy), abs(lower_bound), 1.0)
    absolute = float(energy) - float(lower_bound)
    denominator = abs(energy) if abs(energy) > ENERGY_ATOL * scale else scale
    relative = absolute / denominator if denominator > 0 else (0.0 if absolute <= 0 else math.inf)
    return CertifiedGap(absolute, relative, relative <= CERTIFIED_RTOL)


def _bound_of(instance: dict):
    bound = instance.get("lower_bound") if instance else None
    return bound if bound is not None and math.isfinite(bound) else None


def apply_bounds(scored_runs: list, optima: dict, instances: dict) -> dict:
    """Add ``certified_gap`` and ``certified_optimal`` to scored runs; mark certified optima proven.

    Parameters
    ----------
    scored_runs : list of dict
        Changed in place: every run of an instance with a stored ``lower_bound`` gets the two
        keys (NaN/False without a solution); runs of other instances get NaN/None.
    optima : dict
        ``instance_key -> scoring.Reference``.
    instances : dict
        ``instance_key -> record``; a record may carry ``lower_bound`` (from the bounds table).

    Returns
    -------
    dict
        ``optima`` with ``proven = True`` where the instance's bound certifies E*.
    """
    for run in scored_runs:
        inst = instances.get(run["instance_key"], {})
        bound = _bound_of(inst)
        if bound is None:
            run.update(certified_gap=math.nan, certified_optimal=None)
            continue
        has_solution = run.get("status") in ("ok", "timeout") and run.get("energy") is not None
        gap = certified_gap(run["energy"], bound, inst.get("energy_scale")) if has_solution else None
        run.update(certified_gap=gap.relative if gap else math.nan, certified_optimal=bool(gap and gap.certified_optimal))
    updated = dict(optima)
    for key, ref in optima.items():
        bound = _bound_of(instances.get(key, {}))
        if bound is not None and not ref.proven and certified_gap(
                ref.energy, bound, instances[key].get("energy_scale")).certified_optimal:
            updated[key] = dataclasses.replace(ref, proven=True)
    return updated


def _proven_by_exact(runs, reference) -> list:
    """Names of the exact solvers with a run that proved ``reference``."""
    names = set()
    for r in runs:
        if r.get("proven_optimal") and r.get("solver_name") in EXACT_SOLVERS and reached_reference(
                r.get("energy"), reference.energy, r.get("energy_scale") or 1.0):
            names.add(r["solver_name"])
    return sorted(names)


#: Columns of :func:`certificate_rows`.
CERTIFICATE_COLUMNS = ("family", "n", "instances", "bounded", "certified_by_bound", "certified",
                       "median_certified_gap", "median_bound_time", "exact_runs", "exact_proof_rate")


def certificate_rows(scored_runs, instances, optima) -> list:
    """One row per (family, n): how many instances have a bound, how many are certified optimal.

    ``certified_by_bound`` is the share of the instances whose best energy E* is within
    :data:`CERTIFIED_RTOL` of the stored bound; ``certified`` adds proofs of exact solvers;
    ``median_certified_gap`` is the median over the bounded instances of (E* − LB)/|E*|;
    ``exact_proof_rate`` is the share of runs of exact solvers (exhaustive, cpsat, gurobi) that
    proved optimality, counted apart from the bound.
    """
    runs_by_instance = defaultdict(list)
    for run in scored_runs:
        runs_by_instance[run["instance_key"]].append(run)
    groups = defaultdict(list)
    for key, inst in instances.items():
        groups[(inst.get("family"), inst.get("n"))].append(key)
    rows = []
    for (family, n), keys in sorted(groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1] or 0)):
        bounded, by_bound, certified, gaps, times = 0, 0, 0, [], []
        exact = [r for k in keys for r in runs_by_instance[k]
                 if r.get("solver_name") in EXACT_SOLVERS and r.get("status") not in ("skipped", "failed", "error")]
        for key in keys:
            inst, ref = instances[key], optima.get(key)
            bound = _bound_of(inst)
            proven_exact = bool(ref) and bool(_proven_by_exact(runs_by_instance[key], ref))
            if bound is not None:
                bounded += 1
                if inst.get("bound_time") is not None:
                    times.append(inst["bound_time"])
                if ref is not None:
                    gap = certified_gap(ref.energy, bound, inst.get("energy_scale"))
                    gaps.append(gap.relative)
                    by_bound += gap.certified_optimal
                    certified += gap.certified_optimal or proven_exact
                    continue
            certified += proven_exact
        rows.append({
            "family": family, "n": n, "instances": len(keys), "bounded": bounded,
            "certified_by_bound": by_bound / len(keys), "certified": certified / len(keys),
            "median_certified_gap": float(np.median(gaps)) if gaps else math.nan,
            "median_bound_time": float(np.median(times)) if times else math.nan,
            "exact_runs": len(exact),
            "exact_proof_rate": (sum(bool(r.get("proven_optimal")) for r in exact) / len(exact)) if exact else math.nan,
        })
    return rows


#: Columns of :func:`largest_certified`.
LARGEST_COLUMNS = ("family", "largest_n_certified", "how", "instances_certified", "instances")


def largest_certified(scored_runs, instances, optima) -> list:
    """Per family: the largest n at which optimality was certified, and how.

    ``how`` lists what certified that instance: the exact solvers that proved it
    (``exhaustive``, ``cpsat``, ``gurobi``) and/or ``bound`` (the SDP bound meets E*).
    """
    runs_by_instance = defaultdict(list)
    for run in scored_runs:
        runs_by_instance[run["instance_key"]].append(run)
    by_family = defaultdict(list)
    for key, inst in instances.items():
        by_family[inst.get("family")].append(key)
    rows = []
    for family, keys in sorted(by_family.items(), key=lambda kv: str(kv[0])):
        best_n, how, count = None, "", 0
        for key in keys:
            inst, ref = instances[key], optima.get(key)
            if ref is None:
                continue
            methods = _proven_by_exact(runs_by_instance[key], ref)
            bound = _bound_of(inst)
            if bound is not None and certified_gap(ref.energy, bound, inst.get("energy_scale")).certified_optimal:
                methods.append("bound")
            if not methods:
                continue
            count += 1
            n = inst.get("n") or 0
            if best_n is None or n > best_n:
                best_n, how = n, "+".join(methods)
            elif n == best_n:
                how = "+".join(sorted(set(how.split("+")) | set(methods)))
        rows.append({"family": family, "largest_n_certified": best_n, "how": how,
                     "instances_certified": count, "instances": len(keys)})
    return rows
