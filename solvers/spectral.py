"""Spectral rounding: spins from the signs of the lowest eigenvectors of the coupling matrix.

The diagonal of Q only adds the constant trace(Q), so the coupling matrix is C = offdiag(Q).
With linear fields the problem is homogenised with an extra spin s₀ = +1:
E(s) − const = [1, s]ᵀ [[0, hᵀ/2], [h/2, C]] [1, s], and every eigenvector is oriented so that
its s₀ component is ≥ 0 before taking signs. Sign of the lowest eigenvector is the classic
relaxation bound's rounding; ``num_vectors = k > 1`` adds randomized (Goemans–Williamson-style)
rounding: sign(V r) for Gaussian r in the span of the k lowest eigenvectors V, best of
``num_samples``. The optional greedy one-flip polish is reported separately in ``info``
(``energy_before_polish``, ``energy_after_polish``, ``polish_flips``).

The lowest eigenvalue also gives a (weak) lower bound, reported as ``lower_bound``:
sᵀCs ≥ n·λ_min, or (n + 1)·λ_min of the homogenised matrix with fields.

**Eigensolvers.** Up to ``dense_max_n`` spins (dense Q) LAPACK's ``eigh`` computes the k lowest
pairs exactly. Above it, and for sparse Q, ARPACK's Lanczos (``scipy.sparse.linalg.eigsh``,
``which="SA"``) works on a matrix-free operator (no n² copy), started from a vector drawn from
the seed with a fixed iteration cap, so the work is fixed and the result the same under any
load. Lanczos is not guaranteed to find the lowest eigenvalue, so that path reports no lower
bound.

**Time limit.** What follows the eigensolver — the roundings' energies, the polish, and the
energy of the result that :meth:`Solver.solve` and the harness evaluate — costs matrix–vector
passes too (51 roundings at n = 10⁴ dense: 1.4 s, twenty passes). The Lanczos iteration therefore
stops while :data:`RESERVED_PASSES` passes (at the slowest pass measured) are left; the random
roundings are evaluated in blocks, each only if it is expected to fit beside that reserve; the
polish stops with the reserve for the final evaluations. :meth:`SpectralSolver.skip_time_limit`
declines a run when even the reserve and one Lanczos pass cannot fit, a priori at
:data:`MATVEC_RATE`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from threadpoolctl import threadpool_limits

from solvers.params import check_bool, check_choice, check_int
from solvers.memory import require_memory
from solvers.base import Deadline, Solver, SolverOutput
from solvers.harness import canonical_minimizer
from solvers.problem import IsingProblem

__all__ = ["SpectralSolver", "greedy_descent", "MATVEC_RATE", "RESERVED_PASSES"]

#: Stored entries of Q per second of one matrix–vector pass, a priori (for declining only): a
#: dense pass at n = 10⁴ took 0.07 s at load 4 (1.5·10⁹/s); a busy machine is several times slower.
MATVEC_RATE = 2e8

#: Passes kept for after the eigensolver: the sign rounding's energy, the polish's local fields,
#: and the result's energy in :meth:`Solver.solve` and in the harness.
RESERVED_PASSES = 4

#: Random roundings evaluated per block (a (block, n) × (n, n) product).
ROUNDING_BLOCK = 8


class _Reserve:
    """``deadline`` expired ``seconds()`` early: what ``greedy_descent`` and the blocks check."""

    def __init__(self, deadline: Deadline, seconds):
        self.deadline, self.seconds = deadline, seconds

    def expired(self) -> bool:
        limit = self.deadline.time_limit
        return limit is not None and self.deadline.elapsed() + self.seconds() >= limit


def greedy_descent(problem: IsingProblem, spins, deadline: Deadline | None = None) -> tuple[np.ndarray, int]:
    """Flip the spin with the most negative energy change until none lowers the energy.

    Parameters
    ----------
    spins : (n,) array of ±1
    deadline : Deadline, optional
        Stop early when expired.

    Returns
    -------
    spins : (n,) int8
        A one-flip local minimum (unless stopped by the deadline).
    flips : int
    """
    s = np.asarray(spins, dtype=np.float64).copy()
    fields = problem.local_fields(s)  # (n,)
    Q, sparse = problem.Q, problem.is_sparse
    scale = float(np.abs(fields).max()) if s.size else 0.0
    tol = 1e-12 * max(1.0, scale)
    flips = 0
    while s.size:
        gains = -2.0 * s * fields  # (n,) ΔE per flip
        k = int(np.argmin(gains))
        if gains[k] >= -tol:
            break
        s[k] = -s[k]
        # Flipping s_k changes every other field f_j by 4·Q_jk·s_k' (Q symmetric: row k), its own by 0.
        own = fields[k]
        if sparse:
            start, end = Q.indptr[k], Q.indptr[k + 1]
            fields[Q.indices[start:end]] += 4.0 * Q.data[start:end] * s[k]
        else:
            fields += 4.0 * Q[k] * s[k]
        fields[k] = own
        flips += 1
        if deadline is not None and flips % 64 == 0 and deadline.expired():
            break
    return s.astype(np.int8), flips


class _Passes:
    """Count and slowest duration of the matrix–vector passes, on the deadline's clock."""

    def __init__(self, deadline: Deadline | None):
        self.clock = deadline.clock if deadline is not None else Deadline.clock
        self.count, self.slowest = 0, 0.0

    def record(self, seconds: float) -> None:
        self.count += 1
        self.slowest = max(self.slowest, seconds)


