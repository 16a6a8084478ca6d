"""Orienters: methods that orient an instance's faces outright, scored beside the QUBO solvers.

``ORIENTERS`` maps each name to its class; :func:`get_orienter` builds one with keyword
parameters and rejects unknown names and parameters with an :class:`InputError`.
"""

from __future__ import annotations

from qubo_bench.errors import InputError
from qubo_bench.orienters.base import Orienter, OrientResult
from qubo_bench.orienters.energy_orienters import AutoOrienter, DirichletOrienter, SignAwareOrienter, WindingPriorOrienter
from qubo_bench.orienters.igl_outward import IglOrientOutward
from qubo_bench.orienters.ray_visibility import RayVisibility
from qubo_bench.orienters.trimesh_normals import TrimeshFixNormals
from solvers.params import ParameterError

__all__ = ["Orienter", "OrientResult", "ORIENTERS", "get_orienter", "available_orienters"]

ORIENTERS: dict[str, type[Orienter]] = {
    cls.name: cls
    for cls in (DirichletOrienter, SignAwareOrienter, WindingPriorOrienter, AutoOrienter, TrimeshFixNormals,
                IglOrientOutward, RayVisibility)
}


def get_orienter(name: str, **params) -> Orienter:
    """Build the orienter ``name`` with keyword ``params``.

    Raises
    ------
    InputError
        Unknown orienter, or a parameter it does not take.
    """
    if name not in ORIENTERS:
        raise InputError(f"unknown orienter {name!r}; known: {', '.join(sorted(ORIENTERS))}")
    try:
        return ORIENTERS[name](**params)
    except ParameterError as exc:  # the message of solvers.component.Component, shared with the solvers
        raise InputError(str(exc)) from None


def available_orienters() -> dict[str, tuple[bool, str]]:
    """``{name: (available, reason)}`` for every registered orienter."""
    return {name: cls.available() for name, cls in ORIENTERS.items()}
