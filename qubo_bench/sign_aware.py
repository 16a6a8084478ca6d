"""A sign-aware energy: the Dirichlet energy plus a linear ray-visibility field, still a QUBO.

The Dirichlet energy has E(s) = E(−s) and cannot tell inside from outside (MATH.md §1, §9). This
module adds a linear term that can, from the visibility votes of the patches
(:func:`qubo_bench.orienters.ray_visibility.visibility_votes`)::

    E_λ(s) = sᵀQs + hᵀs,   h_i = −λ · v_i · r_i,   r_i = Σ_{j≠i} |Q_ij|

- v_i ∈ [−1, 1] is (front escapes − back escapes) / rays for patch i as oriented: positive when
  its front sees out. Patches hidden from both sides (inside a body, between walls) have v_i ≈ 0
  and are left to the Dirichlet energy.
- r_i, patch i's coupling mass, makes λ scale-free: flipping patch i alone changes sᵀQs by at
  most 4·r_i and hᵀs by 2·λ·|v_i|·r_i, so for λ ≥ 2 a unanimous vote (|v_i| = 1) outweighs any
  Dirichlet pull on a lone patch. Votes are rarely unanimous (a partly buried patch sees out from
  part of its area only), so the default λ = 4 lets a vote of |v_i| ≥ ½ win. It was chosen from a
  sweep λ ∈ {0.5, 1, 2, 4, 8} over the generated families (docs/orient.md): λ ≤ 2 still leaves
  attachments misoriented, λ ≥ 4 restores every one, and no family got worse.
  The diagonal is left out: it is a constant, s_i² = 1.
- A closed patch has a zero row (MATH.md §3). Its r_i is replaced by the mean of the non-zero
  ones (1 when every row is zero), so its sign is set by visibility alone; nothing else depends
  on it, so any positive weight gives the same minimizer.

Only inside-out evidence is penalized: rays that escape from a patch's back. Overlapping parts
(w = 2 where a hand-made model's pieces interpenetrate) see no outside from their buried parts and
are not pushed either way, which is the caution of MATH.md §9 about priors of the form w ∈ [0, 1].
"""

from __future__ import annotations

import numpy as np

from solvers.problem import IsingProblem

__all__ = ["DEFAULT_LAMBDA", "coupling_mass", "visibility_field", "sign_aware_problem"]

DEFAULT_LAMBDA = 4.0


def coupling_mass(Q) -> np.ndarray:
    """Per-patch coupling mass r_i = Σ_{j≠i} |Q_ij|.

    Parameters
    ----------
    Q : (n, n) float

    Returns
    -------
    r : (n,) float64
    """
    Q = np.abs(np.asarray(Q, dtype=np.float64))
    return Q.sum(axis=1) - np.diag(Q)


def visibility_field(Q, votes, lam: float = DEFAULT_LAMBDA) -> np.ndarray:
    """The linear field h_i = −λ · v_i · r̃_i of the sign-aware energy (see the module docstring).

    Parameters
    ----------
    Q : (n, n) float
        The Dirichlet coupling matrix.
    votes : (n,) float in [−1, 1]
        Visibility votes of the patches as oriented.
    lam : float
        λ ≥ 0, the weight of visibility relative to each patch's coupling mass.

    Returns
    -------
    h : (n,) float64
    """
    votes = np.asarray(votes, dtype=np.float64)
    if not lam >= 0.0:
        raise ValueError(f"lambda must be non-negative, got {lam}")
    r = coupling_mass(Q)
    if votes.shape != r.shape:
        raise ValueError(f"votes have shape {votes.shape}, Q has {len(r)} patches")
    positive = r > 0.0
    fallback = float(r[positive].mean()) if positive.any() else 1.0
    return -float(lam) * votes * np.where(positive, r, fallback)


def sign_aware_problem(problem: IsingProblem, votes, lam: float = DEFAULT_LAMBDA) -> IsingProblem:
    """``problem`` (the Dirichlet energy) with the visibility field added to its linear term."""
    h = problem.h + visibility_field(problem.Q, votes, lam)
    meta = dict(problem.meta, energy="dirichlet+rays", lam=float(lam))
    return IsingProblem(problem.Q, h, problem.offset, problem.name, meta)
