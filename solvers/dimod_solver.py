"""Any ``dimod.Sampler`` as a solver: :class:`DimodSolver`, given an instance or ``"module:Class"``."""

from __future__ import annotations

import importlib

from solvers.params import ParameterError, check_int
from solvers.dimod_sampling import SamplerSolver

__all__ = ["DimodSolver"]


def _load_sampler(spec):
    if isinstance(spec, str):
        module_name, _, attr = spec.partition(":")
        if not attr:
            raise ParameterError(f"dimod: sampler must be 'module:Class', got {spec!r}")
        try:
            spec = getattr(importlib.import_module(module_name), attr)
        except (ImportError, AttributeError) as exc:
            raise ParameterError(f"dimod: cannot load sampler {spec!r}: {exc}") from None
    if isinstance(spec, type):
        spec = spec()
    if not hasattr(spec, "sample") or not hasattr(spec, "parameters"):
        raise ParameterError(f"dimod: {spec!r} is not a dimod.Sampler")
    return spec


class DimodSolver(SamplerSolver):
    """Any ``dimod.Sampler`` as a solver.

    Parameters
    ----------
    sampler : dimod.Sampler, sampler class, or str
        An instance, a class, or ``"module:Class"`` (e.g. ``"dwave.samplers:TabuSampler"``).
    sampler_params : dict, optional
        Extra keywords for every ``sample`` call; each must be one of the sampler's declared
        ``parameters``. ``num_reads`` and ``seed`` are set by the solver.
    num_reads : int, optional
        Total reads, when the sampler takes ``num_reads``; default 10.
    """

    name = "dimod"

    def __init__(self, *, sampler="dwave.samplers:SteepestDescentSolver", sampler_params: dict | None = None,
                 num_reads: int | None = 10):
        self.sampler = sampler
        self.sampler_params = sampler_params
        self.num_reads = check_int(self.name, "num_reads", num_reads, minimum=1, allow_none=True)
        instance = _load_sampler(sampler)
        params = dict(sampler_params or {})
        unknown = [k for k in params if k not in instance.parameters]
        if unknown:
            raise ParameterError(
                f"dimod: sampler {type(instance).__name__} has no parameter {unknown[0]!r}; "
                f"its parameters are: {', '.join(instance.parameters)}"
            )
        reserved = [k for k in params if k in ("num_reads", "seed")]
        if reserved:
            raise ParameterError(f"dimod: set {reserved[0]!r} through the solver, not sampler_params")
        self._instance = instance
        self.seed_parameter = "seed" if "seed" in instance.parameters else None

    @property
    def label(self) -> str:
        return f"dimod[{type(self._instance).__name__}]"

    def _sampler(self):
        return self._instance

    def _sample_kwargs(self, problem, deadline) -> dict:
        return dict(self.sampler_params or {})

    def _num_reads(self) -> int | None:
        return self.num_reads if "num_reads" in self._instance.parameters else None
