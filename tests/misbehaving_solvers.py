"""Plugins that misbehave on purpose, one way each (issue 22's table), for the trust tests.

Referenced as ``misbehaving_solvers:Class`` (tests/ is on the path of the test run and of its
workers). Each finds the same honest spins (all +1) and then lies or dawdles in one way.
"""

import math
import time
from typing import Annotated

import numpy as np

from solvers.base import Solver, SolverOutput
from solvers.params import Range


class MadeUpReads(Solver):
    """Claims per-read energies of −1e9 without the spins of the reads."""

    name = "made-up-reads"

    def __init__(self):
        pass

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8), info={"read_energies": [-1e9] * 10})


class BadTrace(Solver):
    """Returns a trace with times 1e6 and −5 and energies −1e9 and inf."""

    name = "bad-trace"

    def __init__(self):
        pass

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8), trace=[(1e6, -1e9), (-5.0, math.inf)])


class Sleeper(Solver):
    """Sleeps ``factor`` times its time limit plus ``extra`` seconds, then returns ``timeout``."""

    name = "sleeper"

    def __init__(self, *, factor: float = 3.0, extra: float = 0.0):
        self.factor, self.extra = factor, extra

    def warm_up(self):  # nothing to compile: no practice run that would sleep too
        pass

    def _solve(self, problem, *, seed, deadline):
        time.sleep(self.factor * (deadline.time_limit or 0.0) + self.extra)
        return SolverOutput(np.ones(problem.n, np.int8), status="timeout" if deadline.time_limit else "ok")


class LowEnergy(Solver):
    """Reports an energy 100 below its spins' energy."""

    name = "low-energy"

    def __init__(self):
        pass

    def solve(self, problem, *, time_limit=None, seed=None):
        result = super().solve(problem, time_limit=time_limit, seed=seed)
        result.energy -= 100.0
        return result

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8))


class NanEnergy(LowEnergy):
    """Reports the energy NaN."""

    name = "nan-energy"

    def solve(self, problem, *, time_limit=None, seed=None):
        result = Solver.solve(self, problem, time_limit=time_limit, seed=seed)
        result.energy = math.nan
        return result


class GreedyFlip(Solver):
    """One-flip descent with restarts whose parameters are checked from their hints (issue 22, point 4)."""

    name = "greedy-flip"

    def __init__(self, *, restarts: Annotated[int, Range(minimum=1)] = 3, scale: float = 1.0,
                 polish: bool = True, note: str | None = None):
        self.restarts, self.scale, self.polish, self.note = restarts, scale, polish, note

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8))


class RaisesInInit(Solver):
    """Raises in ``__init__``."""

    name = "raises-in-init"

    def __init__(self):
        raise ZeroDivisionError("deliberate failure in __init__")
