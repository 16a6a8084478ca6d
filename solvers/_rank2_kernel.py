"""Private numba kernels of the rank-2 heuristic (Burer, Monteiro, Zhang 2002): arrays only.

:mod:`solvers.rank2` builds the homogenised matrix M (m, m), symmetric with a zero diagonal, so
that the energy is a constant plus tᵀMt over t ∈ {±1}ᵐ, and calls these kernels once per
restart.

- The rank-2 relaxation puts each spin on the unit circle, t_i → (cos θ_i, sin θ_i), and
  minimises f(θ) = Σ_ij M_ij cos(θ_i − θ_j) = aᵀMa + bᵀMb (a = cos θ, b = sin θ).
  :func:`coordinate_sweeps` sets one angle at a time to its exact minimiser (the paper uses a
  gradient method; on bqp250 the exact one-angle updates reach a usable minimiser in a few
  sweeps, several times faster).
- :func:`best_cut` is the paper's Procedure-CUT: every line through the origin splits the
  circle into two half-circles, t_i = +1 on one and −1 on the other. As the line turns by π,
  each spin changes side once, so sorting the angles mod π and flipping one spin at a time
  with an incrementally updated field visits every such cut in O(m²).
- :func:`one_flip_descent`: greedy single-flip local search. Flipping t_k changes tᵀMt by
  −4·t_k·(Mt)_k.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["relaxed_energy", "coordinate_sweeps", "best_cut", "one_flip_descent"]


@njit(cache=True)
def _products(M, theta, a, b, Ma, Mb):
    m = theta.shape[0]
    for i in range(m):
        a[i] = np.cos(theta[i])
        b[i] = np.sin(theta[i])
    for i in range(m):
        sa = 0.0
        sb = 0.0
        for j in range(m):
            w = M[i, j]
            sa += w * a[j]
            sb += w * b[j]
        Ma[i] = sa
        Mb[i] = sb
    f = 0.0
    for i in range(m):
        f += a[i] * Ma[i] + b[i] * Mb[i]
    return f


@njit(cache=True)
def relaxed_energy(M, theta):
    """f(θ) = Σ_ij M_ij cos(θ_i − θ_j) for θ (m,)."""
    m = theta.shape[0]
    a, b, Ma, Mb = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    return _products(M, theta, a, b, Ma, Mb)


@njit(cache=True)
def best_cut(M, theta):
    """Procedure-CUT: the best of the m half-circle cuts of the angles θ (module doc).

    Returns
    -------
    t : (m,) float64 of ±1
    value : float
        tᵀMt.
    """
    m = theta.shape[0]
    two_pi = 2.0 * np.pi
    phase = np.empty(m)
    t = np.empty(m)
    for i in range(m):
        phi = theta[i] % two_pi
        t[i] = 1.0 if phi < np.pi else -1.0  # the half-circle [0, π)
        phase[i] = phi % np.pi
    order = np.argsort(phase)
    field = M @ t
    value = 0.0
    for i in range(m):
        value += t[i] * field[i]
    best_value = value
    best_step = 0
    for step in range(m):
        k = order[step]
        value -= 4.0 * t[k] * field[k]
        t[k] = -t[k]
        for j in range(m):
            field[j] += 2.0 * M[k, j] * t[k]  # M is symmetric: row k is contiguous, column k is not
        if value < best_value:
            best_value = value
            best_step = step + 1
    # t has made a full half-turn: it is −(start); replay from the start to the best step.
    for i in range(m):
        t[i] = -t[i]
    for step in range(best_step):
        k = order[step]
        t[k] = -t[k]
    return t, best_value


@njit(cache=True)
def one_flip_descent(M, t):
    """Flip the spin of t (m,) ±1 that lowers tᵀMt most until none does, in place.

    Returns
    -------
    value : float
        tᵀMt at the local minimum.
    flips : int
    """
    m = t.shape[0]
    field = M @ t
    value = 0.0
    scale = 0.0
    for i in range(m):
        value += t[i] * field[i]
        scale = max(scale, abs(field[i]))
    tol = 1e-13 * (1.0 + scale)
    flips = 0
    while True:
        best = -tol
        k = -1
        for i in range(m):
            delta = -4.0 * t[i] * field[i]
            if delta < best:
                best = delta
                k = i
        if k < 0:
            break
        value += best
        t[k] = -t[k]
        for j in range(m):
            field[j] += 2.0 * M[k, j] * t[k]  # M is symmetric: row k is contiguous, column k is not
        flips += 1
    return value, flips


@njit(cache=True)
def coordinate_sweeps(M, theta, max_sweeps, rtol):
    """Exact minimisation of f(θ) over one angle at a time, in place (block coordinate descent).

    With the others fixed, f is 2·(cos θ_i·(Ma)_i + sin θ_i·(Mb)_i) + const (M has a zero
    diagonal), minimised by θ_i = atan2(−(Mb)_i, −(Ma)_i); Ma and Mb are updated in O(m) per angle.

    Returns
    -------
    f : float
    sweeps : int
    """
    m = theta.shape[0]
    a, b, Ma, Mb = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    f = _products(M, theta, a, b, Ma, Mb)
    sweeps = 0
    for sweep in range(max_sweeps):
        decrease = 0.0
        for i in range(m):
            if Ma[i] == 0.0 and Mb[i] == 0.0:
                continue
            new = np.arctan2(-Mb[i], -Ma[i])
            ca = np.cos(new)
            sb = np.sin(new)
            da = ca - a[i]
            db = sb - b[i]
            decrease += 2.0 * (-(da * Ma[i] + db * Mb[i]))
            theta[i] = new
            a[i] = ca
            b[i] = sb
            for j in range(m):
                w = M[i, j]  # M is symmetric: row i is contiguous
                Ma[j] += w * da
                Mb[j] += w * db
        f -= decrease
        sweeps = sweep + 1
        if decrease <= rtol * abs(f) + 1e-15:
            break
    return f, sweeps
