"""What the QUBO text formats (OR-Library, MQLib) share: the QUBO ↔ Ising conversion and the parsing.

They describe f(x) = xᵀWx to **maximise** over x ∈ {0, 1}ⁿ, with W symmetric and each off-diagonal
pair listed once (so it counts twice in the sum). With x = (1 + s)/2 the conversion to Ising
minimisation is

    E(s) = −f(x) = sᵀQs + hᵀs + offset,   Q = −W/4,   h = −(W·1)/2,   offset = −(1ᵀW1)/4,

which is exact for integer (indeed any dyadic) coefficients. The way back,
f(x) = c − E(s) with W = −(4Q + diag(2h − 4Q·1)) and c = 1ᵀQ1 − Σh + offset, loses the constant
c, which these formats cannot store: the writers return it.

Rows of ``x`` map to spins by s = 2x − 1 (x = 1 ⇔ s = +1) everywhere.

**The constant.** A writer whose format has comments (MQLib ``#``, the plain QUBO ``c``) states c in
one comment line, :func:`constant_comment`, which its reader gives back (:func:`comment_constant`):
a round trip through qubo-bench keeps every energy, and other programs skip the line.

**Speed.** Readers parse the entry lines with ``numpy.loadtxt`` (C) and check them vectorised
(:func:`matrix_from_table`); only a file that fails these checks is read again line by line
(:func:`data_lines`, :func:`matrix_from_entries`) for an error that names the line. Writers format
one matrix row at a time (:func:`write_entries`), integers without a decimal point, other values
by ``repr`` (the shortest text that reads back exactly).
"""

from __future__ import annotations

import math
import os
import re

import numpy as np
import scipy.sparse

from solvers.formats.errors import ProblemFileError
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["qubo_to_ising", "ising_to_qubo", "number_text", "data_lines", "parse_ints", "matrix_from_entries",
           "write_qubo_block", "write_entries", "upper_nonzeros", "constant_comment", "comment_constant", "write_comments",
           "read_table", "matrix_from_table", "FastPathError", "read_checked"]

#: Files up to this size are read a second time, line by line, to name the bad line of a file the
#: fast reader refuses; larger ones get the fast reader's message (no line number).
SLOW_PATH_BYTES = 64 * 2**20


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
    W : (n, n) float64, or CSR for a sparse problem
        Symmetric, with f(x) = xᵀWx.
    constant : float
        c such that E(s) = c − f(x) for s = 2x − 1.
    """
    Q, h = problem.Q, problem.h
    if problem.is_sparse:  # CSR in, CSR out: W has the pattern of Q plus the diagonal
        import scipy.sparse

        row_sums = np.asarray(Q.sum(axis=1)).reshape(-1)  # (n,)
        W = (-4.0 * Q - scipy.sparse.diags(2.0 * h - 4.0 * row_sums)).tocsr()
        W.eliminate_zeros()
        return W, float(row_sums.sum()) - float(h.sum()) + problem.offset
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


def matrix_from_entries(path, n, entries, *, first_line, base: int = 1, pair_scale: float = 1.0,
                        repeats: bool = True) -> np.ndarray:
    """Symmetric (n, n) matrix from ``(line, [i, j, value])`` entries (indices from ``base``).

    ``pair_scale`` multiplies off-diagonal values; ``repeats``: a pair may be listed again with the
    same value (a full-matrix listing), else a second listing is refused.
    """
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
        if not (base <= i < n + base and base <= j < n + base):
            raise ProblemFileError(f"{path}:{number}: index ({i}, {j}) outside {base}..{n - 1 + base}")
        if not math.isfinite(value):
            raise ProblemFileError(f"{path}:{number}: coefficient {tokens[2]!r} is not finite")
        key = (min(i, j), max(i, j))
        if key in seen:
            if not repeats:
                raise ProblemFileError(f"{path}:{number}: pair ({i}, {j}) is listed twice (this format lists each "
                                       "pair once)")
            if seen[key] != value:
                raise ProblemFileError(
                    f"{path}:{number}: entry ({i}, {j}) = {value!r} contradicts an earlier entry "
                    f"{seen[key]!r} for the same pair (the matrix must be symmetric)"
                )
            continue  # a full-matrix listing repeats each pair with the same value
        seen[key] = value
        if i != j:
            value *= pair_scale
        W[i - base, j - base] = value
        W[j - base, i - base] = value
    return W


def write_qubo_block(stream, W) -> None:
    """``n m`` and the m lines ``i j w`` (1-based) of W's upper triangle, diagonal included."""
    stream.write(f"{W.shape[0]} {upper_nonzeros(W)}\n")
    write_entries(stream, W, base=1)


