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
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from solvers._params import check_bool, check_int
from solvers.base import Deadline, Solver, SolverOutput
from solvers.problem import IsingProblem

__all__ = ["SpectralSolver", "greedy_descent"]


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
    offdiag = 2.0 * (problem.Q - np.diag(np.diag(problem.Q)))  # (n, n): field change per unit spin
    scale = float(np.abs(fields).max()) if s.size else 0.0
    tol = 1e-12 * max(1.0, scale)
    flips = 0
    while s.size:
        gains = -2.0 * s * fields  # (n,) ΔE per flip
        k = int(np.argmin(gains))
        if gains[k] >= -tol:
            break
        s[k] = -s[k]
        fields += 2.0 * offdiag[:, k] * s[k]  # Σ_j 2Q_jk changes by 2·s_k' per flipped unit
        flips += 1
        if deadline is not None and flips % 64 == 0 and deadline.expired():
            break
    return s.astype(np.int8), flips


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
    """

    name = "spectral"

    def __init__(self, *, num_vectors: int = 1, num_samples: int = 100, polish: bool = False):
        self.num_vectors = check_int(self.name, "num_vectors", num_vectors, minimum=1)
        self.num_samples = check_int(self.name, "num_samples", num_samples, minimum=0)
        self.polish = check_bool(self.name, "polish", polish)

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        n = problem.n
        C = problem.Q - np.diag(np.diag(problem.Q))  # (n, n)
        linear = problem.has_linear
        if linear:
            M = np.zeros((n + 1, n + 1))
            M[0, 1:] = M[1:, 0] = 0.5 * problem.h
            M[1:, 1:] = C
        else:
            M = C
        k = min(self.num_vectors, M.shape[0])
        values, vectors = scipy.linalg.eigh(M, subset_by_index=[0, k - 1])  # (k,), (m, k)
        if linear:
            vectors = vectors * np.where(vectors[0] < 0.0, -1.0, 1.0)  # orient so s₀ = +1
            vectors = vectors[1:]
        candidates = [_signs(vectors[:, 0])]
        if k > 1 and self.num_samples:
            rng = np.random.default_rng(seed)
            directions = rng.standard_normal((k, self.num_samples))  # (k, m)
            candidates.extend(_signs(vectors @ directions).T)
        S = np.array(candidates)  # (m, n)
        energies = problem.energies(S)
        best = int(np.argmin(energies))
        spins = S[best]
        trace = [(deadline.elapsed(), float(energies[best]))]
        info = {"eigenvalues": values.tolist(), "roundings": len(S), "energy_before_polish": float(energies[best])}
        # [1, s] (or s) has squared norm m = n + 1 (or n), so the quadratic form is ≥ m·λ_min.
        lower_bound = float(np.trace(problem.Q)) + problem.offset + M.shape[0] * float(values[0])
        lower_bound -= 1e-9 * max(1.0, problem.energy_scale)  # eigh's rounding
        if self.polish:
            spins, flips = greedy_descent(problem, spins, deadline)
            after = problem.energy(spins)
            info.update(energy_after_polish=after, polish_flips=flips)
            if after < trace[-1][1]:
                trace.append((deadline.elapsed(), after))
        status = "timeout" if deadline.expired() else "ok"
        return SolverOutput(spins, status, False, lower_bound, trace, info)
