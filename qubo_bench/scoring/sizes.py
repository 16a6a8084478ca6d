"""Sizes for grouping: an instance's nominal size, and whether a campaign's budgets follow it.

- :func:`nominal_size` rounds a number of spins to the nearest of 1, 2, 3, 5 × 10^k on a log scale,
  so instances generated for one target size (n = 939 and n = 1 000) fall in one group.
- :func:`budget_varies_with_size` says whether some solver label ran with different limits or
  parameters on different instances (a size-dependent budget, :mod:`qubo_bench.campaign.budgets`):
  then tables and figures show the size beside the solver rather than mixing sizes in one number.
"""

from __future__ import annotations

import math

__all__ = ["nominal_size", "budget_varies_with_size"]

_STEPS = (1.0, 2.0, 3.0, 5.0)


def nominal_size(n: int) -> int:
    """``n`` rounded to the nearest of 1, 2, 3, 5 × 10^k in log scale (939 → 1000, 2 816 → 3000)."""
    if n <= 0:
        return 0
    decade = 10.0 ** math.floor(math.log10(n))
    candidates = [step * decade for step in _STEPS] + [10.0 * decade]
    return int(round(min(candidates, key=lambda c: abs(math.log(n / c)))))


def _budget(run) -> tuple:
    params = run.get("params")
    text = repr(sorted(params.items())) if isinstance(params, dict) else repr(params)
    return run.get("time_limit"), text


def budget_varies_with_size(runs) -> bool:
    """Whether some solver label's runs had different budgets (time limit or parameters).

    Parameters
    ----------
    runs : list of dict
        Run records with ``solver``, ``kind``, ``time_limit`` and ``params``; runs without a
        solution attempt (``skipped``) count too, since their budget was set all the same.
    """
    seen = {}
    for run in runs:
        if run.get("kind", "solver") != "solver":
            continue
        budget = _budget(run)
        if seen.setdefault(run["solver"], budget) != budget:
            return True
    return False
