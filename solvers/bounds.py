"""Certified lower bounds on min E(s) from the SDP relaxation (a checkable eigenvalue certificate).

**The bound.** Write E(s) = trace(Q) + offset + tᵀMt with C = offdiag(Q) and, with fields, the
homogenised t = (s₀, s) of m = n + 1 spins and M = [[0, hᵀ/2], [h/2, C]] (t and −t have the same
energy, so s₀ = +1 loses nothing); without fields t = s, M = C, m = n. For any y ∈ ℝᵐ and any
t ∈ {±1}ᵐ, tᵀMt = Σᵢyᵢ + tᵀ(M − Diag y)t ≥ Σᵢyᵢ + m·λ_min(M − Diag y), because ‖t‖² = m. So

    min E ≥ trace(Q) + offset + Σᵢyᵢ + m·λ,   for any λ ≤ λ_min(M − Diag y).

**Choosing y.** Two candidates, the better one is certified:
- from a Burer–Monteiro factor V (m, r) of the SDP min ⟨M, X⟩, diag X = 1, X ⪰ 0, rank
  r ≈ √(2m), optimised by the mixing method (:mod:`solvers._bounds_kernel`): yᵢ = vᵢ·(MV)ᵢ, the
  Lagrange multipliers of the unit-norm rows;
- from given spins t (a solver's best): yᵢ = tᵢ(Mt)ᵢ. Then (M − Diag y)t = 0 and Σy = tᵀMt, so
  if M − Diag y ⪰ 0 the bound equals E(t): a proof of optimality (exact for a gauge-transformed
  ferromagnet, where M − Diag y = D·L·D with L a graph Laplacian).

**Certifying λ (rounding made rigorous).** For m ≤ ``dense_limit`` (5000): take an estimate λ̂ of
the smallest eigenvalue, set μ = λ̂ − slack and form H = fl(M − Diag y − μI). If floating-point
Cholesky of H runs to completion then H + ΔH = R̂ᵀR̂ ⪰ 0 with |ΔH| ≤ γ_{m+1}|R̂ᵀ||R̂| (Higham,
*Accuracy and Stability of Numerical Algorithms*, Thm 10.3, any order of the inner products), and
since ‖r̂ᵢ‖² ≤ Hᵢᵢ/(1 − γ_{m+1}), ‖ΔH‖₂ ≤ γ_{m+1}/(1 − γ_{m+1})·tr(H). The diagonal of H was rounded
once, by at most u·max|Hᵢᵢ|. Hence

    λ_min(M − Diag y) ≥ μ − γ_{m+1}/(1 − γ_{m+1})·tr(H) − u·max|Hᵢᵢ| − (tiny underflow term),

with u = 2⁻⁵³ and γ_k = ku/(1 − ku). This margin is in ``info['rounding_margin']``; the bound
loses m times it (about m²·u·|Σy|, 3·10⁻⁹ relative at m = 5000). Above ``dense_limit`` the
estimate comes from Lanczos (ARPACK) and the stated safety margin is 100·‖residual‖ +
10⁻⁹·‖H‖_∞; that certificate is *not* rigorous (Lanczos could miss a smallest eigenvalue whose
eigenvector is orthogonal to its Krylov space), and ``rigorous`` is False.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from threadpoolctl import threadpool_limits

from solvers._bounds_kernel import mixing_sweeps
from solvers.params import check_int, check_float
from solvers.base import check_problem
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["BoundResult", "BoundFailed", "lower_bound", "homogenized_matrix", "certified_min_eigenvalue", "DENSE_LIMIT"]

#: Largest m certified by dense Cholesky; above it Lanczos with a stated margin.
DENSE_LIMIT = 5000
#: Largest matrix whose smallest eigenpair comes from the dense eigensolver first: on one core it takes
#: 0.22 s at 1 500 rows and 0.64 s at 2 000, where ARPACK took 16 s at 1 500 on the SDP's clustered
#: bottom eigenvalues (measured on the project's 2-core VM, idle).
DENSE_EIGEN_ROWS = 2000
_U = 2.0**-53
_ETA = 2.0**-1074


@dataclass
class BoundResult:
    """A certified lower bound on min E(s).

    Parameters
    ----------
    lower_bound : float
    n : int
    wall_time : float
        Seconds.
    certificate : {"cholesky", "lanczos", "trivial"}
    rigorous : bool
        The bound is proven including floating-point rounding (dense Cholesky certificate).
    source : {"sdp", "spins", "trivial"}
        Where y came from.
    info : dict
        ``rank``, ``sweeps``, ``sdp_estimate``, ``min_eigenvalue``, ``rounding_margin``, ...
    """

    lower_bound: float
    n: int
    wall_time: float
    certificate: str
    rigorous: bool
    source: str
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"lower_bound": self.lower_bound, "n": self.n, "wall_time": self.wall_time,
                "certificate": self.certificate, "rigorous": self.rigorous, "source": self.source, **self.info}


def homogenized_matrix(problem: IsingProblem) -> np.ndarray:
    """M with E(s) = trace(Q) + offset + tᵀMt (module doc): (n, n) or (n + 1, n + 1) float64, zero diagonal.

    A sparse Q is densified (the bound needs dense linear algebra).
    """
    n = problem.n
    C = problem.Q.toarray() if problem.is_sparse else np.array(problem.Q, dtype=np.float64)
    np.fill_diagonal(C, 0.0)
    if not problem.has_linear:
        return C
    M = np.zeros((n + 1, n + 1))
    M[0, 1:] = M[1:, 0] = 0.5 * problem.h
    M[1:, 1:] = C
    return M


def _estimate_min_eigenvalue(A, seed, dense_limit: int = DENSE_LIMIT) -> tuple[float, np.ndarray]:
    """(λ̂, unit eigenvector) of the smallest eigenvalue of symmetric ``A`` (m, m).

    The dense eigensolver up to :data:`DENSE_EIGEN_ROWS` rows; Lanczos (ARPACK) above, and where it
    does not converge (a cluster of eigenvalues at the bottom, as the SDP multipliers make: seen at
    m = 3 000) the dense eigensolver up to ``dense_limit`` rows. Above, a Lanczos failure raises
    :class:`BoundFailed`.
    """
    m = A.shape[0]
    if m > DENSE_EIGEN_ROWS:
        v0 = np.random.default_rng(seed).standard_normal(m)
        try:
            values, vectors = scipy.sparse.linalg.eigsh(A, k=1, which="SA", v0=v0, tol=1e-12, maxiter=20 * m)
            return float(values[0]), vectors[:, 0]
        except scipy.sparse.linalg.ArpackNoConvergence as exc:
            if m > dense_limit:
                raise BoundFailed(f"bound: Lanczos did not converge on {m} rows ({exc})") from None
    with threadpool_limits(limits=1, user_api="blas"):  # multithreaded LAPACK spins on a busy machine
        values, vectors = scipy.linalg.eigh(A, subset_by_index=[0, 0])
    return float(values[0]), vectors[:, 0]


class BoundFailed(RuntimeError):
    """No bound could be certified (the eigenvalue estimate failed)."""


def _with_diagonal(M, diagonal) -> np.ndarray:
    H = np.array(M, dtype=np.float64, copy=True)
    H[np.diag_indices_from(H)] = diagonal
    return H


def certified_min_eigenvalue(M, y, *, dense_limit: int = DENSE_LIMIT, seed: int = 0) -> tuple[float, dict]:
    """A certified λ ≤ λ_min(M − Diag y) (module doc).

    Parameters
    ----------
    M : (m, m) float64
        Symmetric with a zero diagonal.
    y : (m,) float64
    dense_limit : int
        Largest m certified by Cholesky.
    seed : int
        Start vector of Lanczos.

    Returns
    -------
    lam : float
    info : dict
        ``certificate``, ``rigorous``, ``min_eigenvalue`` (the estimate), ``rounding_margin``.
    """
    m = M.shape[0]
    require_memory(3.0 * 8.0 * m * m, f"the eigenvalue certificate of {m} spins (dense float64)")
    A = _with_diagonal(M, -np.asarray(y, dtype=np.float64))
    estimate, vector = _estimate_min_eigenvalue(A, seed, dense_limit)
    norm_inf = float(np.abs(A).sum(axis=1).max())
    if m > dense_limit:
        residual = float(np.linalg.norm(A @ vector - estimate * vector))
        margin = 100.0 * residual + 1e-9 * norm_inf
        return estimate - margin, {"certificate": "lanczos", "rigorous": False, "min_eigenvalue": estimate,
                                   "rounding_margin": margin, "residual": residual}
    del A
    gamma = (m + 1) * _U / (1.0 - (m + 1) * _U)
    slack = 4.0 * gamma * max(norm_inf, 1e-300)
    for attempt in range(12):
        mu = estimate - slack
        diagonal = -np.asarray(y, dtype=np.float64) - mu
        if np.all(diagonal >= 0.0):
            H = _with_diagonal(M, diagonal)
            try:
                scipy.linalg.cholesky(H, lower=True, overwrite_a=True, check_finite=False)
            except np.linalg.LinAlgError:
                pass
            else:
                trace_up = math.fsum(diagonal) * (1.0 + 4.0 * _U) + m * _ETA
                margin = gamma / (1.0 - gamma) * trace_up + _U * float(np.max(np.abs(diagonal)))
                margin += 4.0 * (m + 1) * (2.0 * (m + 2) + float(np.max(diagonal))) * _ETA
                margin *= 1.0 + 8.0 * _U
                return mu - margin, {"certificate": "cholesky", "rigorous": True, "min_eigenvalue": estimate,
                                     "rounding_margin": margin + slack, "cholesky_attempts": attempt + 1}
        slack *= 10.0
    raise BoundFailed(f"bound: Cholesky failed at every shift below the eigenvalue estimate {estimate!r}")


#: Seconds one call of the sweep kernel may take before the time limit and the progress are looked at.
_SWEEP_CHUNK_SECONDS = 0.25


def _sdp_multipliers(M, *, rank, max_sweeps, tol, seed, start=None, deadline=None,
                     progress=None) -> tuple[np.ndarray, dict]:
    """Multipliers y (m,) from the mixing method, and ``rank``, ``sweeps``, ``sdp_estimate``.

    The sweeps run in chunks (one kernel call each, sized to take about
    :data:`_SWEEP_CHUNK_SECONDS`): between two chunks ``progress`` is told and the ``deadline``
    (a ``time.perf_counter()`` value) looked at. A chunk continues exactly where the previous one
    stopped, so the sweeps, and y, do not depend on the chunking: without a deadline the result
    is the same at any speed. A deadline stops the sweeps early (``info["stopped_by"] =
    "time_limit"``); y is then less good, and the bound still certified.
    """
    m = M.shape[0]
    rng = np.random.default_rng(seed)
    V = rng.standard_normal((m, rank))  # (m, r)
    if start is not None:
        V *= 1e-3
        V[:, 0] += start
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    sweeps, objective, chunk, stopped_by = 0, 0.0, 1, None
    while sweeps < max_sweeps:
        began = time.perf_counter()
        done, objective = mixing_sweeps(M, V, min(chunk, max_sweeps - sweeps), tol)
        sweeps += int(done)
        if done < chunk and sweeps < max_sweeps:  # the kernel's own stopping rule: converged
            break
        if progress is not None:
            progress(f"bound: SDP sweep {sweeps} of at most {max_sweeps} (m = {m}, rank {rank}), "
                     f"estimate {float(objective):.6g}")
        if deadline is not None and time.perf_counter() >= deadline and sweeps < max_sweeps:
            stopped_by = "time_limit"
            break
        if time.perf_counter() - began < _SWEEP_CHUNK_SECONDS / 2:
            chunk *= 2
    y = np.einsum("ik,ik->i", V, M @ V)  # (m,) Lagrange multipliers vᵢ·(MV)ᵢ
    info = {"rank": rank, "sweeps": sweeps, "sdp_estimate": float(objective)}
    if stopped_by is not None:
        info["stopped_by"] = stopped_by
    return y, info


def _homogeneous_spins(problem, spins) -> np.ndarray:
    s = np.asarray(spins, dtype=np.float64)
    if s.shape != (problem.n,) or not np.all((s == 1) | (s == -1)):
        raise ValueError(f"bound: spins must be ({problem.n},) of ±1, got shape {s.shape}")
    return np.concatenate(([1.0], s)) if problem.has_linear else s


def _sum_down(terms) -> float:
    """A float ≤ the exact sum of ``terms`` (correctly rounded sum, then one step down)."""
    return math.nextafter(math.fsum(terms), -math.inf)


def lower_bound(problem: IsingProblem, *, spins=None, rank: int | None = None, max_sweeps: int = 2000,
                tol: float = 1e-12, dense_limit: int = DENSE_LIMIT, seed: int = 0, time_limit: float | None = None,
                progress=None) -> BoundResult:
    """A certified lower bound on min over s ∈ {±1}ⁿ of E(s) = sᵀQs + hᵀs + offset.

    Parameters
    ----------
    problem : IsingProblem
    spins : (n,) array of ±1, optional
        A good solution; its local-field multipliers are tried too, and they prove it optimal
        when the relaxation is tight there (module doc). The SDP is then skipped.
    rank : int, optional
        Columns of the Burer–Monteiro factor; default ⌈√(2m)⌉.
    max_sweeps : int
        Mixing-method sweeps at most (0: use ``spins`` only; they are then required).
    tol : float
        Relative decrease per sweep below which the sweeps stop.
    dense_limit : int
        Largest homogenised size m certified by dense Cholesky (rigorous); Lanczos above.
    seed : int
        Start of the factor and of Lanczos.
    time_limit : float, optional
        Seconds (from the call) after which the SDP sweeps stop, the best multipliers so far then
        certified (``info["stopped_by"] = "time_limit"``): a time budget, so the bound depends on
        the machine and its load. The certificate's eigenvalue and Cholesky steps come after it
        (about m³/3 flops). None: the sweeps end on ``max_sweeps`` or ``tol`` alone (same result
        on any machine).
    progress : callable, optional
        ``progress(text)`` is told the sweep count and each stage as it starts.

    Returns
    -------
    BoundResult
    """
    start_time = time.perf_counter()
    check_problem(problem)
    max_sweeps = check_int("bound", "max_sweeps", max_sweeps, minimum=0)
    dense_limit = check_int("bound", "dense_limit", dense_limit, minimum=1)
    tol = check_float("bound", "tol", tol, minimum=0.0)
    rank = check_int("bound", "rank", rank, minimum=1, allow_none=True)
    time_limit = check_float("bound", "time_limit", time_limit, positive=True, allow_none=True)
    deadline = None if time_limit is None else start_time + time_limit
    say = progress if progress is not None else (lambda text: None)
    if max_sweeps == 0 and spins is None:
        raise ValueError("bound: max_sweeps = 0 needs spins to take the multipliers from")
    n = problem.n
    constant = [float(d) for d in problem.diagonal()] + [problem.offset]
    if n == 0:
        return BoundResult(problem.offset, 0, time.perf_counter() - start_time, "trivial", True, "trivial")
    m = n + 1 if problem.has_linear else n
    require_memory(2.0 * 8.0 * m * m, f"the SDP bound of {m} spins (dense float64)")
    M = homogenized_matrix(problem)
    candidates = []  # (estimated bound, source, y, info)
    t = None
    if spins is not None:
        t = _homogeneous_spins(problem, spins)
        say(f"bound: multipliers of the given spins (m = {m})")
        y = t * (M @ t)
        lam, vec = _estimate_min_eigenvalue(_with_diagonal(M, -y), seed)
        candidates.append((float(y.sum() + m * lam), "spins", y, {}))
        # The spins are (numerically) proven optimal already: the SDP cannot do better.
        tight = m * lam >= -1e-10 * max(1.0, float(np.abs(y).sum()))
    else:
        tight = False
    if max_sweeps > 0 and not tight:
        r = rank if rank is not None else math.ceil(math.sqrt(2.0 * m))
        r = min(r, m)
        say(f"bound: SDP sweeps (m = {m}, rank {r})")
        y, info = _sdp_multipliers(M, rank=r, max_sweeps=max_sweeps, tol=tol, seed=seed, start=t,
                                   deadline=deadline, progress=progress)
        say(f"bound: smallest eigenvalue of {m} rows")
        lam, vec = _estimate_min_eigenvalue(_with_diagonal(M, -y), seed)
        candidates.append((float(y.sum() + m * lam), "sdp", y, info))
    estimate, source, y, info = max(candidates, key=lambda c: c[0])
    say(f"bound: certificate ({'Cholesky' if m <= dense_limit else 'Lanczos'} of {m} rows)")
    lam, cert = certified_min_eigenvalue(M, y, dense_limit=dense_limit, seed=seed)
    terms = constant + [float(v) for v in y]
    product = m * lam
    # m·λ rounded: one more ulp down covers it.
    bound = _sum_down(terms + [math.nextafter(product, -math.inf)])
    bound = math.nextafter(bound, -math.inf)
    info = {**info, **cert, "m": m, "estimate": float(estimate + math.fsum(constant))}
    info.pop("certificate")
    info.pop("rigorous")
    return BoundResult(bound, n, time.perf_counter() - start_time, cert["certificate"], cert["rigorous"], source, info)
