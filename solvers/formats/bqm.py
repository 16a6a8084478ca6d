"""dimod ``BinaryQuadraticModel`` files and models: conversion both ways, memory checked first."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import scipy.sparse

from solvers.formats.errors import ProblemFileError
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["BQM_MAGIC", "bqm_bytes", "problem_to_bqm", "bqm_to_problem", "read_bqm", "write_bqm"]

#: The first bytes of a dimod BQM file.
BQM_MAGIC = b"DIMODBQM"


def bqm_bytes(problem: IsingProblem) -> float:
    """Bytes needed to build the BQM of ``problem`` (:func:`problem_to_bqm`) and hand it to a sampler.

    dimod stores each coupling twice (both adjacency lists, 16 bytes per entry), a sampler's
    ``to_numpy_vectors`` makes a (row, col, bias) copy of the upper triangle (16–24 bytes per
    pair) and its compiled kernel its own adjacency lists (both directions, ~16 bytes each): 80
    bytes per pair in all. The dense path also makes one n² temporary.
    """
    n = problem.n
    pairs = max(0.0, (problem.nnz - n) / 2.0)
    temporary = 0.0 if problem.is_sparse else 8.0 * n * n
    return 80.0 * pairs + temporary


def problem_to_bqm(problem: IsingProblem):
    """The problem as a spin-valued ``dimod.BinaryQuadraticModel`` on variables 0..n−1.

    Built without Python loops over pairs: a dense Q goes in through
    ``add_quadratic_from_dense`` (which adds Q_ij + Q_ji = 2 Q_ij per pair, as J_ij should be),
    a sparse one through ``from_numpy_vectors`` on its upper triangle. Memory is checked first
    (:func:`bqm_bytes`).
    """
    import dimod

    n = problem.n
    require_memory(bqm_bytes(problem), f"the dimod BQM of {n} spins ({problem.nnz} stored entries of Q)")
    offset = problem.offset + problem.trace()
    if problem.is_sparse:
        upper = scipy.sparse.triu(problem.Q, k=1).tocoo()
        return dimod.BinaryQuadraticModel.from_numpy_vectors(
            problem.h, (upper.row, upper.col, 2.0 * upper.data), offset, dimod.SPIN, variable_order=range(n)
        )
    bqm = dimod.BinaryQuadraticModel(n, dimod.SPIN)
    bqm.add_linear_from_array(problem.h)
    offdiag = np.array(problem.Q)  # (n, n) writable copy; dimod refuses a non-zero diagonal
    np.fill_diagonal(offdiag, 0.0)
    bqm.add_quadratic_from_dense(offdiag)
    del offdiag
    bqm.offset = offset
    return bqm


def bqm_to_problem(bqm, *, name: str = "", meta: dict | None = None) -> tuple[IsingProblem, list]:
    """An Ising problem from any ``dimod.BinaryQuadraticModel`` (binary ones are converted).

    Returns
    -------
    problem : IsingProblem
        Variable ``k`` of the problem is ``labels[k]`` of the model.
    labels : list
        The model's variable labels, in its own order.
    """
    import dimod

    if bqm.vartype is not dimod.SPIN:
        bqm = bqm.change_vartype(dimod.SPIN, inplace=False)
    labels = list(bqm.variables)
    h, (rows, cols, values), offset = bqm.to_numpy_vectors(variable_order=labels)
    n = len(labels)
    Q = np.zeros((n, n))
    # Σ_{i<j} J_ij s_i s_j = sᵀQs with Q_ij = Q_ji = J_ij / 2 (zero diagonal).
    np.add.at(Q, (rows, cols), 0.5 * values)
    np.add.at(Q, (cols, rows), 0.5 * values)
    if not np.all(np.isfinite(Q)) or not np.all(np.isfinite(h)) or not math.isfinite(offset):
        raise ProblemFileError("BQM has NaN or infinite coefficients")
    meta = dict(meta or {})
    if labels != list(range(n)):
        meta["variables"] = [str(v) for v in labels]
    return IsingProblem(Q, np.asarray(h, dtype=np.float64), float(offset), name=name, meta=meta), labels


def read_bqm(path) -> IsingProblem:
    """A dimod BQM file (``BinaryQuadraticModel.to_file``); binary models are converted to spins."""
    import dimod

    with open(path, "rb") as stream:
        data = stream.read()
    if not data.startswith(BQM_MAGIC):
        raise ProblemFileError(f"{path}: not a dimod BQM file (no DIMODBQM header)")
    try:
        bqm = dimod.BinaryQuadraticModel.from_file(data)
    except Exception as exc:  # dimod raises several types for a corrupt file
        raise ProblemFileError(f"{path}: corrupt dimod BQM file ({exc})") from None
    try:
        problem, _ = bqm_to_problem(bqm, name=Path(path).stem, meta={"source": os.fspath(path), "format": "bqm"})
    except ValueError as exc:  # NaN or infinite coefficients, entries too large
        raise ProblemFileError(f"{path}: {exc}") from None
    return problem


def write_bqm(path, problem: IsingProblem) -> None:
    """Write the problem as a spin-valued dimod BQM file."""
    bqm = problem_to_bqm(problem)
    with bqm.to_file() as source, open(path, "wb") as target:
        source.seek(0)
        target.write(source.read())
