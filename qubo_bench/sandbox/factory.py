"""Building a solver or an orienter from a campaign's spec: a registry name or a plugin ``module:Class``.

The schema builds each one once to check its parameters and read its defaults
(``get_params``), the planner to read an orienter's dimensions, the worker to run it.
"""

from __future__ import annotations

__all__ = ["build_component"]


def _import_plugin(path: str):
    import importlib

    from qubo_bench.errors import InputError

    module_name, _, attribute = path.partition(":")
    if not module_name or not attribute:
        raise InputError(f"plugin {path!r} must be written module:Class")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise InputError(f"plugin {path!r}: cannot import {module_name} ({exc})") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise InputError(f"plugin {path!r}: {module_name} has no attribute {attribute}") from None


def build_component(kind: str, name: str, params: dict):
    """The solver or orienter ``name`` with keyword ``params``.

    ``name`` is a registry name (``solvers.registry`` for solvers, ``qubo_bench.orienters`` for
    orienters) or an import path ``module:Class`` (the class is called with ``params``).

    Raises
    ------
    InputError
        Unknown name, plugin that cannot be imported, or parameters it does not take.
    """
    from qubo_bench.errors import InputError

    if ":" in name:
        cls = _import_plugin(name)
        try:
            return cls(**params)
        except TypeError as exc:
            raise InputError(f"plugin {name!r}: bad parameters ({exc})") from None
    if kind == "orienter":
        from qubo_bench.orienters import get_orienter

        return get_orienter(name, **params)
    from solvers.registry import make_solver

    return make_solver(name, **params)
