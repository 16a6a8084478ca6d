"""MQLib/rudy edge-list files: ``n m`` then m lines ``i j w`` (1-indexed, ``#`` comments), as a QUBO to
maximise or a Max-Cut instance (see :mod:`~solvers.formats.qubo_text`)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from solvers.formats.errors import ProblemFileError
from solvers.formats.qubo_text import (data_lines, ising_to_qubo, matrix_from_entries, number_text, parse_ints,
                                       qubo_to_ising, write_qubo_block)
from solvers.problem import IsingProblem

__all__ = ["read_mqlib", "write_mqlib"]


def read_mqlib(path, *, kind: str = "qubo") -> IsingProblem:
    """An MQLib/rudy edge-list file: ``n m`` then m lines ``i j w`` (1-indexed, ``#`` comments).

    Parameters
    ----------
    kind : {"qubo", "maxcut"}
        ``"qubo"``: w = W_ij of a QUBO to maximise (MQLib ``-fQ``). ``"maxcut"``: an edge of weight
        w of a Max-Cut instance (MQLib ``-fM``), maximise Σ w_ij (1 − s_i s_j)/2; the Ising
        problem is its negation, E(s) = Σ_{i<j} (w_ij/2) s_i s_j − Σ w_ij/2.
    """
    if kind not in ("qubo", "maxcut"):
        raise ValueError(f"kind must be 'qubo' or 'maxcut', got {kind!r}")
    lines = data_lines(path)
    if not lines:
        raise ProblemFileError(f"{path}: empty MQLib file")
    number, tokens = lines[0]
    n, m = parse_ints(path, number, tokens, 2, "'n m' on the first line")
    entries = lines[1:]
    if len(entries) != m:
        raise ProblemFileError(f"{path}: header announces {m} data lines, file holds {len(entries)}")
    W = matrix_from_entries(path, n, entries, first_line=number)
    meta = {"source": os.fspath(path), "format": f"mqlib-{kind}"}
    if kind == "qubo":
        return qubo_to_ising(W, name=Path(path).stem, meta=meta)
    if np.any(np.diag(W) != 0.0):
        raise ProblemFileError(f"{path}: a Max-Cut edge list cannot have self-loops (i i w)")
    Q = 0.25 * W  # Σ_{i<j} (w/2) s_i s_j = sᵀ(W/4)s
    return IsingProblem(Q, None, -0.25 * float(W.sum()), name=Path(path).stem, meta=meta)


def write_mqlib(path, problem: IsingProblem, *, comment: str | None = None) -> float:
    """Write a problem as an MQLib QUBO file (maximise xᵀWx); returns the constant c (see module doc)."""
    W, constant = ising_to_qubo(problem)
    with open(path, "w", encoding="utf-8") as stream:
        stream.write("# QUBO to maximise x'Wx, x in {0,1}^n (MQLib format)\n")
        stream.write(f"# Ising energy E(s) = {number_text(constant)} - x'Wx with s = 2x - 1\n")
        if comment:
            for line in str(comment).splitlines():
                stream.write(f"# {line}\n")
        write_qubo_block(stream, W)
    return constant
