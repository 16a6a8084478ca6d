"""Read any PROBLEM argument into an :class:`~solvers.problem.IsingProblem`.

A problem may be an energy ``.npz`` (``qubo-bench assemble``), an OR-Library ``bqp`` file (one
instance chosen with ``index``), an MQLib/rudy QUBO file, a dimod BQM file, or geometry (an
instance ``.npz``, a mesh, an SVG drawing), which is assembled with the default energy. The
format is recognised from the content and read by :func:`solvers.formats.read_problem`; anything
else is treated as geometry.
"""

from __future__ import annotations

import os

from qubo_bench.errors import InputError
from qubo_bench.paths import check_input
from solvers import formats
from solvers.problem import IsingProblem

__all__ = ["load_problem", "problem_format"]


def problem_format(path) -> str:
    """"energy-npz", "bqm", "orlib", "mqlib" or "geometry" for the file at ``path``."""
    path = check_input(path)
    return formats.detect_format(path) or "geometry"


def load_problem(path, *, index: int | None = None, method: str | None = None, eps: float | None = None) -> IsingProblem:
    """The Ising problem stored in or defined by the file at ``path``.

    Parameters
    ----------
    path : path-like
    index : int, optional
        1-based instance number in an OR-Library file (required when it holds several).
    method, eps : optional
        Assembly method and relative ε, for geometry only (defaults of
        :func:`qubo_bench.energy_model.assemble_instance`).

    Raises
    ------
    InputError
        Missing, malformed or non-symmetric file, NaN coefficients, OR-Library index out of range,
        or options that do not apply to the file's format.
    """
    path = os.fspath(path)
    kind = problem_format(path)
    if index is not None and kind != "orlib":
        raise InputError(f"--index applies to OR-Library files only; {path} is {kind}")
    if (method is not None or eps is not None) and kind != "geometry":
        raise InputError(f"--method/--eps apply to geometry only; {path} is already a problem ({kind})")
    if kind == "geometry":
        return _assemble_geometry(path, method=method, eps=eps)
    try:
        return formats.read_problem(path, kind, index=index)
    except formats.ProblemFileError as exc:
        raise InputError(str(exc)) from None


def _assemble_geometry(path, *, method, eps) -> IsingProblem:
    from qubo_bench.energy_model import assemble_instance
    from qubo_bench.geometry_io import load_geometry

    options = {}
    if method is not None:
        options["method"] = method
    if eps is not None:
        options["eps"] = eps
    model = assemble_instance(load_geometry(path), **options)
    return model.problem
