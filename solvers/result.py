"""What a solver run returns: spins, energy, timing, status, proof, trace and solver-specific info."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from solvers.json_values import json_safe

__all__ = ["Result", "STATUSES", "SOLVER_STATUSES"]

#: ``ok``: finished normally (on a time budget: searched until the limit, as planned);
#: ``timeout``: a work budget stopped by the time limit (best spins so far);
#: ``failed``: the solver returned, but the harness's checks proved one of its claims false (an
#: energy that is NaN or not its spins', bad spins, a bound above its energy: the message in
#: ``info['error']``; its spins, when valid, are kept but never scored); ``error``: the solver
#: raised (message in ``info['error']``); ``skipped``: the solver declined the problem (reason in
#: ``info['reason']``). The last two carry no spins.
STATUSES = ("ok", "timeout", "failed", "error", "skipped")
#: The statuses a solver itself may return with its spins; the others are the harness's verdicts.
SOLVER_STATUSES = ("ok", "timeout")


@dataclass
class Result:
    """One solver run on one problem.

    Parameters
    ----------
    spins : (n,) int8
        The best assignment found, values ±1 (empty for ``error`` and ``skipped``).
    energy : float
        Its energy E(spins) (NaN without spins). Filled by :meth:`solvers.Solver.solve` and
        recomputed by :func:`solvers.harness.checked_solve` from the problem.
    wall_time : float
        Seconds.
    status : {"ok", "timeout", "failed", "error", "skipped"}
    proven_optimal : bool
        The solver proved ``energy`` is the minimum.
    lower_bound : float or None
        A proven lower bound on the minimum energy, where the solver has one.
    trace : list of (float, float)
        (seconds since the start, energy) at each improvement.
    info : dict
        Solver-specific details (seed used, per-read energies, degeneracy, gap, …).
    solver : str
        Name of the solver that produced it.
    read_spins : (m, n) int8, optional
        The spins of each read, for solvers that make several (samplers). Only with them does the
        harness count per-read results: it recomputes their energies into ``info['read_energies']``
        and does not keep the array itself. Not part of :meth:`to_dict`.
    """

    spins: np.ndarray
    energy: float
    wall_time: float
    status: str = "ok"
    proven_optimal: bool = False
    lower_bound: float | None = None
    trace: list = field(default_factory=list)
    info: dict = field(default_factory=dict)
    solver: str = ""
    read_spins: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        spins = np.asarray(self.spins)
        if spins.ndim != 1:
            raise ValueError(f"spins must be 1-D (n,), got shape {spins.shape}")
        if spins.size and not np.all((spins == 1) | (spins == -1)):
            raise ValueError("spins must all be -1 or +1")
        self.spins = spins.astype(np.int8, copy=False)
        self.energy = float(self.energy)
        self.wall_time = float(self.wall_time)
        self.proven_optimal = bool(self.proven_optimal)
        if self.lower_bound is not None:
            self.lower_bound = float(self.lower_bound)
        self.trace = [(float(t), float(e)) for t, e in self.trace]

    @property
    def bound_gap(self) -> float | None:
        """energy − lower_bound (absolute), or None without a bound."""
        if self.lower_bound is None:
            return None
        return self.energy - self.lower_bound

    def to_dict(self, *, spins: bool = True, strict: bool = True) -> dict:
        """A JSON-serialisable dict (spins as a list of ±1 unless ``spins=False``).

        With ``strict=False`` the values are left as they are, not cleaned by
        :func:`~solvers.json_values.json_safe`: NaN and ±inf stay floats and ``info`` is a plain
        copy, for a writer with its own encoding (the campaign store's REAL columns hold ±inf).
        """
        out = {
            "solver": self.solver,
            "status": self.status,
            "energy": self.energy,
            "proven_optimal": self.proven_optimal,
            "lower_bound": self.lower_bound,
            "bound_gap": self.bound_gap,
            "wall_time": self.wall_time,
            "n": int(self.spins.size),
            "trace": [list(p) for p in self.trace],
            "info": self.info if strict else dict(self.info or {}),
        }
        if spins:
            out["spins"] = self.spins.tolist()
        return json_safe(out) if strict else out
