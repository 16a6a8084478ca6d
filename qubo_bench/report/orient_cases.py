"""The real-mesh orientation comparison as data: every orienter per case, against the best baseline.

A case is (family, base mesh or open shape, patch count K), aggregated over the generator seeds.
Closed meshes are scored as output (the global sign counts); ``open3d`` surfaces, which have no
inside, up to a global flip (:func:`qubo_bench.results.orienter_runs.orienter_rows`).
"""

from __future__ import annotations

import math

import numpy as np

from qubo_bench.orienter_names import BASELINE_ORIENTERS, DEFAULT_ORIENTER, ENERGY_ORIENTERS

__all__ = ["case_table"]

_ROLE_ORDER = (DEFAULT_ORIENTER, *ENERGY_ORIENTERS, *BASELINE_ORIENTERS)


def _role_order(label: str) -> tuple:
    return (_ROLE_ORDER.index(label), "") if label in _ROLE_ORDER else (len(_ROLE_ORDER), label)


def case_table(rows) -> tuple[list, list]:
    """Mean and worst score per case and orienter, the best baseline and the default's margin.

    Returns
    -------
    table : list of dict
        One per case: ``family``, ``case``, ``K``, ``runs`` (seeds), per orienter ``<name>``
        (mean score) and ``<name> worst`` and ``<name> s`` (mean seconds), ``best baseline``,
        ``margin`` (default's mean − best baseline's mean) and ``default wins`` (margin ≥ −1e-9).
    orienters : list of str
        Orienter labels: the default, the energies, the baselines, then any other (by name).
    """
    orienters = sorted({row["orienter"] for row in rows}, key=_role_order)
    groups: dict[tuple, dict] = {}
    for row in rows:
        groups.setdefault((row["family"], row["case"], row["K"]), {}).setdefault(row["orienter"], []).append(row)
    table = []
    for (family, case, K), by_orienter in sorted(groups.items(), key=lambda item: (item[0][0], item[0][1], item[0][2] or 0)):
        entry = {"family": family, "case": case, "K": K,
                 "runs": max(len(v) for v in by_orienter.values())}
        for name in orienters:
            got = by_orienter.get(name, [])
            scores = np.array([r["score"] if r["status"] == "ok" else 0.0 for r in got], dtype=float)
            times = np.array([r["wall_time"] for r in got if r["status"] == "ok"], dtype=float)
            entry[name] = float(np.nanmean(scores)) if len(scores) else math.nan
            entry[f"{name} worst"] = float(np.nanmin(scores)) if len(scores) else math.nan
            entry[f"{name} s"] = float(np.nanmean(times)) if len(times) else math.nan
            entry[f"{name} errors"] = sum(r["status"] != "ok" for r in got)
        baselines = [b for b in BASELINE_ORIENTERS if b in orienters and not math.isnan(entry[b])]
        if baselines and DEFAULT_ORIENTER in orienters:
            best = max(baselines, key=lambda b: entry[b])
            entry["best baseline"] = best
            entry["margin"] = entry[DEFAULT_ORIENTER] - entry[best]
            entry["default wins"] = bool(entry["margin"] >= -1e-9)
        table.append(entry)
    return table, orienters