class _OutOfTime(Exception):
    """Raised inside ARPACK's matrix-vector callback when the time limit is reached."""


def _signs(vectors) -> np.ndarray:
    return np.where(vectors >= 0.0, 1, -1).astype(np.int8)


class SpectralSolver(Solver):
    """Sign of the lowest eigenvector(s) of the coupling matrix, optionally polished.

    Parameters
    ----------
    num_vectors : int
        k lowest eigenvectors used; 1 means plain sign rounding.
    num_samples : int
        Random roundings in the span of the k vectors (used when k > 1).
    polish : bool
        Finish with a greedy one-flip descent.
    eigensolver : {"by-size", "dense", "lanczos"}
        "by-size": dense ``eigh`` up to ``dense_max_n`` spins with a dense Q, Lanczos otherwise.
    dense_max_n : int
        Largest n for the dense eigensolver under "by-size".
    """

    name = "spectral"
    accepts_sparse = True

    def __init__(self, *, num_vectors: int = 1, num_samples: int = 100, polish: bool = False,
                 eigensolver: str = "by-size", dense_max_n: int = 2000):
        self.num_vectors = check_int(self.name, "num_vectors", num_vectors, minimum=1)
        self.num_samples = check_int(self.name, "num_samples", num_samples, minimum=0)
        self.polish = check_bool(self.name, "polish", polish)
        self.eigensolver = check_choice(self.name, "eigensolver", eigensolver, ("by-size", "dense", "lanczos"))
        self.dense_max_n = check_int(self.name, "dense_max_n", dense_max_n, minimum=1)

    def uses_lanczos(self, problem: IsingProblem) -> bool:
        if self.eigensolver != "by-size":
            return self.eigensolver == "lanczos"
        return problem.is_sparse or problem.n > self.dense_max_n

    def skip(self, problem: IsingProblem) -> tuple[bool, str]:
        if problem.is_sparse and self.eigensolver == "dense":
            return True, "spectral with eigensolver='dense' needs a dense Q; this problem is sparse"
        return super().skip(problem)

    def _lowest_pairs(self, problem: IsingProblem, k: int, seed: int, deadline: Deadline | None = None,
                      passes: "_Passes | None" = None):
        """(k,) eigenvalues and (m, k) eigenvectors of the (homogenised) coupling matrix.

        On the Lanczos path the iteration stops when only the reserve for what follows
        (:data:`RESERVED_PASSES` × the slowest pass in ``passes``) is left before ``deadline``
        (never before the first pass): then the eigenvalues are NaN and the vector is the last
        Krylov vector (valid spins, no eigenvector).
        """
        passes = passes if passes is not None else _Passes(deadline)
        n, linear = problem.n, problem.has_linear
        m = n + 1 if linear else n
        if not self.uses_lanczos(problem):
            require_memory(3 * 8.0 * m * m, f"spectral: dense eigendecomposition of {m} × {m}")
            C = np.array(problem.Q, dtype=np.float64)  # (n, n)
            np.fill_diagonal(C, 0.0)
            if linear:
                M = np.zeros((m, m))
                M[0, 1:] = M[1:, 0] = 0.5 * problem.h
                M[1:, 1:] = C
                del C
            else:
                M = C
            # One BLAS thread: LAPACK's multithreaded eigensolver on a few hundred rows spins on a
            # busy machine (0.9 s median, 2.6 s worst at n = 400, load 7.6, against 0.04 s).
            with threadpool_limits(limits=1, user_api="blas"):
                return scipy.linalg.eigh(M, subset_by_index=[0, k - 1])
        Q, d, half_h = problem.Q, problem.diagonal(), 0.5 * problem.h

        last = {}
        reserve = _Reserve(deadline, lambda: RESERVED_PASSES * passes.slowest) if deadline is not None else None

        def matvec(x):
            x = np.asarray(x, dtype=np.float64).reshape(-1)
            if reserve is not None and passes.count and reserve.expired():
                last["x"] = x.copy()
                raise _OutOfTime
            start = passes.clock()
            if not linear:
                y = Q @ x - d * x
            else:
                y = np.empty(m)
                y[0] = half_h @ x[1:]
                y[1:] = Q @ x[1:] - d * x[1:] + half_h * x[0]
            passes.record(passes.clock() - start)
            return y

        operator = scipy.sparse.linalg.LinearOperator((m, m), matvec=matvec, dtype=np.float64)
        v0 = np.random.default_rng([seed, 2]).standard_normal(m)
        ncv = min(m - 1, max(2 * k + 1, 20))
        if k >= m - 1 or m < 3:  # ARPACK needs k < m − 1: tiny problems go to eigh
            dense = operator @ np.eye(m)
            return scipy.linalg.eigh(dense, subset_by_index=[0, k - 1])
        try:
            values, vectors = scipy.sparse.linalg.eigsh(operator, k=k, which="SA", v0=v0, ncv=ncv,
                                                        maxiter=max(300, 10 * m // ncv), tol=1e-10)
        except _OutOfTime:
            return np.full(1, np.nan), last["x"][:, None]
        except scipy.sparse.linalg.ArpackNoConvergence as exc:  # keep what converged, if anything
            if len(exc.eigenvalues) == 0:
                raise RuntimeError("spectral: Lanczos found no eigenpair within its iteration cap") from None
            values, vectors = exc.eigenvalues, exc.eigenvectors
        order = np.argsort(values)
        return values[order], vectors[:, order]

    def pass_seconds(self, problem: IsingProblem) -> float:
        """A-priori seconds of one matrix–vector pass (stored entries at :data:`MATVEC_RATE`)."""
        entries = float(problem.nnz) if problem.is_sparse else float(problem.n) ** 2
        return entries / MATVEC_RATE

    def skip_time_limit(self, problem: IsingProblem, time_limit: float) -> tuple[bool, str]:
        """Decline when one Lanczos pass and the reserve after it (:data:`RESERVED_PASSES`) are
        not expected to fit in ``time_limit`` (a priori, at :data:`MATVEC_RATE`). The dense
        eigensolver is not timed: it runs up to ``dense_max_n`` spins only."""
        if not self.uses_lanczos(problem):
            return False, ""
        seconds = (1 + RESERVED_PASSES) * self.pass_seconds(problem)
        if seconds <= time_limit:
            return False, ""
        return True, (f"spectral: one Lanczos matrix-vector pass and the {RESERVED_PASSES} kept for the roundings and "
                      f"the result's energy are expected to take ~{seconds:.3g} s on n = {problem.n} "
                      f"({problem.nnz} stored entries at {MATVEC_RATE:.3g}/s), more than the time limit of "
                      f"{time_limit:g} s")

    def _planned_roundings(self, num_vectors: int) -> int:
        return 1 + (self.num_samples if num_vectors > 1 else 0)

    def _roundings(self, problem: IsingProblem, vectors, seed: int, deadline: Deadline, passes: _Passes):
        """The sign rounding and, in blocks while time allows, the random ones; with energies.

        The random directions are drawn all at once from the seed, so the roundings evaluated
        are the first ones of the untimed run. A block starts only when it is expected to end
        (at the slowest block so far, or the block size × one pass) with the reserve left.
        """
        candidates = _signs(vectors[:, :1]).T  # (1, n)
        energies = problem.energies(candidates)
        if vectors.shape[1] < 2 or not self.num_samples:
            return candidates, energies
        directions = np.random.default_rng(seed).standard_normal((vectors.shape[1], self.num_samples))  # (k, r)
        blocks, values = [candidates], [energies]
        slowest = ROUNDING_BLOCK * passes.slowest
        for start in range(0, self.num_samples, ROUNDING_BLOCK):
            if _Reserve(deadline, lambda: slowest + (RESERVED_PASSES - 1) * passes.slowest).expired():
                break
            began = deadline.elapsed()
            block = _signs(vectors @ directions[:, start : start + ROUNDING_BLOCK]).T  # (b, n)
            blocks.append(block)
            values.append(problem.energies(block))
            slowest = max(slowest, deadline.elapsed() - began)
        return np.concatenate(blocks), np.concatenate(values)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        n = problem.n
        linear = problem.has_linear
        m = n + 1 if linear else n
        k = min(self.num_vectors, m)
        lanczos = self.uses_lanczos(problem)
        passes = _Passes(deadline)
        values, vectors = self._lowest_pairs(problem, k, seed, deadline, passes)  # (k,), (m, k)
        if linear:
            vectors = vectors * np.where(vectors[0] < 0.0, -1.0, 1.0)  # orient so s₀ = +1
            vectors = vectors[1:]
        S, energies = self._roundings(problem, vectors, seed, deadline, passes)  # (r, n), (r,)
        cut = bool(np.isnan(values[0])) or len(S) < self._planned_roundings(vectors.shape[1])
        best = canonical_minimizer(problem, S, energies)
        spins = S[best]
        trace = [(deadline.elapsed(), float(energies[best]))]
        info = {"eigenvalues": [] if np.isnan(values[0]) else np.asarray(values).tolist(), "roundings": len(S),
                "energy_before_polish": float(energies[best]), "eigensolver": "lanczos" if lanczos else "dense",
                "matvecs": passes.count, "slowest_matvec_seconds": passes.slowest}
        lower_bound = None
        if np.isnan(values[0]):
            info["reason"] = "the time limit ended the Lanczos iteration: spins from its last vector"
        elif not lanczos:
            # [1, s] (or s) has squared norm m = n + 1 (or n), so the quadratic form is ≥ m·λ_min.
            lower_bound = problem.trace() + problem.offset + m * float(values[0])
            lower_bound -= 1e-9 * max(1.0, problem.energy_scale)  # eigh's rounding
        if self.polish:
            # the result's energy is evaluated twice after this (solve and the harness)
            polish_reserve = _Reserve(deadline, lambda: 2 * passes.slowest)
            spins, flips = greedy_descent(problem, spins, polish_reserve)
            cut = cut or polish_reserve.expired()
            after = problem.energy(spins)
            info.update(energy_after_polish=after, polish_flips=flips)
            if after < trace[-1][1]:
                trace.append((deadline.elapsed(), after))
        status = "timeout" if cut or deadline.expired() else "ok"
        return SolverOutput(spins, status, False, lower_bound, trace, info)
