"""The Ising problem every solver takes: E(s) = sᵀQs + hᵀs + offset, s ∈ {−1, +1}ⁿ.

Q is kept as the full symmetric matrix, diagonal included (the diagonal adds the constant
trace(Q), since s_i² = 1). This is the single place where energies are evaluated; the harness
uses it to recompute every solver's energy from the problem.

Q is a dense ndarray, or a ``scipy.sparse`` CSR matrix for sparsified large problems
(:func:`sparsify`). A sparsified problem carries ``dropped_mass`` = Σ|Q_ij| over the dropped
(off-diagonal, both triangles) entries: since |s_i s_j| = 1, the energy of *every* assignment
differs from the unsparsified energy by at most ``dropped_mass``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse

__all__ = ["IsingProblem", "ising_energy", "ising_energies", "sparsify", "check_real_array"]


def check_real_array(value, what: str, *, allow_bool: bool = True) -> np.ndarray:
    """``value`` as a float64 array, refusing complex, string, boolean-object and object input.

    numpy would cast complex to real with only a warning (dropping the imaginary part) and
    parse strings of digits: both hide a wrong input, so both are refused here; with
    ``allow_bool=False`` so are booleans (a boolean Q or h is a mask saved by mistake).
    """
    array = value.data if scipy.sparse.issparse(value) else np.asarray(value)
    kind = array.dtype.kind
    if kind == "c":
        raise ValueError(f"{what} is complex ({array.dtype}); only real numbers are allowed")
    if kind == "b" and not allow_bool:
        raise ValueError(f"{what} holds booleans (dtype bool), not numbers")
    if kind not in "fiub":
        raise ValueError(f"{what} must hold real numbers, got an array of dtype {array.dtype}")
    return np.asarray(array, dtype=np.float64)


def ising_energies(Q, S, h=None, offset=0.0):
    """Energies of many spin vectors.

    Parameters
    ----------
    Q : (n, n) float
        Symmetric coupling matrix.
    S : (m, n) array of ±1
        One spin vector per row.
    h : (n,) float, optional
        Linear fields.
    offset : float
        Constant term.

    Returns
    -------
    energies : (m,) float64
    """
    S = np.asarray(S, dtype=np.float64)
    if S.ndim != 2:
        raise ValueError(f"spin batch must be 2-D (m, n), got shape {S.shape}")
    if not scipy.sparse.issparse(Q):
        Q = np.asarray(Q, dtype=np.float64)
    if S.shape[1] != Q.shape[0]:
        raise ValueError(f"spin vectors have length {S.shape[1]}, problem has n = {Q.shape[0]}")
    if scipy.sparse.issparse(Q):
        energies = np.einsum("ij,ji->i", S, np.asarray(Q @ S.T))  # Q symmetric: (Q Sᵀ)ᵀ = S Q
    else:
        energies = np.einsum("ij,ij->i", S @ Q, S)
    if h is not None:
        energies += S @ np.asarray(h, dtype=np.float64)
    return energies + float(offset)


def ising_energy(Q, s, h=None, offset=0.0) -> float:
    """Energy sᵀQs + hᵀs + offset of one spin vector ``s`` of shape (n,)."""
    s = np.asarray(s)
    if s.ndim != 1:
        raise ValueError(f"spin vector must be 1-D (n,), got shape {s.shape}")
    return float(ising_energies(Q, s[None, :], h, offset)[0])


_BLOCK = 1024  # rows/columns per block of the symmetry check: bounded temporaries at any n


def _symmetric_dense(Q) -> np.ndarray:
    Q = np.array(check_real_array(Q, "Q", allow_bool=False), dtype=np.float64, copy=True)
    if Q.ndim != 2 or Q.shape[0] != Q.shape[1]:
        raise ValueError(f"Q must be a square (n, n) matrix, got shape {Q.shape}")
    n = Q.shape[0]
    largest = total = 0.0
    for a in range(0, n, _BLOCK):
        rows = Q[a : a + _BLOCK]
        if not np.all(np.isfinite(rows)):
            raise ValueError("Q has NaN or infinite entries")
        if rows.size:
            largest = max(largest, float(np.max(np.abs(rows))))
            with np.errstate(over="ignore"):
                total += float(np.abs(rows).sum())
    _check_scale(total, largest, "Q")
    tol = 1e-12 * max(1.0, largest)
    # Blocks (I, J) with I ≤ J: check |Q_IJ − Q_JIᵀ| ≤ tol, then set both to their mean
    # (bit for bit (Q + Qᵀ)/2, without an n² temporary).
    for a in range(0, n, _BLOCK):
        for b in range(a, n, _BLOCK):
            upper = Q[a : a + _BLOCK, b : b + _BLOCK]
            lower_t = Q[b : b + _BLOCK, a : a + _BLOCK].T
            difference = np.abs(upper - lower_t)
            if difference.size and difference.max() > tol:
                i, j = np.unravel_index(np.argmax(difference), difference.shape)
                i, j = a + int(i), b + int(j)
                raise ValueError(
                    f"Q is not symmetric: Q[{i},{j}] = {float(Q[i, j])!r} but Q[{j},{i}] = {float(Q[j, i])!r}"
                )
            mean = (upper + lower_t) * 0.5
            Q[a : a + _BLOCK, b : b + _BLOCK] = mean
            Q[b : b + _BLOCK, a : a + _BLOCK] = mean.T
    Q.setflags(write=False)
    return Q


#: Largest sum of |Q_ij| + |h_i| + |offset| a problem may have: past it energies (and the squares
#: that norms, eigenvalue solvers and the bound's certificate form) overflow float64.
MAX_ENERGY_SCALE = 1e150


def _check_scale(total: float, largest: float, what: str) -> None:
    if not total <= MAX_ENERGY_SCALE:  # also catches an overflow to inf
        raise ValueError(f"{what} has entries too large for float64 energies (largest magnitude {largest:.3g}, "
                         f"sum of magnitudes {total:.3g} > {MAX_ENERGY_SCALE:g}); rescale the problem")


def _symmetric_csr(Q) -> scipy.sparse.csr_matrix:
    check_real_array(Q, "Q", allow_bool=False)
    if Q.ndim != 2 or Q.shape[0] != Q.shape[1]:
        raise ValueError(f"Q must be a square (n, n) matrix, got shape {Q.shape}")
    Q = scipy.sparse.csr_matrix(Q, dtype=np.float64, copy=True)
    Q.sum_duplicates()
    if not np.all(np.isfinite(Q.data)):
        raise ValueError("Q has NaN or infinite entries")
    scale = max(1.0, float(np.abs(Q.data).max())) if Q.nnz else 1.0
    with np.errstate(over="ignore"):
        _check_scale(float(np.abs(Q.data).sum()), scale if Q.nnz else 0.0, "Q")
    asymmetry = abs(Q - Q.T)
    if asymmetry.nnz and asymmetry.max() > 1e-12 * scale:
        i, j = (int(v[0]) for v in np.nonzero(asymmetry == asymmetry.max()))
        raise ValueError(f"Q is not symmetric: Q[{i},{j}] = {float(Q[i, j])!r} but Q[{j},{i}] = {float(Q[j, i])!r}")
    Q = scipy.sparse.csr_matrix(0.5 * (Q + Q.T))
    Q.eliminate_zeros()
    Q.sort_indices()
    for array in (Q.data, Q.indices, Q.indptr):
        array.setflags(write=False)
    return Q


@dataclass(frozen=True, eq=False)  # arrays: identity is content_hash(), not ==
class IsingProblem:
    """An Ising minimization problem E(s) = sᵀQs + hᵀs + offset.

    Parameters
    ----------
    Q : (n, n) float64 ndarray, or (n, n) scipy.sparse matrix
        Symmetric, finite coupling matrix (validated); sparse input is kept as CSR.
    h : (n,) float64, optional
        Linear fields; zeros when omitted.
    offset : float
        Constant term.
    name : str
        A label for reports; it plays no part in the problem's identity.
    meta : dict
        Free-form provenance (family, seed, source file, ...).
    dropped_mass : float
        Σ|Q_ij| of the entries dropped when this problem was sparsified (0 when nothing was):
        a bound on |E(s) − E_full(s)| for every s. Part of the identity of a sparse problem.
    """

    Q: np.ndarray
    h: np.ndarray | None = None
    offset: float = 0.0
    name: str = ""
    meta: dict = field(default_factory=dict)
    dropped_mass: float = 0.0

    def __post_init__(self):
        Q = _symmetric_csr(self.Q) if scipy.sparse.issparse(self.Q) else _symmetric_dense(self.Q)
        n = Q.shape[0]
        if self.h is None:
            h = np.zeros(n)
        else:
            h = np.array(check_real_array(self.h, "h", allow_bool=False), dtype=np.float64, copy=True)
        if h.shape != (n,):  # (n, 1) included: a column is a different array, not a spelling of h
            raise ValueError(f"h must have shape ({n},), got {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("h has NaN or infinite entries")
        with np.errstate(over="ignore"):
            _check_scale(float(np.abs(h).sum()), float(np.abs(h).max()) if n else 0.0, "h")
        offset = check_real_array(self.offset, "offset")
        if offset.ndim != 0:
            raise ValueError(f"offset must be a number, got shape {offset.shape}")
        offset = float(offset)
        if not np.isfinite(offset):
            raise ValueError("offset is not finite")
        dropped = check_real_array(self.dropped_mass, "dropped_mass")
        if dropped.ndim != 0:
            raise ValueError(f"dropped_mass must be a number, got shape {dropped.shape}")
        dropped = float(dropped)
        if not (np.isfinite(dropped) and dropped >= 0.0):
            raise ValueError(f"dropped_mass must be a finite number ≥ 0, got {self.dropped_mass!r}")
        h.setflags(write=False)
        object.__setattr__(self, "Q", Q)
        object.__setattr__(self, "h", h)
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "dropped_mass", dropped)

    @property
    def n(self) -> int:
        return int(self.Q.shape[0])

    @property
    def is_sparse(self) -> bool:
        """Q is a scipy.sparse CSR matrix (solvers that need a dense Q decline such problems)."""
        return scipy.sparse.issparse(self.Q)

    @property
    def nnz(self) -> int:
        """Stored entries of Q (n² when dense)."""
        return int(self.Q.nnz) if self.is_sparse else int(self.Q.size)

    def diagonal(self) -> np.ndarray:
        """diag(Q): (n,) float64."""
        return self.Q.diagonal() if self.is_sparse else np.diagonal(self.Q).copy()

    def trace(self) -> float:
        return float(self.diagonal().sum())

    @functools.cached_property
    def energy_scale(self) -> float:
        """Σ|Q_ij| + Σ|h_i| + |offset|: bounds |E(s)|, the scale of float errors in energies."""
        if self.is_sparse:
            q_mass = np.abs(self.Q.data).sum()
        else:  # row blocks: no n² temporary (3.2 GB at n = 2·10⁴)
            q_mass = sum(float(np.abs(self.Q[a : a + _BLOCK]).sum()) for a in range(0, self.n, _BLOCK))
        return float(q_mass + np.abs(self.h).sum() + abs(self.offset))

    @property
    def has_linear(self) -> bool:
        return bool(np.any(self.h != 0.0))

    def energy(self, s) -> float:
        """Energy of one spin vector, (n,) of ±1."""
        return ising_energy(self.Q, s, self.h, self.offset)

    def energies(self, S) -> np.ndarray:
        """Energies of a batch of spin vectors, (m, n) of ±1 -> (m,)."""
        return ising_energies(self.Q, S, self.h, self.offset)

    def local_fields(self, s) -> np.ndarray:
        """Local fields f = h + 2·offdiag(Q)·s of one spin vector ``s`` (n,): (n,) float64.

        Flipping spin k changes the energy by −2·s_k·f_k (see :meth:`flip_energy_changes`).
        """
        s = np.asarray(s, dtype=np.float64)
        if s.shape != (self.n,):
            raise ValueError(f"spin vector must have shape ({self.n},), got {s.shape}")
        return self.h + 2.0 * (self.Q @ s - self.diagonal() * s)

    def flip_energy_changes(self, s) -> np.ndarray:
        """ΔE_k = E(s with s_k flipped) − E(s) for every k: (n,) float64."""
        s = np.asarray(s, dtype=np.float64)
        return -2.0 * s * self.local_fields(s)

    def couplings(self):
        """Split into the dimod Ising form: (J (n, n) strictly upper, h (n,), offset).

        E(s) = Σ_{i<j} J_ij s_i s_j + Σ h_i s_i + offset', with J_ij = 2 Q_ij and
        offset' = offset + trace(Q). J is CSR when Q is sparse.
        """
        if self.is_sparse:
            J = scipy.sparse.triu(self.Q, k=1, format="csr") * 2.0
        else:
            J = 2.0 * np.triu(self.Q, k=1)
        return J, self.h.copy(), self.offset + self.trace()

    def content_hash(self) -> str:
        """SHA-256 of the problem's numbers (Q, h, offset): its identity in result stores.

        A sparse problem hashes its CSR arrays and ``dropped_mass`` (a different, tagged byte
        stream, so it never collides with the dense problem it came from).
        """
        import hashlib

        digest = hashlib.sha256()
        digest.update(np.int64(self.n).tobytes())
        if self.is_sparse:
            digest.update(b"csr")
            for array in (self.Q.indptr.astype(np.int64), self.Q.indices.astype(np.int64), self.Q.data):
                digest.update(np.ascontiguousarray(array).tobytes())
            digest.update(np.float64(self.dropped_mass).tobytes())
        else:
            digest.update(np.ascontiguousarray(self.Q).tobytes())
        digest.update(np.ascontiguousarray(self.h).tobytes())
        digest.update(np.float64(self.offset).tobytes())
        return digest.hexdigest()


def sparsify(problem: IsingProblem, threshold: float) -> IsingProblem:
    """The problem with every off-diagonal |Q_ij| < ``threshold`` dropped, as a CSR problem.

    Parameters
    ----------
    problem : IsingProblem
        Dense or sparse.
    threshold : float
        ≥ 0. The diagonal is always kept (it is a constant, and exact).

    Returns
    -------
    IsingProblem
        Sparse, with ``dropped_mass`` = the problem's own dropped mass + Σ of the dropped |Q_ij|
        (both triangles, summed with ``math.fsum`` and rounded up), so that
        |E_sparse(s) − E_original(s)| ≤ dropped_mass for every s.
    """
    import math

    threshold = float(threshold)
    if not (math.isfinite(threshold) and threshold >= 0.0):
        raise ValueError(f"sparsify threshold must be a finite number ≥ 0, got {threshold!r}")
    n = problem.n
    if problem.is_sparse:
        coo = problem.Q.tocoo()
        rows, cols, values = coo.row, coo.col, coo.data
        dropped = (np.abs(values) < threshold) & (rows != cols)
        dropped_values = values[dropped]
        keep = ~dropped
        Q = scipy.sparse.csr_matrix((values[keep], (rows[keep], cols[keep])), shape=(n, n))
    else:
        dense = problem.Q
        rows_list, cols_list, vals_list, dropped_parts = [], [], [], []
        block = max(1, (1 << 22) // max(n, 1))  # rows per block: ~4 M entries of temporaries
        for start in range(0, n, block):
            part = dense[start : start + block]  # (b, n)
            small = np.abs(part) < threshold
            diagonal = np.arange(start, start + part.shape[0])
            small[np.arange(part.shape[0]), diagonal] = False
            dropped_parts.append(part[small])
            r, c = np.nonzero(~small & (part != 0.0))
            rows_list.append(r + start)
            cols_list.append(c)
            vals_list.append(part[r, c])
        dropped_values = np.concatenate(dropped_parts) if dropped_parts else np.zeros(0)
        Q = scipy.sparse.csr_matrix(
            (np.concatenate(vals_list), (np.concatenate(rows_list), np.concatenate(cols_list))), shape=(n, n)
        ) if n else scipy.sparse.csr_matrix((0, 0))
    mass = math.fsum(np.abs(dropped_values).tolist()) if dropped_values.size < 1 << 20 else float(
        np.abs(dropped_values).sum(dtype=np.float64) * (1.0 + n * 2.0**-52))
    mass = math.nextafter(mass, math.inf) if mass > 0 else 0.0
    meta = {**problem.meta, "sparsify_threshold": threshold}
    return IsingProblem(Q, problem.h, problem.offset, problem.name, meta, dropped_mass=problem.dropped_mass + mass)