def upper_nonzeros(W) -> int:
    """Non-zero entries of the upper triangle (diagonal included) of a symmetric W, without a copy."""
    if scipy.sparse.issparse(W):
        W = W.tocsr()
        total, diagonal = W.count_nonzero(), int(np.count_nonzero(W.diagonal()))
    else:
        total, diagonal = int(np.count_nonzero(W)), int(np.count_nonzero(np.diagonal(W)))
    return (total + diagonal) // 2


def _row_entries(W, i, start):
    """(columns, values) of the non-zeros of row ``i`` at columns ≥ ``start``."""
    if scipy.sparse.issparse(W):
        lo, hi = W.indptr[i], W.indptr[i + 1]
        cols, vals = W.indices[lo:hi], W.data[lo:hi]
        keep = (cols >= start) & (vals != 0.0)
        order = np.argsort(cols[keep], kind="stable")
        return cols[keep][order], vals[keep][order]
    row = W[i, start:]
    cols = np.flatnonzero(row)
    return cols + start, row[cols]


def _value_texts(values) -> list[str]:
    """Exact texts of ``values``: integers without a decimal point, others by ``repr``."""
    if np.all(values == np.trunc(values)) and np.all(np.abs(values) < 2.0**53):
        return list(map(str, values.astype(np.int64).tolist()))
    return list(map(repr, values.tolist()))


def write_entries(stream, W, *, base: int, part: str = "upper", scale: float = 1.0) -> int:
    """Write ``i j w`` lines of a symmetric W, one row at a time; returns how many.

    Parameters
    ----------
    W : (n, n) float64 array or scipy.sparse matrix
    base : {0, 1}
        Index of the first variable.
    part : {"upper", "diagonal", "offdiagonal"}
        The upper triangle with its diagonal, the diagonal only, or the strict upper triangle.
    scale : float
        Each value is written times ``scale`` (±1, ±2: exact).
    """
    if scipy.sparse.issparse(W):
        W = W.tocsr()
    n = W.shape[0]
    column_text = [str(j + base) for j in range(n)]
    written = 0
    for i in range(n):
        if part == "diagonal":
            value = W[i, i]
            if value != 0.0:
                (text,) = _value_texts(np.array([scale * float(value)]))
                stream.write(f"{column_text[i]} {column_text[i]} {text}\n")
                written += 1
            continue
        cols, vals = _row_entries(W, i, i + (part == "offdiagonal"))
        if not len(cols):
            continue
        prefix = column_text[i] + " "
        stream.write("".join([f"{prefix}{column_text[j]} {t}\n" for j, t in zip(cols.tolist(), _value_texts(scale * vals))]))
        written += len(cols)
    return written


# ------------------------------------------------------------------------------ the constant


def constant_comment(constant: float, objective: str) -> str:
    """The comment text (without its comment mark) that states c: ``Ising energy E(s) = c <objective>``."""
    return f"Ising energy E(s) = {number_text(constant)} {objective} with s = 2x - 1"


