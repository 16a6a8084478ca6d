"""Grid expansion: every point of a ``grid`` table merged over the fixed ``params`` of an entry.

Both ``[[instances]]`` and ``[[solvers]]``/``[[orienters]]`` entries may give a grid; the schema
(:mod:`qubo_bench.campaign.toml_schema`) expands it here, in one order (keys sorted, the last varying
fastest), so that the same file always gives the same runs in the same order.
"""

from __future__ import annotations

import itertools

from qubo_bench.campaign.keys import canonical_json

__all__ = ["expand_grid"]


def expand_grid(ctx, fixed: dict, grid: dict, table, index) -> list:
    """Every point of ``grid`` (lists of values) merged over the ``fixed`` parameters.

    ``ctx`` is the schema's :class:`~qubo_bench.campaign.toml_locations.ErrorContext`; ``table`` and
    ``index`` say which entry a bad grid is in, for its error message.
    """
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ctx.error(f"grid values must be non-empty arrays, got {values!r}", table, index, f"grid.{key}")
        if key in fixed:
            raise ctx.error(f"{key!r} is in both params and grid", table, index, f"grid.{key}")
        texts = [canonical_json(v) for v in values]
        repeated = [v for v, t in zip(values, texts) if texts.count(t) > 1]
        if repeated:
            raise ctx.error(f"grid values list {repeated[0]!r} twice (a repeat would silently be merged)",
                            table, index, f"grid.{key}")
    keys = sorted(grid)
    points = []
    for combination in itertools.product(*(grid[k] for k in keys)):
        point = dict(fixed)
        point.update(zip(keys, combination))
        points.append(point)
    return points
