"""MQLib/rudy edge-list files: ``n m`` then m lines ``i j w`` (1-indexed, ``#`` comments), as a QUBO to
maximise or a Max-Cut instance (see :mod:`~solvers.formats.qubo_text`).

This is the format MQLib's binary reads with ``-fQ`` (``Instance::Load``, ``QUBOInstance``): a line
``i i w`` is the linear term W_ii, a line ``i j w`` (i ≠ j) adds 2·w·x_i·x_j to the objective
(``QUBOSolution::PopulateFromAssignments``), so the objective is xᵀWx with W symmetric and each pair
listed once. MQLib would add up a pair listed twice; this reader refuses it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from solvers.formats.errors import ProblemFileError
from solvers.formats.qubo_text import (FastPathError, comment_constant, data_lines, ising_to_qubo,
                                       matrix_from_entries, matrix_from_table, parse_ints, qubo_to_ising, read_checked,
                                       read_table, write_comments, write_qubo_block)
from solvers.problem import IsingProblem

__all__ = ["read_mqlib", "write_mqlib", "MQLIB_OBJECTIVE"]

#: How the constant comment of an MQLib file names its objective.
MQLIB_OBJECTIVE = "- x'Wx"


def _header(stream):
    """(comment lines before the header, header line number, n, m) of an open MQLib file."""
    comments = []
    for number, line in enumerate(stream, start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            comments.append(line)
            continue
        return comments, number, text.split()
    return comments, None, None


def _read_fast(path):
    with open(path, encoding="utf-8", errors="replace") as stream:
        comments, number, tokens = _header(stream)
        if number is None:
            raise ProblemFileError(f"{path}: empty MQLib file")
        n, m = parse_ints(path, number, tokens, 2, "'n m' on the first line")
        if n < 0:
            raise ProblemFileError(f"{path}:{number}: negative number of variables {n}")
        table = read_table(stream, m)
        if any(line.split("#", 1)[0].strip() for line in stream):
            raise FastPathError(f"header announces {m} data lines, file holds more")
    return n, matrix_from_table(path, n, table, repeats=False), comment_constant(comments)


def _read_slow(path):
    lines = data_lines(path)
    if not lines:
        raise ProblemFileError(f"{path}: empty MQLib file")
    number, tokens = lines[0]
    n, m = parse_ints(path, number, tokens, 2, "'n m' on the first line")
    entries = lines[1:]
    if len(entries) != m:
        raise ProblemFileError(f"{path}: header announces {m} data lines, file holds {len(entries)}")
    matrix_from_entries(path, n, entries, first_line=number, repeats=False)


def read_mqlib(path, *, kind: str = "qubo") -> IsingProblem:
    """An MQLib/rudy edge-list file: ``n m`` then m lines ``i j w`` (1-indexed, ``#`` comments).

    Parameters
    ----------
    kind : {"qubo", "maxcut"}
        ``"qubo"``: w = W_ij of a QUBO to maximise (MQLib ``-fQ``), E(s) = c − xᵀWx with the c of
        the file's constant comment (written by :func:`write_mqlib`; 0 without one).
        ``"maxcut"``: an edge of weight w of a Max-Cut instance (MQLib ``-fM``), maximise
        Σ w_ij (1 − s_i s_j)/2; the Ising problem is its negation, E(s) = Σ_{i<j} (w_ij/2) s_i s_j − Σ w_ij/2.
    """
    if kind not in ("qubo", "maxcut"):
        raise ValueError(f"kind must be 'qubo' or 'maxcut', got {kind!r}")
    _, W, constant = read_checked(path, lambda: _read_fast(path), lambda: _read_slow(path))
    meta = {"source": os.fspath(path), "format": f"mqlib-{kind}"}
    if kind == "qubo":
        problem = qubo_to_ising(W, name=Path(path).stem, meta=meta)
        if constant == 0.0:
            return problem
        return IsingProblem(problem.Q, problem.h, problem.offset + constant, name=problem.name, meta=meta)
    if np.any(np.diag(W) != 0.0):
        raise ProblemFileError(f"{path}: a Max-Cut edge list cannot have self-loops (i i w)")
    Q = 0.25 * W  # Σ_{i<j} (w/2) s_i s_j = sᵀ(W/4)s
    return IsingProblem(Q, None, -0.25 * float(W.sum()), name=Path(path).stem, meta=meta)


def write_mqlib(path, problem: IsingProblem, *, comment: str | None = None) -> float:
    """Write a problem as an MQLib QUBO file (maximise xᵀWx); returns the constant c (see module doc).

    c is also stated in a comment line that :func:`read_mqlib` reads back (MQLib skips it).
    """
    W, constant = ising_to_qubo(problem)
    with open(path, "w", encoding="utf-8") as stream:
        write_comments(stream, "#", "QUBO to maximise x'Wx, x in {0,1}^n (MQLib format)", constant, MQLIB_OBJECTIVE,
                       comment)
        write_qubo_block(stream, W)
    return constant