def write_comments(stream, mark: str, title: str, constant: float, objective: str, comment: str | None) -> None:
    """A text file's comment lines: its ``title``, the :func:`constant_comment`, then each line of ``comment``."""
    stream.write(f"{mark} {title}\n{mark} {constant_comment(constant, objective)}\n")
    for line in str(comment or "").splitlines():
        stream.write(f"{mark} {line}\n")


_CONSTANT = re.compile(r"^\s*[#c]\s*Ising energy E\(s\) = (\S+) ")


def comment_constant(lines) -> float:
    """c from a :func:`constant_comment` line among ``lines`` (0 when none states it)."""
    for line in lines:
        match = _CONSTANT.match(line)
        if match:
            try:
                value = float(match.group(1))
            except ValueError:
                continue
            if math.isfinite(value):
                return value
    return 0.0


# ------------------------------------------------------------------------------ fast reading


class FastPathError(ValueError):
    """The fast reader refuses the file; :func:`read_checked` decides which message the user sees."""


def read_table(stream, count: int, *, comments: str = "#") -> np.ndarray:
    """The next ``count`` entry lines of ``stream`` as a (count, 3) float64 array (numpy's C parser).

    Blank and comment lines are skipped; the stream is left just after the last entry line.
    """
    if count == 0:
        return np.zeros((0, 3))
    try:
        table = np.loadtxt(stream, dtype=np.float64, comments=comments, max_rows=count, ndmin=2)
    except ValueError as exc:
        raise FastPathError(str(exc)) from None
    if table.shape != (count, 3):
        raise FastPathError(f"expected {count} lines 'i j value', read {table.shape[0]} of {table.shape[1]} columns")
    return table


def matrix_from_table(path, n: int, table, *, base: int = 1, pair_scale: float = 1.0, repeats: bool = True) -> np.ndarray:
    """Symmetric (n, n) W from (m, 3) rows ``i j w``, checked as :func:`matrix_from_entries` does.

    ``pair_scale`` multiplies off-diagonal values (½ for a format that counts each pair once);
    ``repeats`` as in :func:`matrix_from_entries`.
    Raises :class:`FastPathError` for an index out of range, a non-integer index, a value that is
    not finite, or two different values for one pair.
    """
    require_memory(3 * 8.0 * n * n, f"{path}: a QUBO of n = {n} variables (dense float64)")
    i, j, w = table[:, 0], table[:, 1], table[:, 2]
    if np.any(i != np.trunc(i)) or np.any(j != np.trunc(j)):
        raise FastPathError("an index is not an integer")
    i, j = i.astype(np.int64) - base, j.astype(np.int64) - base
    if np.any((i < 0) | (i >= n) | (j < 0) | (j >= n)):
        raise FastPathError(f"an index lies outside {base}..{n - 1 + base}")
    if not np.all(np.isfinite(w)):
        raise FastPathError("a coefficient is not finite")
    low, high = np.minimum(i, j), np.maximum(i, j)
    key = low * n + high
    order = np.argsort(key, kind="stable")
    repeated = key[order][1:] == key[order][:-1]
    if not repeats and np.any(repeated):
        raise FastPathError("a pair is listed twice (this format lists each pair once)")
    if np.any(w[order][1:][repeated] != w[order][:-1][repeated]):
        raise FastPathError("two entries for the same pair differ (the matrix must be symmetric)")
    w = np.where(low == high, w, w * pair_scale)
    W = np.zeros((n, n))
    W[low, high] = w
    W[high, low] = w
    return W


def read_checked(path, fast, slow):
    """``fast()``; when it refuses the file, ``slow()`` names the bad line (small files only).

    Parameters
    ----------
    fast, slow : callable
        Read the file; ``slow`` raises :class:`ProblemFileError` with a line number for any file
        ``fast`` refuses with :class:`FastPathError`.
    """
    try:
        return fast()
    except FastPathError as exc:
        if os.path.getsize(path) <= SLOW_PATH_BYTES:
            slow()
        raise ProblemFileError(f"{path}: {exc}") from None
