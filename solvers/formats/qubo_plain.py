"""The plain QUBO text format of D-Wave's qbsolv (``.qubo``): minimise Σ_{i≤j} P_ij x_i x_j over x ∈ {0, 1}ⁿ.

Layout: comment lines ``c ...``; one program line ``p qubo 0 maxNodes nNodes nCouplers``; then
``nNodes`` lines ``i i P_ii`` and ``nCouplers`` lines ``i j P_ij`` (i < j), 0-based, each pair once
and counted once. With x = (1 + s)/2 it is the QUBO f(x) = xᵀWx of :mod:`~solvers.formats.qubo_text`
with W_ii = −P_ii and W_ij = W_ji = −P_ij/2, so E(s) = c + Σ P_ij x_i x_j; c is stated in a comment
line (:func:`~solvers.formats.qubo_text.constant_comment`) that :func:`read_qubo` reads back.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from solvers.formats.errors import ProblemFileError
from solvers.formats.qubo_text import (FastPathError, comment_constant, ising_to_qubo, write_comments,
                                       matrix_from_entries, matrix_from_table, qubo_to_ising, read_checked,
                                       read_table, upper_nonzeros, write_entries)
from solvers.problem import IsingProblem

__all__ = ["read_qubo", "write_qubo", "QUBO_OBJECTIVE"]

#: How the constant comment of a ``.qubo`` file names its objective.
QUBO_OBJECTIVE = "+ sum_{i<=j} P_ij x_i x_j"


def _program_line(path, stream):
    """(comment lines, line number, n, node lines, coupler lines) up to the ``p qubo`` line."""
    comments = []
    for number, line in enumerate(stream, start=1):
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0] == "c":
            comments.append(line)
            continue
        if tokens[:2] != ["p", "qubo"] or len(tokens) != 6 or not all(t.isdigit() for t in tokens[2:]):
            raise ProblemFileError(f"{path}:{number}: expected 'p qubo 0 maxNodes nNodes nCouplers', got {line.strip()!r}")
        _, _, _, n, nodes, couplers = tokens
        return comments, number, int(n), int(nodes), int(couplers)
    raise ProblemFileError(f"{path}: no 'p qubo' line (not a .qubo file)")


def _read_fast(path):
    with open(path, encoding="utf-8", errors="replace") as stream:
        comments, _, n, nodes, couplers = _program_line(path, stream)
        table = read_table(stream, nodes + couplers, comments="c")
        if any(line.split() and line.split()[0] != "c" for line in stream):
            raise FastPathError(f"the 'p qubo' line announces {nodes + couplers} entry lines, the file holds more")
    return n, matrix_from_table(path, n, table, base=0, pair_scale=0.5, repeats=False), comment_constant(comments)


def _read_slow(path):
    with open(path, encoding="utf-8", errors="replace") as stream:
        _, first, n, nodes, couplers = _program_line(path, stream)
        entries = [(first + k, line.split()) for k, line in enumerate(stream, start=1)
                   if line.split() and line.split()[0] != "c"]
    if len(entries) != nodes + couplers:
        raise ProblemFileError(f"{path}: the 'p qubo' line announces {nodes + couplers} entry lines, "
                               f"the file holds {len(entries)}")
    matrix_from_entries(path, n, entries, first_line=first, base=0, pair_scale=0.5, repeats=False)


def read_qubo(path) -> IsingProblem:
    """A ``.qubo`` file (qbsolv's format, see the module doc) as an Ising problem, E(s) = c + Σ P_ij x_i x_j."""
    _, W, constant = read_checked(path, lambda: _read_fast(path), lambda: _read_slow(path))
    W = -W  # minimise Σ P x x = maximise xᵀ(−W)x with the off-diagonal halved above
    meta = {"source": os.fspath(path), "format": "qubo"}
    problem = qubo_to_ising(W, name=Path(path).stem, meta=meta)
    return IsingProblem(problem.Q, problem.h, problem.offset + constant, name=problem.name, meta=meta)


def write_qubo(path, problem: IsingProblem, *, comment: str | None = None) -> float:
    """Write a problem as a ``.qubo`` file; returns c with E(s) = c + Σ_{i≤j} P_ij x_i x_j (also in a comment)."""
    W, constant = ising_to_qubo(problem)
    diagonal = int(np.count_nonzero(W.diagonal()))
    couplers = upper_nonzeros(W) - diagonal
    with open(path, "w", encoding="utf-8") as stream:
        write_comments(stream, "c", "QUBO to minimise sum_{i<=j} P_ij x_i x_j, x in {0,1}^n (qbsolv .qubo format, "
                       "0-based)", constant, QUBO_OBJECTIVE, comment)
        stream.write(f"p qubo 0 {problem.n} {diagonal} {couplers}\n")
        write_entries(stream, W, base=0, part="diagonal", scale=-1.0)  # P_ii = −W_ii
        write_entries(stream, W, base=0, part="offdiagonal", scale=-2.0)  # P_ij = −2 W_ij, exact
    return constant
