"""What the QUBO text formats (OR-Library, MQLib) share: the QUBO ↔ Ising conversion and the parsing.

They describe f(x) = xᵀWx to **maximise** over x ∈ {0, 1}ⁿ, with W symmetric and each off-diagonal
pair listed once (so it counts twice in the sum). With x = (1 + s)/2 the conversion to Ising
minimisation is

    E(s) = −f(x) = sᵀQs + hᵀs + offset,   Q = −W/4,   h = −(W·1)/2,   offset = −(1ᵀW1)/4,

which is exact for integer (indeed any dyadic) coefficients. The way back,
f(x) = c − E(s) with W = −(4Q + diag(2h − 4Q·1)) and c = 1ᵀQ1 − Σh + offset, loses the constant
c, which these formats cannot store: the writers return it.

Rows of ``x`` map to spins by s = 2x − 1 (x = 1 ⇔ s = +1) everywhere.
"""

from __future__ import annotations

import math

import numpy as np

from solvers.formats.errors import ProblemFileError
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["qubo_to_ising", "ising_to_qubo", "number_text", "data_lines", "parse_ints", "matrix_from_entries",
           "write_qubo_block"]


def qubo_to_ising(W, *, name: str = "", meta: dict | None = None) -> IsingProblem:
    """Ising minimisation problem equivalent to maximising xᵀWx over x ∈ {0, 1}ⁿ.

    Parameters
    ----------
    W : (n, n) float
        Symmetric QUBO matrix (diagonal = linear terms, each off-diagonal pair counts twice).

    Returns
    -------
    IsingProblem
        With E(s) = −xᵀWx for s = 2x − 1.
    """
    W = np.asarray(W, dtype=np.float64)
    Q = -0.25 * W
    h = -0.5 * W.sum(axis=1)
    offset = -0.25 * float(W.sum())
    return IsingProblem(Q, h, offset, name=name, meta=dict(meta or {}))


def ising_to_qubo(problem: IsingProblem) -> tuple[np.ndarray, float]:
    """QUBO to maximise, equivalent to the Ising problem up to a constant.

    Returns
    -------
    W : (n, n) float64
        Symmetric, with f(x) = xᵀWx.
    constant : float
        c such that E(s) = c − f(x) for s = 2x − 1.
    """
    Q, h = problem.Q, problem.h
    row_sums = Q.sum(axis=1)  # (n,)
    W_min = 4.0 * Q
    W_min[np.diag_indices_from(W_min)] += 2.0 * h - 4.0 * row_sums
    constant = float(row_sums.sum()) - float(h.sum()) + problem.offset
    return -W_min, constant


def number_text(value: float) -> str:
    """Shortest text that reads back as exactly ``value`` (integers without a decimal point)."""
    value = float(value)
    if value == int(value) and abs(value) < 2**53:
        return str(int(value))
    return repr(value)


def data_lines(path) -> list[tuple[int, list[str]]]:
    """(line number, tokens) of the non-blank, non-comment lines of a text file."""
    rows = []
    with open(path, encoding="utf-8", errors="replace") as stream:
        for number, line in enumerate(stream, start=1):
            text = line.split("#", 1)[0].strip()
            if text:
                rows.append((number, text.split()))
    return rows


def parse_ints(path, number, tokens, count, what) -> list[int]:
    """The ``count`` integers ≥ 0 of a header line (counts all), or one error naming ``what`` was expected there."""
    if len(tokens) != count:
        raise ProblemFileError(f"{path}:{number}: expected {what}, got {' '.join(tokens)!r}")
    try:
        values = [int(t) for t in tokens]
    except ValueError:
        raise ProblemFileError(f"{path}:{number}: expected {what}, got {' '.join(tokens)!r}") from None
    if any(v < 0 for v in values):
        raise ProblemFileError(f"{path}:{number}: expected {what}, got a negative count in {' '.join(tokens)!r}")
    return values


def matrix_from_entries(path, n, entries, *, first_line) -> np.ndarray:
    """Symmetric (n, n) matrix from 1-indexed ``(line, i, j, value)`` entries, each pair once."""
    if n < 0:
        raise ProblemFileError(f"{path}:{first_line}: negative number of variables {n}")
    # The dense matrix and the Ising problem made from it (Q and its validated copy).
    require_memory(3 * 8.0 * n * n, f"{path}: a QUBO of n = {n} variables (dense float64)")
    W = np.zeros((n, n))
    seen: dict[tuple[int, int], float] = {}
    for number, tokens in entries:
        if len(tokens) != 3:
            raise ProblemFileError(f"{path}:{number}: expected 'i j value', got {' '.join(tokens)!r}")
        try:
            i, j = int(tokens[0]), int(tokens[1])
            value = float(tokens[2])
        except ValueError:
            raise ProblemFileError(f"{path}:{number}: expected 'i j value', got {' '.join(tokens)!r}") from None
        if not (1 <= i <= n and 1 <= j <= n):
            raise ProblemFileError(f"{path}:{number}: index ({i}, {j}) outside 1..{n}")
        if not math.isfinite(value):
            raise ProblemFileError(f"{path}:{number}: coefficient {tokens[2]!r} is not finite")
        key = (min(i, j), max(i, j))
        if key in seen:
            if seen[key] != value:
                raise ProblemFileError(
                    f"{path}:{number}: entry ({i}, {j}) = {value!r} contradicts an earlier entry "
                    f"{seen[key]!r} for the same pair (the matrix must be symmetric)"
                )
            continue  # a full-matrix listing repeats each pair with the same value
        seen[key] = value
        W[i - 1, j - 1] = value
        W[j - 1, i - 1] = value
    return W


def write_qubo_block(stream, W) -> None:
    n = W.shape[0]
    rows, cols = np.nonzero(np.triu(W))
    stream.write(f"{n} {len(rows)}\n")
    for i, j in zip(rows.tolist(), cols.tolist()):
        stream.write(f"{i + 1} {j + 1} {number_text(W[i, j])}\n")
