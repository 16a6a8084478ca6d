"""Private numba kernels of simulated annealing and steepest descent on a dense Q: arrays only, no set-up.

neal's compiled annealer takes the couplings as three vectors and copies them into C++ vectors
element by element at every call (15 s at n = 10⁴ dense, 5·10⁷ couplings, before the first
sweep); dwave-samplers' steepest descent does the same, after dimod's BQM. These kernels read
the dense Q itself: their only set-up per read is the local fields (one n² pass).

Ising energy E(s) = sᵀQs + hᵀs (Q symmetric): the local field of spin i is
f_i = h_i + 2 Σ_{j≠i} Q_ij s_j, flipping s_i changes E by ΔE_i = −2 s_i f_i, and after the flip
every f_j (j ≠ i) changes by 4 Q_ji s_i (the new s_i). A sweep visits the spins in order
0..n−1 and accepts each flip with the Metropolis rule (ΔE ≤ 0, or u < exp(−β ΔE)), one β per
sweep, as neal does (:func:`anneal_dense`); :func:`descend_dense` flips the best spin until
none lowers E, as dwave-samplers' ``SteepestDescentSolver``. The uniforms u come from a splitmix64 stream of the read's seed
(:func:`splitmix64`), so a numpy reference can replay them.
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

__all__ = ["anneal_dense", "descend_dense", "splitmix64", "uniform_of"]

_GOLDEN = 0x9E3779B97F4A7C15
_MIX1 = 0xBF58476D1CE4E5B9
_MIX2 = 0x94D049BB133111EB


@njit(cache=True)
def splitmix64(state):
    """(next state, 64-bit output) of the splitmix64 generator (Steele, Lea, Flood 2014)."""
    state = uint64(state + uint64(_GOLDEN))
    z = state
    z = uint64((z ^ (z >> uint64(30))) * uint64(_MIX1))
    z = uint64((z ^ (z >> uint64(27))) * uint64(_MIX2))
    return state, uint64(z ^ (z >> uint64(31)))


@njit(cache=True)
def uniform_of(bits):
    """A double in [0, 1) from the top 53 bits of a 64-bit output."""
    return float(bits >> uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _local_fields(Q, h, spins):
    """(n,) f_i = h_i + 2 Σ_{j≠i} Q_ij s_j: flipping s_i changes E by −2 s_i f_i."""
    n = spins.shape[0]
    field = np.empty(n)
    for i in range(n):
        total = 0.0
        for j in range(n):
            if j != i:
                total += Q[i, j] * spins[j]
        field[i] = h[i] + 2.0 * total
    return field


@njit(cache=True)
def _flip(Q, field, spins, i):
    """Flip s_i and update every other local field by 4 Q_ij s_i (the new s_i)."""
    spins[i] = -spins[i]
    step = 4.0 * spins[i]
    for j in range(spins.shape[0]):
        if j != i:
            field[j] += step * Q[i, j]


@njit(cache=True)
def anneal_dense(Q, h, spins, betas, seed):
    """One read of simulated annealing from ``spins`` (changed in place).

    Parameters
    ----------
    Q : (n, n) float64, C-contiguous, symmetric
    h : (n,) float64
    spins : (n,) int8 of ±1
        The start; the end state on return.
    betas : (sweeps,) float64
        Inverse temperature of each sweep.
    seed : uint64
        Seed of the read's splitmix64 stream.

    Returns
    -------
    accepted : int
        Flips accepted over the read.
    """
    n = spins.shape[0]
    field = _local_fields(Q, h, spins)  # (n,)
    state = uint64(seed)
    accepted = 0
    for sweep in range(betas.shape[0]):
        beta = betas[sweep]
        for i in range(n):
            delta = -2.0 * spins[i] * field[i]
            state, bits = splitmix64(state)
            if delta > 0.0 and uniform_of(bits) >= np.exp(-beta * delta):
                continue
            _flip(Q, field, spins, i)
            accepted += 1
    return accepted


@njit(cache=True)
def descend_dense(Q, h, spins):
    """Steepest descent from ``spins`` (changed in place): flip the spin whose flip lowers the
    energy most (the lowest index among equals) until no flip lowers it.

    Parameters
    ----------
    Q : (n, n) float64, symmetric
    h : (n,) float64
    spins : (n,) int8 of ±1

    Returns
    -------
    flips : int
    """
    n = spins.shape[0]
    field = _local_fields(Q, h, spins)  # (n,)
    flips = 0
    while True:
        best, best_delta = -1, 0.0
        for i in range(n):
            delta = -2.0 * spins[i] * field[i]
            if delta < best_delta:
                best, best_delta = i, delta
        if best < 0:
            return flips
        _flip(Q, field, spins, best)
        flips += 1
