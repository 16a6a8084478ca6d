"""Building a solver or an orienter from a campaign's spec: a registry name or a plugin ``module:Class``.

The schema builds each one once to check its parameters and read its defaults
(``get_params``), the planner to read an orienter's dimensions, the worker to run it.
"""

from __future__ import annotations

__all__ = ["build_component"]


def build_component(kind: str, name: str, params: dict):
    """The solver or orienter ``name`` with keyword ``params``.

    ``name`` is a registry name (``solvers.registry`` for solvers, ``qubo_bench.orienters`` for
    orienters) or a plugin ``module:Class`` / ``path/to/file.py:Class``, loaded by the one plugin
    loader (:mod:`solvers.plugins`).

    Raises
    ------
    ValueError
        Unknown name, plugin that cannot be imported or built, or parameters it does not take
        (one line each).
    """
    if kind == "orienter":
        from qubo_bench.orienters import Orienter, get_orienter
        from solvers.plugins import build_plugin, is_plugin_name

        if is_plugin_name(name):
            return build_plugin(name, Orienter, params, "orienter")
        return get_orienter(name, **params)
    from solvers.registry import make_solver

    return make_solver(name, **params)
