"""Beasley's OR-Library ``bqp`` files: a problem count, then per problem ``n nnz`` and ``i j w`` lines
(QUBOs to maximise, see :mod:`~solvers.formats.qubo_text`)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from solvers.formats.errors import ProblemFileError
from solvers.formats.qubo_text import (FastPathError, data_lines, ising_to_qubo, matrix_from_entries,
                                       matrix_from_table, parse_ints, qubo_to_ising, read_checked, read_table,
                                       write_qubo_block)
from solvers.problem import IsingProblem

__all__ = ["read_orlib", "read_orlib_all", "write_orlib"]


def _orlib_blocks(path):
    """Per problem (header line, n, entry lines), read line by line: the slow path, for messages."""
    lines = data_lines(path)
    if not lines:
        raise ProblemFileError(f"{path}: empty OR-Library file")
    (count,) = parse_ints(path, lines[0][0], lines[0][1], 1, "the number of problems")
    blocks, pos = [], 1
    for k in range(count):
        if pos >= len(lines):
            raise ProblemFileError(f"{path}: file announces {count} problems but holds only {k}")
        number, tokens = lines[pos]
        n, nnz = parse_ints(path, number, tokens, 2, "'n nnz' for problem %d" % (k + 1))
        entries = lines[pos + 1 : pos + 1 + nnz]
        if len(entries) < nnz:
            raise ProblemFileError(f"{path}: problem {k + 1} announces {nnz} entries, file ends after {len(entries)}")
        blocks.append((number, n, entries))
        pos += 1 + nnz
    if pos != len(lines):
        raise ProblemFileError(f"{path}:{lines[pos][0]}: unexpected data after the {count} announced problems")
    return blocks


def _next_tokens(stream):
    """The tokens of the next non-blank, non-comment line of ``stream``, or None at its end."""
    for line in stream:
        text = line.split("#", 1)[0].strip()
        if text:
            return text.split()
    return None


def _read_fast(path, wanted):
    """{index: (n, W)} of the problems whose 1-based index is in ``wanted`` (None: all), and the count."""
    found = {}
    with open(path, encoding="utf-8", errors="replace") as stream:
        tokens = _next_tokens(stream)
        if tokens is None:
            raise ProblemFileError(f"{path}: empty OR-Library file")
        if len(tokens) != 1 or not tokens[0].isdigit():
            raise FastPathError("expected the number of problems on the first line")
        count = int(tokens[0])
        for k in range(1, count + 1):
            tokens = _next_tokens(stream)
            if tokens is None or len(tokens) != 2 or not all(t.isdigit() for t in tokens):
                raise FastPathError(f"expected 'n nnz' for problem {k}")
            n, nnz = int(tokens[0]), int(tokens[1])
            table = read_table(stream, nnz)
            if wanted is None or k in wanted:
                found[k] = (n, matrix_from_table(path, n, table))
        if _next_tokens(stream) is not None:
            raise FastPathError(f"unexpected data after the {count} announced problems")
    return found, count


def _read_slow(path):
    for number, n, entries in _orlib_blocks(path):
        matrix_from_entries(path, n, entries, first_line=number)


def _read(path, wanted):
    return read_checked(path, lambda: _read_fast(path, wanted), lambda: _read_slow(path))


def read_orlib_all(path) -> list[IsingProblem]:
    """Every problem of a Beasley OR-Library ``bqp`` file, as Ising problems (see module doc)."""
    stem = Path(path).stem
    found, _ = _read(path, None)
    problems = []
    for k, (n, W) in sorted(found.items()):
        meta = {"source": os.fspath(path), "format": "orlib", "index": k}
        problems.append(qubo_to_ising(W, name=f"{stem}.{k}", meta=meta))
    return problems


def read_orlib(path, *, index: int | None = None) -> IsingProblem:
    """One problem of an OR-Library ``bqp`` file.

    Parameters
    ----------
    path : path-like
    index : int, optional
        **1-based**, as in the instance names bqp50.1 … bqp50.10. Required when the file holds
        more than one problem.
    """
    if index is not None and (isinstance(index, bool) or not isinstance(index, (int, np.integer))):
        raise ProblemFileError(f"OR-Library index must be an integer, got {index!r}")
    found, count = _read(path, None if index is None else {int(index)})
    if index is None:
        if count != 1:
            raise ProblemFileError(f"{path} holds {count} problems; choose one with index 1..{count}")
        index = 1
    if not 1 <= index <= count:
        raise ProblemFileError(f"OR-Library index {index} out of range: {path} holds problems 1..{count}")
    _, W = found[int(index)]
    meta = {"source": os.fspath(path), "format": "orlib", "index": int(index)}
    return qubo_to_ising(W, name=f"{Path(path).stem}.{index}", meta=meta)


def write_orlib(path, problems) -> list[float]:
    """Write problems as an OR-Library ``bqp`` file (QUBOs to maximise).

    Parameters
    ----------
    problems : IsingProblem or sequence of IsingProblem

    Returns
    -------
    constants : list of float
        Per problem, c with E(s) = c − f(x): the constant the format cannot hold.
    """
    if isinstance(problems, IsingProblem):
        problems = [problems]
    constants = []
    with open(path, "w", encoding="utf-8") as stream:
        stream.write(f"{len(problems)}\n")
        for problem in problems:
            W, constant = ising_to_qubo(problem)
            write_qubo_block(stream, W)
            constants.append(constant)
    return constants
