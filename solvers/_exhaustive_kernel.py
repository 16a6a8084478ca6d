"""Private numba kernels of the exhaustive solver: Gray-code enumeration over blocks of prefixes.

Arrays only, no validation: :mod:`solvers.exhaustive` converts and checks, then calls
:func:`enumerate_prefixes` once per chunk of prefixes.

Energy form used here (MATH.md §1 rewritten with J = 2·offdiag(Q)):
E(s) = const + Σ_{i<j} J_ij s_i s_j + Σ_i h_i s_i. The local field of spin k is
f_k = h_k + Σ_{j≠k} J_kj s_j, flipping k changes E by 2·s_k'·f_k (s_k' the new value), and every
other field by f_j += 2·J_jk·s_k'.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["enumerate_prefixes", "set_prefix"]


@njit(cache=True)
def set_prefix(s, r, p, q):
    """Write prefix number ``q`` into spins r..r+p−1 of ``s`` (bit k set ⇔ s[r+k] = +1)."""
    for k in range(p):
        s[r + k] = 1.0 if (q >> k) & 1 else -1.0


@njit(cache=True)
def _gray_block(J, J2, h, const, s, r, tol):
    """Enumerate the 2^r settings of spins 0..r−1 in Gray-code order, the others held fixed.

    ``s`` (n,) float64 enters with spins 0..r−1 at −1; it is modified in place. Returns the
    lowest energy, the Gray step t at which it was first seen and how many steps came within
    ``tol`` of it.
    """
    n = s.shape[0]
    fields = np.empty(r)
    for k in range(r):
        acc = h[k]
        for j in range(n):
            acc += J[k, j] * s[j]
        fields[k] = acc
    energy = const
    for i in range(n):
        acc = 0.0
        for j in range(i + 1, n):
            acc += J[i, j] * s[j]
        energy += s[i] * (acc + h[i])
    best = energy
    best_t = 0
    count = 1
    for t in range(1, 1 << r):
        k = 0
        while not (t >> k) & 1:
            k += 1
        sk = -s[k]
        s[k] = sk
        energy += 2.0 * sk * fields[k]
        row = J2[k]
        for j in range(r):
            fields[j] += row[j] * sk
        if energy < best - tol:
            best = energy
            best_t = t
            count = 1
        elif energy <= best + tol:
            count += 1
            if energy < best:
                best = energy
                best_t = t
    return best, best_t, count


@njit(parallel=True, cache=True)
def enumerate_prefixes(J, J2, h, const, base, r, p, q_start, q_stop, tol, best_energy, best_step, counts):
    """Run one Gray-code block per prefix q in [q_start, q_stop), in parallel.

    Parameters
    ----------
    J, J2 : (n, n) float64
        Couplings (zero diagonal) and 2·J.
    h : (n,) float64
    const : float
    base : (n,) float64
        Spins with the fixed spin (if any) set; spins 0..r+p−1 are overwritten.
    r, p : int
        Gray-enumerated suffix length and prefix length.
    best_energy, best_step, counts : (q_stop − q_start,) float64, int64, int64
        Per-block outputs (one slot per block, so threads never share a slot).
    """
    for idx in prange(q_stop - q_start):
        s = base.copy()
        for k in range(r):
            s[k] = -1.0
        set_prefix(s, r, p, q_start + idx)
        e, t, c = _gray_block(J, J2, h, const, s, r, tol)
        best_energy[idx] = e
        best_step[idx] = t
        counts[idx] = c
