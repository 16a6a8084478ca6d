"""OpenJij's simulated quantum annealing and simulated annealing (optional: ``qubo-bench[openjij]``).

Simulated quantum annealing (path-integral Monte Carlo on ``trotter`` coupled replicas, the
transverse field ramped down) is what the quantum-inspired side of the field compares against.
OpenJij's SA is a separate C++ implementation from neal's, with its own default schedule (β range
from the coefficients, geometric); it is offered too so the two can be compared.

SQA's ``beta`` and ``gamma`` are absolute, so the problem is first scaled to a largest coupling
or field of 1 (the spins are the same; energies are recomputed from the unscaled problem). Both
run through :class:`solvers.dimod_sampling.SamplerSolver`: reads in chunks so the time limit
is honoured, every read's energy recomputed from the problem (``info['read_energies']``).
"""

from __future__ import annotations

import numpy as np

from solvers.params import check_float, check_int
from solvers.base import Deadline, SolverOutput
from solvers.dimod_sampling import SamplerSolver, sample_in_chunks
from solvers.problem import IsingProblem

__all__ = ["OpenJijSQASolver", "OpenJijSASolver"]



class _OpenJijCost:
    """A-priori cost of OpenJij reads, so that no read starts that cannot end in the time limit.

    One OpenJij read cannot be interrupted, and at n = 400 dense with SQA's defaults it takes
    seconds (more on a loaded machine). The estimate is machine-independent (the decision whether
    a read starts depends on n, the parameters and the limit, not on the load): the model's
    conversion at 10⁶ pairs per second, and 10⁸ coupling updates per second per read (pairs ×
    sweeps × Trotter slices), several times slower than measured, so reads that fit do start.
    """

    def prior_cost(self, problem) -> tuple[float, float]:
        pairs = max(problem.nnz - problem.n, 0)
        return pairs / 1e6, pairs * self.num_sweeps * getattr(self, "trotter", 1) / 1e8

    def _sample(self, sampler, bqm, problem, *, seed, deadline):
        return sample_in_chunks(
            sampler, bqm, n=problem.n, num_reads=self._num_reads(), deadline=deadline, seed=seed,
            seed_parameter=self.seed_parameter, prior_cost=self.prior_cost(problem),
            **self._sample_kwargs(problem, deadline),
        )


class OpenJijSQASolver(_OpenJijCost, SamplerSolver):
    """Simulated quantum annealing (``openjij.SQASampler``).

    Parameters
    ----------
    num_reads : int
        Independent anneals.
    num_sweeps : int
        Monte Carlo sweeps per anneal.
    trotter : int
        Trotter slices (replicas).
    beta : float
        Inverse temperature of the replicas.
    gamma : float
        Initial transverse field.
    """

    name = "openjij-sqa"
    requires = ("openjij",)
    reaches_small_optima = True

    def __init__(self, *, num_reads: int = 10, num_sweeps: int = 1000, trotter: int = 8, beta: float = 20.0,
                 gamma: float = 1.0):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_sweeps = check_int(self.name, "num_sweeps", num_sweeps, minimum=1)
        self.trotter = check_int(self.name, "trotter", trotter, minimum=2)
        self.beta = check_float(self.name, "beta", beta, positive=True)
        self.gamma = check_float(self.name, "gamma", gamma, positive=True)

    def _sampler(self):
        import openjij

        return openjij.SQASampler()

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        J, h, _ = problem.couplings()  # J dense or CSR, strictly upper
        couplings = J.data if problem.is_sparse else J
        scale = max(float(np.abs(couplings).max(initial=0.0)), float(np.abs(h).max(initial=0.0)))
        if scale == 0.0:
            return super()._solve(problem, seed=seed, deadline=deadline)
        scaled = IsingProblem(problem.Q / scale, problem.h / scale, 0.0, problem.name)
        output = super()._solve(scaled, seed=seed, deadline=deadline)
        # Map the scaled energies of the reads and the trace back: E = scale·E_scaled + offset.
        output.info["read_energies"] = [scale * e + problem.offset for e in output.info["read_energies"]]
        output.trace = [(t, scale * e + problem.offset) for t, e in output.trace]
        output.info["coefficient_scale"] = scale
        return output

    def _sample_kwargs(self, problem: IsingProblem, deadline: Deadline) -> dict:
        return {"num_sweeps": self.num_sweeps, "trotter": self.trotter, "beta": self.beta, "gamma": self.gamma}


class OpenJijSASolver(_OpenJijCost, SamplerSolver):
    """Simulated annealing (``openjij.SASampler``; OpenJij's own schedule, not neal's).

    Parameters
    ----------
    num_reads : int
    num_sweeps : int
    """

    name = "openjij-sa"
    requires = ("openjij",)
    reaches_small_optima = True

    def __init__(self, *, num_reads: int = 100, num_sweeps: int = 1000):
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1)
        self.num_sweeps = check_int(self.name, "num_sweeps", num_sweeps, minimum=1)

    def _sampler(self):
        import openjij

        return openjij.SASampler()

    def _sample_kwargs(self, problem: IsingProblem, deadline: Deadline) -> dict:
        return {"num_sweeps": self.num_sweeps}
