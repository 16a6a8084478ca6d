"""Private numba kernels of the exhaustive solver: Gray-code enumeration over blocks of prefixes.

Arrays only, no validation: :mod:`solvers.exhaustive` converts and checks, then calls
:func:`enumerate_prefixes` once per chunk of prefixes.

Energy form used here (MATH.md §1 rewritten with J = 2·offdiag(Q)):
E(s) = const + Σ_{i<j} J_ij s_i s_j + Σ_i h_i s_i. The local field of spin k is
f_k = h_k + Σ_{j≠k} J_kj s_j, flipping k changes E by 2·s_k'·f_k (s_k' the new value), and every
other field by f_j += 2·J_jk·s_k'.

Inside a block the r enumerated spins split into the ``low`` lowest ones and the rest. The rest
are enumerated in Gray-code order with incrementally updated fields; for each of their settings
all 2^low settings of the low spins are evaluated at once from a precomputed table:
E = E_rest + e_low[σ] + Σ_l g_l σ_l, with g the fields of the low spins from every other spin.
That inner loop is branch-free and vectorises, which makes a step several times cheaper than a
single Gray-code flip.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

__all__ = ["enumerate_prefixes", "set_prefix", "low_table", "LOW_BITS"]

#: Spins evaluated by table inside each Gray-code step (2^5 = 32 settings; fastest measured).
LOW_BITS = 5


@njit(cache=True)
def low_table(J, low):
    """Settings of the ``low`` lowest spins and their mutual energy.

    Returns
    -------
    sigma : (low, 2^low) float64
        sigma[l, q] = +1 if bit l of q is set, else −1.
    e_low : (2^low,) float64
        Σ_{l<m<low} J_lm σ_l σ_m for each setting q.
    """
    count = 1 << low
    sigma = np.empty((low, count))
    e_low = np.zeros(count)
    for q in range(count):
        for l in range(low):
            sigma[l, q] = 1.0 if (q >> l) & 1 else -1.0
        acc = 0.0
        for l in range(low):
            for m in range(l + 1, low):
                acc += J[l, m] * sigma[l, q] * sigma[m, q]
        e_low[q] = acc
    return sigma, e_low


@njit(cache=True)
def set_prefix(s, r, p, q):
    """Write prefix number ``q`` into spins r..r+p−1 of ``s`` (bit k set ⇔ s[r+k] = +1)."""
    for k in range(p):
        s[r + k] = 1.0 if (q >> k) & 1 else -1.0


@njit(cache=True)
def _block(J, J2, h, const, s, r, low, sigma, e_low, tol):
    """Minimum over the 2^r settings of spins 0..r−1, the other spins held as in ``s``.

    ``s`` (n,) float64 enters with spins low..r−1 at −1 and is modified in place. Returns the
    lowest energy, the setting reaching it first (bit k ⇔ s_k = +1) and how many settings came
    within ``tol`` of it.
    """
    n = s.shape[0]
    high = r - low
    count_low = 1 << low
    g = np.empty(low)  # fields of the low spins from spins low..n−1
    for l in range(low):
        acc = h[l]
        for j in range(low, n):
            acc += J[l, j] * s[j]
        g[l] = acc
    fields = np.empty(high)  # fields of the Gray-coded spins from spins low..n−1
    for k in range(high):
        acc = h[low + k]
        for j in range(low, n):
            acc += J[low + k, j] * s[j]
        fields[k] = acc
    energy = const  # energy of spins low..n−1 alone
    for i in range(low, n):
        acc = 0.0
        for j in range(i + 1, n):
            acc += J[i, j] * s[j]
        energy += s[i] * (acc + h[i])
    values = np.empty(count_low)
    best = np.inf
    best_state = 0
    count = 0
    for t in range(1 << high):
        if t > 0:
            k = 0
            while not (t >> k) & 1:
                k += 1
            spin = low + k
            sk = -s[spin]
            s[spin] = sk
            energy += 2.0 * sk * fields[k]
            row = J2[spin]
            for q in range(high):
                fields[q] += row[low + q] * sk
            for l in range(low):
                g[l] += row[l] * sk
        for q in range(count_low):
            values[q] = e_low[q] + energy
        for l in range(low):
            gl = g[l]
            signs = sigma[l]
            for q in range(count_low):
                values[q] += gl * signs[q]
        lowest = values[0]
        for q in range(1, count_low):
            lowest = min(lowest, values[q])
        if lowest > best + tol:
            continue
        q_best = 0
        while values[q_best] != lowest:
            q_best += 1
        if lowest < best - tol:
            count = 0
            best = lowest
            best_state = ((t ^ (t >> 1)) << low) | q_best
        elif lowest < best:
            best = lowest
            best_state = ((t ^ (t >> 1)) << low) | q_best
        for q in range(count_low):
            if values[q] <= best + tol:
                count += 1
    return best, best_state, count


@njit(parallel=True, cache=True)
def enumerate_prefixes(J, J2, h, const, base, r, p, low, sigma, e_low, q_start, q_stop, tol,
                       best_energy, best_state, counts):
    """Run one block per prefix q in [q_start, q_stop), in parallel.

    Parameters
    ----------
    J, J2 : (n, n) float64
        Couplings (zero diagonal) and 2·J.
    h : (n,) float64
    const : float
    base : (n,) float64
        Spins with the fixed spin (if any) set; spins 0..r+p−1 are overwritten.
    r, p, low : int
        Spins enumerated inside a block, prefix length, and table spins (low ≤ r).
    sigma, e_low : from :func:`low_table`
    best_energy, best_state, counts : (q_stop − q_start,) float64, int64, int64
        Per-block outputs (one slot per block, so threads never share a slot).
    """
    for idx in prange(q_stop - q_start):
        s = base.copy()
        for k in range(r):
            s[k] = -1.0
        set_prefix(s, r, p, q_start + idx)
        e, state, c = _block(J, J2, h, const, s, r, low, sigma, e_low, tol)
        best_energy[idx] = e
        best_state[idx] = state
        counts[idx] = c
