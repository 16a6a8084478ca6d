"""What a campaign is, once read: its instances, its solvers and orienters, and its settings.

These are plain data, built by :func:`qubo_bench.campaign.toml_schema.parse_campaign` from a TOML file;
the runner, the planner and the instance preparation take them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Campaign", "InstanceSpec", "SolverSpec", "RANDOM_ISING", "INSTANCE_SEED_BOUND", "SOLVER_SEED_BOUND",
           "resolve_budget"]

#: Built-in synthetic family: random dense Ising problems without geometry (for solver tests).
RANDOM_ISING = "random_ising"
#: Seeds are stored as SQLite integers (signed 64 bits); solvers take seeds below 2**32.
INSTANCE_SEED_BOUND = 2**63
SOLVER_SEED_BOUND = 2**32


def resolve_budget(budget: dict, params: dict, time_limit, hard_limit, n: int) -> dict:
    """An entry's limits and parameters at ``n`` variables.

    Parameters
    ----------
    budget : dict
        ``{key: SizeRule}``: ``time_limit``, ``hard_limit`` or parameter names.
    params : dict
        The fixed parameters.
    time_limit, hard_limit : float or None
        The fixed limits (None where ``budget`` gives them; a missing hard limit is the
        sandbox's rule :func:`qubo_bench.sandbox.limits.hard_limit` of the time limit).

    Returns
    -------
    dict
        ``{"params": ..., "time_limit": float, "hard_limit": float}``.
    """
    resolved = dict(params)
    resolved.update({k: rule.at(n) for k, rule in budget.items() if k not in ("time_limit", "hard_limit")})
    limit = budget["time_limit"].at(n) if "time_limit" in budget else time_limit
    hard = budget["hard_limit"].at(n) if "hard_limit" in budget else hard_limit
    if hard is None:
        from qubo_bench.sandbox.limits import hard_limit

        hard = hard_limit(limit)
    return {"params": resolved, "time_limit": limit, "hard_limit": hard}


@dataclass(frozen=True)
class InstanceSpec:
    """How to build one instance.

    Attributes
    ----------
    source : {"family", "mesh", "problem"}
        A generator family (``random_ising`` included), a geometry file, or a QUBO/Ising file.
    family : str
        The family shown in tables (the generator family, or ``file`` / ``qubo`` for files).
    label : str
        A readable name, e.g. ``gaps3d[n_patches=16,seed=0]``; not part of any key.
    options : dict
        ``family``: {family, seed, params}; ``mesh``: {path, weld}; ``problem``: {path, index}.
    """

    source: str
    family: str
    label: str
    options: dict


@dataclass(frozen=True)
class SolverSpec:
    """One solver (or orienter) with fixed parameters, and how to run it.

    Attributes
    ----------
    kind : {"solver", "orienter"}
    name : str
        Registry name, or a plugin import path ``module:Class``.
    params : dict
        Keyword parameters (fixed ``params`` merged with one point of the ``grid``).
    label : str
        The solver's own label (``neal[num_reads=200]``: parameters that differ from its
        defaults), else ``name[k=v,...]``, unless given.
    key_params : dict
        Every parameter with its value, defaults included when the solver reports them
        (``get_params``): what goes into run keys, so that spelling out a default changes nothing.
    seeds : tuple of int
        One run per seed.
    time_limit : float or None
        Seconds given to the solver (it should stop by itself); None when ``budget`` gives it.
    hard_limit : float or None
        Wall-clock seconds after which the run's process is killed (status ``timeout``); None when
        ``budget`` gives it or it follows a size-dependent time limit.
    max_n, min_n : int or None
        Skip rules on the number of variables.
    budget : {"work", "time"}
        ``work`` (default): the run ends on the solver's work budget, ``time_limit`` is a
        safety net and the outcome does not depend on the load. ``time``: the solver searches
        until ``time_limit`` (:data:`solvers.base.BUDGETS`).
    families, dims : tuple or None
        Skip rules: run only on these families / dimensions.
    per_n : dict
        The size-dependent values, ``{key: SizeRule}`` (``time_limit``, ``hard_limit`` or
        parameter names; :mod:`qubo_bench.campaign.budgets`), resolved per instance by :meth:`at_n`.
        ``params`` and ``key_params`` hold the fixed parameters only, and ``label`` names the
        solver without its budget.
    """

    kind: str
    name: str
    params: dict
    label: str
    key_params: dict
    seeds: tuple
    time_limit: float
    hard_limit: float
    max_n: int | None = None
    min_n: int | None = None
    families: tuple | None = None
    dims: tuple | None = None
    budget: str = "work"
    per_n: dict = field(default_factory=dict)

    def at_n(self, n: int) -> dict:
        """``{"params", "time_limit", "hard_limit"}`` of a run on ``n`` variables."""
        return resolve_budget(self.per_n, self.params, self.time_limit, self.hard_limit, n)

    def skip_reason(self, *, n: int, family: str, dim: int | None) -> str | None:
        """Why this solver does not run on an instance (the rule, the same for every instance it
        excludes), or None when it does."""
        if self.max_n is not None and n > self.max_n:
            return f"n above max_n = {self.max_n}"
        if self.min_n is not None and n < self.min_n:
            return f"n below min_n = {self.min_n}"
        if self.families is not None and family not in self.families:
            return f"family not in {list(self.families)}"
        if self.dims is not None and dim not in self.dims:
            return f"dimension not in {list(self.dims)}"
        return None


@dataclass
class Campaign:
    """A parsed, validated campaign.

    Attributes
    ----------
    name : str
    instances : list of InstanceSpec
    solvers : list of SolverSpec
        Solvers and orienters, grids expanded.
    assembly : dict
        Keyword options of ``assemble_instance`` (method, eps, order), as given.
    references : tuple of str or None
        Solver names or labels whose runs define the best-found optimum (None: all).
    warmup : bool
        Warm every solver up (JIT compilation) before it is timed.
    path : str
        The file it came from (``<default>`` for the embedded one).
    setup_limit : float or None
        Seconds a worker may take to start and warm a solver up (None: the sandbox default,
        :data:`~qubo_bench.sandbox.limits.DEFAULT_SETUP_LIMIT`).
    reference_values : str or None
        A CSV of reference optima from outside (:mod:`~qubo_bench.campaign.reference_values`).
    reference_rows : tuple of dict
        Its rows, read when the campaign was parsed.
    """

    name: str
    instances: list
    solvers: list
    assembly: dict = field(default_factory=dict)
    references: tuple | None = None
    warmup: bool = True
    path: str = ""
    setup_limit: float | None = None
    reference_values: str | None = None
    reference_rows: tuple = ()
