"""The Ising problem every solver takes: E(s) = sᵀQs + hᵀs + offset, s ∈ {−1, +1}ⁿ.

Q is kept as the full symmetric matrix, diagonal included (the diagonal adds the constant
trace(Q), since s_i² = 1). This is the single place where energies are evaluated; the harness
uses it to recompute every solver's energy from the problem.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

__all__ = ["IsingProblem", "ising_energy", "ising_energies"]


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
    Q = np.asarray(Q, dtype=np.float64)
    if S.shape[1] != Q.shape[0]:
        raise ValueError(f"spin vectors have length {S.shape[1]}, problem has n = {Q.shape[0]}")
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


@dataclass(frozen=True, eq=False)  # arrays: identity is content_hash(), not ==
class IsingProblem:
    """An Ising minimization problem E(s) = sᵀQs + hᵀs + offset.

    Parameters
    ----------
    Q : (n, n) float64
        Symmetric, finite coupling matrix (validated).
    h : (n,) float64, optional
        Linear fields; zeros when omitted.
    offset : float
        Constant term.
    name : str
        A label for reports; it plays no part in the problem's identity.
    meta : dict
        Free-form provenance (family, seed, source file, ...).
    """

    Q: np.ndarray
    h: np.ndarray | None = None
    offset: float = 0.0
    name: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        Q = np.array(self.Q, dtype=np.float64, copy=True)
        if Q.ndim != 2 or Q.shape[0] != Q.shape[1]:
            raise ValueError(f"Q must be a square (n, n) matrix, got shape {Q.shape}")
        if not np.all(np.isfinite(Q)):
            raise ValueError("Q has NaN or infinite entries")
        scale = max(1.0, float(np.max(np.abs(Q)))) if Q.size else 1.0
        if not np.allclose(Q, Q.T, rtol=0.0, atol=1e-12 * scale):
            i, j = np.unravel_index(np.argmax(np.abs(Q - Q.T)), Q.shape)
            raise ValueError(f"Q is not symmetric: Q[{i},{j}] = {float(Q[i, j])!r} but Q[{j},{i}] = {float(Q[j, i])!r}")
        Q = 0.5 * (Q + Q.T)
        n = Q.shape[0]
        h = np.zeros(n) if self.h is None else np.array(self.h, dtype=np.float64, copy=True).reshape(-1)
        if h.shape != (n,):
            raise ValueError(f"h must have shape ({n},), got {h.shape}")
        if not np.all(np.isfinite(h)):
            raise ValueError("h has NaN or infinite entries")
        offset = float(self.offset)
        if not np.isfinite(offset):
            raise ValueError("offset is not finite")
        Q.setflags(write=False)
        h.setflags(write=False)
        object.__setattr__(self, "Q", Q)
        object.__setattr__(self, "h", h)
        object.__setattr__(self, "offset", offset)

    @property
    def n(self) -> int:
        return int(self.Q.shape[0])

    @functools.cached_property
    def energy_scale(self) -> float:
        """Σ|Q_ij| + Σ|h_i| + |offset|: bounds |E(s)|, the scale of float errors in energies."""
        return float(np.abs(self.Q).sum() + np.abs(self.h).sum() + abs(self.offset))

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
        return self.h + 2.0 * (self.Q @ s - np.diag(self.Q) * s)

    def flip_energy_changes(self, s) -> np.ndarray:
        """ΔE_k = E(s with s_k flipped) − E(s) for every k: (n,) float64."""
        s = np.asarray(s, dtype=np.float64)
        return -2.0 * s * self.local_fields(s)

    def couplings(self):
        """Split into the dimod Ising form: (J (n, n) strictly upper, h (n,), offset).

        E(s) = Σ_{i<j} J_ij s_i s_j + Σ h_i s_i + offset', with J_ij = 2 Q_ij and
        offset' = offset + trace(Q).
        """
        J = 2.0 * np.triu(self.Q, k=1)
        return J, self.h.copy(), self.offset + float(np.trace(self.Q))

    def content_hash(self) -> str:
        """SHA-256 of the problem's numbers (Q, h, offset): its identity in result stores."""
        import hashlib

        digest = hashlib.sha256()
        digest.update(np.int64(self.n).tobytes())
        digest.update(np.ascontiguousarray(self.Q).tobytes())
        digest.update(np.ascontiguousarray(self.h).tobytes())
        digest.update(np.float64(self.offset).tobytes())
        return digest.hexdigest()
