"""Simulated annealing through dwave-neal's ``SimulatedAnnealingSampler``.

neal has no time limit of its own, so reads run in chunks (:func:`solvers.dimod_adapters.
sample_in_chunks`) and no new chunk starts when the time is up. The best read is returned;
every read's energy (recomputed from the problem) is in ``info['read_energies']`` for
success-probability and TTS statistics.
"""

from __future__ import annotations

import neal

from solvers._params import ParameterError, check_float, check_int
from solvers.dimod_adapters import SamplerSolver

__all__ = ["NealSolver"]


class NealSolver(SamplerSolver):
    """Simulated annealing (dwave-neal).

    Parameters
    ----------
    num_reads : int
        Independent anneals.
    num_sweeps : int
        Sweeps (n spin updates each) per anneal.
    beta_range : (float, float), optional
        Inverse temperatures (hot, cold), 0 < hot < cold; default neal's choice from the problem's
        coefficients.
    """

    name = "neal"
    requires = ("neal",)
    reaches_small_optima = True

    def __init__(self, *, num_reads: int = 100, num_sweeps: int = 1000, beta_range: tuple | None = None):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_sweeps = check_int(self.name, "num_sweeps", num_sweeps, minimum=1)
        if beta_range is not None:
            try:
                hot, cold = beta_range
            except (TypeError, ValueError):
                raise ParameterError(f"neal: parameter beta_range must be a pair (hot, cold), got {beta_range!r}") from None
            hot = check_float(self.name, "beta_range[0]", hot, positive=True)
            cold = check_float(self.name, "beta_range[1]", cold, positive=True)
            if hot > cold:
                raise ParameterError(f"neal: beta_range must be increasing (hot, cold), got {beta_range!r}")
            beta_range = (hot, cold)
        self.beta_range = beta_range

    def _sampler(self):
        return neal.SimulatedAnnealingSampler()

    def _sample_kwargs(self) -> dict:
        kwargs = {"num_sweeps": self.num_sweeps}
        if self.beta_range is not None:
            kwargs["beta_range"] = list(self.beta_range)
        return kwargs
