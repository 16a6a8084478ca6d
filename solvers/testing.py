"""Conformance kit for solvers: small named checks, and one call that makes them pytest cases.

Modelled on scikit-learn's ``check_estimator``/``parametrize_with_checks`` and dimod's
``load_sampler_bqm_tests``. A plugin author checks a new solver with::

    from solvers.testing import parametrize_with_checks

    @parametrize_with_checks([MySolver(), MySolver(some_param=3)])
    def test_conformance(solver, check):
        check(solver)

Each check takes a solver instance, does not modify it, and raises ``AssertionError`` with a
message saying what is wrong (:func:`check_conformance` turns any other exception a check meets
into an ``AssertionError`` naming the check, chained to the original). Every solve a check makes
also passes the harness's verdict (:func:`solvers.harness.checked_result`): a claimed energy that
is NaN or not the spins' energy, per-read energies without the spins of each read, a trace that
is not finite, not ordered within the run's time or below the final energy, fail the check with
the harness's message. Problems are generated from fixed seeds; optima come from a plain
numpy enumeration (:func:`enumerate_minimum`), independent of the exhaustive solver.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from solvers.base import Deadline
from solvers.component import display_label
from solvers.harness import checked_result, overrun_seconds, overrun_slack, recompute_tolerance, checked_solve
from solvers.problem import IsingProblem
from solvers.random_problems import random_ising_problem
from solvers.result import STATUSES

__all__ = [
    "random_problem", "enumerate_minimum", "CHECKS", "check_conformance", "parametrize_with_checks",
    "check_parameters_are_explicit", "check_unknown_parameter_rejected", "check_spins_shape_and_values",
    "check_energy_matches_recomputed", "check_same_seed_same_result", "check_empty_problem",
    "check_one_spin", "check_two_spins", "check_agrees_with_exhaustive", "check_time_limit_honoured",
    "check_sparse_problem",
]

#: Seconds given to the time-limit check. The run may exceed it by the harness's overrun slack
#: (:func:`solvers.harness.overrun_slack`: 10 % + 1 s, 1.06 s here), so a solver that runs 3× its
#: limit (1.8 s) fails, while a busy machine's delays fit; the check's problems take minutes when
#: the limit is ignored.
TIME_LIMIT = 0.6


def random_problem(n: int, *, seed: int, kind: str = "gaussian", linear: bool = True, offset: float = 0.0) -> IsingProblem:
    """A random test problem (:func:`solvers.random_problems.random_ising_problem`, diagonal kept).

    Parameters
    ----------
    n : int
    seed : int
    kind : {"gaussian", "integer", "sparse"}
        Dense N(0, 1) couplings; dense integers in [−3, 3] (many ties); or N(0, 1) on ~30% of
        the pairs.
    linear : bool
        Draw fields h as well (else h = 0, the symmetric case).
    offset : float
    """
    if kind not in ("gaussian", "integer", "sparse"):
        raise ValueError(f"kind must be 'gaussian', 'integer' or 'sparse', got {kind!r}")
    return random_ising_problem(n, seed=seed, density=0.3 if kind == "sparse" else 1.0, field=1.0 if linear else 0.0,
                                integer=kind == "integer", diagonal=True, offset=offset,
                                name=f"{kind}-n{n}-seed{seed}")


def enumerate_minimum(problem: IsingProblem) -> tuple[float, int, np.ndarray]:
    """Minimum energy, its degeneracy and one minimiser, by evaluating all 2ⁿ assignments (n ≤ 16)."""
    n = problem.n
    if n > 16:
        raise ValueError(f"enumerate_minimum is for n ≤ 16, got {n}")
    S = np.array(list(itertools.product((-1, 1), repeat=n)), dtype=np.int8).reshape(-1, n)
    energies = problem.energies(S)
    k = int(np.argmin(energies))
    tol = recompute_tolerance(problem)
    return float(energies[k]), int(np.sum(energies <= energies[k] + tol)), S[k]


def _solve(solver, problem, **kwargs):
    """``solver.solve(problem)``, asserting that the harness would keep everything it claims."""
    clock = Deadline.clock  # the clock of the solver's trace, as in the harness
    start = clock()
    result = solver.solve(problem, **kwargs)
    wall_time = clock() - start
    name = display_label(solver)
    assert result.status in STATUSES, f"{name}: status {result.status!r} is not one of {STATUSES}"
    verdict = checked_result(problem, result, wall_time=wall_time, time_limit=kwargs.get("time_limit"), name=name)
    assert verdict.status != "failed", f"{name}: {verdict.info['error']} ({problem.name})"
    for key in ("trace_dropped", "read_energies_dropped"):
        assert key not in verdict.info, f"{name}: {verdict.info[key]} ({problem.name})"
    return result


def _assert_valid_spins(solver, problem, result):
    spins = np.asarray(result.spins)
    assert spins.shape == (problem.n,), f"{display_label(solver)}: spins have shape {spins.shape}, expected ({problem.n},)"
    assert spins.dtype == np.int8, f"{display_label(solver)}: spins have dtype {spins.dtype}, expected int8"
    assert np.all((spins == 1) | (spins == -1)), f"{display_label(solver)}: spins are not all ±1"


def _assert_consistent_with_optimum(solver, problem, result, optimum, *, require_optimum):
    tol = max(recompute_tolerance(problem), 1e-6 * max(1.0, abs(optimum)))
    name = display_label(solver)
    assert result.energy >= optimum - tol, f"{name}: energy {result.energy} is below the true minimum {optimum}"
    if result.proven_optimal:
        assert abs(result.energy - optimum) <= tol, (
            f"{name}: claims optimality for {result.energy}, but the minimum is {optimum}"
        )
    if result.lower_bound is not None:
        assert result.lower_bound <= optimum + tol, (
            f"{name}: lower bound {result.lower_bound} exceeds the minimum {optimum}"
        )
    if require_optimum:
        assert abs(result.energy - optimum) <= tol, (
            f"{name}: found {result.energy}, the minimum is {optimum} ({problem.name})"
        )
        if getattr(solver, "exact", False):
            assert result.proven_optimal, f"{name}: an exact solver must prove the optimum ({problem.name})"


def _expects_optimum(solver) -> bool:
    return bool(getattr(solver, "exact", False) or getattr(solver, "reaches_small_optima", False))


# --------------------------------------------------------------------------- the checks


def check_parameters_are_explicit(solver):
    """Parameters are declared keywords, stored under their names, and rebuild an equal solver."""
    names = tuple(solver.parameter_names())
    params = solver.get_params()
    assert tuple(params) == names, f"{display_label(solver)}: get_params keys {tuple(params)} differ from {names}"
    twin = type(solver)(**params)
    assert twin.get_params().keys() == params.keys(), f"{display_label(solver)}: rebuilding from get_params changed them"
    assert getattr(solver, "name", ""), f"{type(solver).__name__}: a solver needs a non-empty name"


def check_unknown_parameter_rejected(solver):
    """An unknown parameter raises a ValueError/TypeError that names it."""
    bogus = "no_such_parameter_xyz"
    try:
        type(solver)(**solver.get_params(), **{bogus: 1})
    except (TypeError, ValueError) as exc:
        assert bogus in str(exc), f"{display_label(solver)}: the error for an unknown parameter does not name it: {exc}"
    else:
        raise AssertionError(f"{display_label(solver)}: accepted the unknown parameter {bogus!r}")


def check_spins_shape_and_values(solver):
    """Spins are (n,) int8 of ±1; the result fields have the documented types."""
    problem = random_problem(7, seed=11)
    result = _solve(solver, problem, seed=0)
    _assert_valid_spins(solver, problem, result)
    assert result.wall_time >= 0.0, f"{display_label(solver)}: negative wall time"
    assert isinstance(result.proven_optimal, bool), f"{display_label(solver)}: proven_optimal is not a bool"
    assert all(len(p) == 2 for p in result.trace), f"{display_label(solver)}: trace entries must be (time, energy) pairs"
    assert isinstance(result.info, dict), f"{display_label(solver)}: info must be a dict"


def check_energy_matches_recomputed(solver):
    """The reported energy equals the energy of the reported spins, recomputed from the problem."""
    for problem in (random_problem(9, seed=21), random_problem(9, seed=22, kind="integer", offset=2.5),
                    random_problem(9, seed=23, kind="sparse", linear=False)):
        result = _solve(solver, problem, seed=1)
        recomputed = problem.energy(result.spins)
        assert abs(result.energy - recomputed) <= recompute_tolerance(problem), (
            f"{display_label(solver)}: reported energy {result.energy}, recomputed {recomputed} ({problem.name})"
        )
        checked = checked_solve(solver, problem, seed=1, catch_errors=False)
        assert "energy_mismatch" not in checked.info, f"{display_label(solver)}: harness found an energy mismatch"


def check_same_seed_same_result(solver):
    """Two runs with the same seed return the same spins and energy."""
    problem = random_problem(10, seed=31)
    first = _solve(solver, problem, seed=1234)
    second = _solve(solver, problem, seed=1234)
    assert np.array_equal(first.spins, second.spins) and first.energy == second.energy, (
        f"{display_label(solver)}: same seed, different results ({first.energy} vs {second.energy})"
    )


def check_empty_problem(solver):
    """n = 0: empty spins and energy = offset."""
    problem = IsingProblem(np.zeros((0, 0)), None, 1.25)
    result = _solve(solver, problem, seed=0)
    _assert_valid_spins(solver, problem, result)
    assert result.energy == 1.25, f"{display_label(solver)}: energy of the empty problem is {result.energy}, expected 1.25"


def _check_small(solver, n):
    for problem in (random_problem(n, seed=40 + n), random_problem(n, seed=50 + n, linear=False, offset=-1.0),
                    random_problem(n, seed=60 + n, kind="integer")):
        result = _solve(solver, problem, seed=0)
        _assert_valid_spins(solver, problem, result)
        optimum, _, _ = enumerate_minimum(problem)
        _assert_consistent_with_optimum(solver, problem, result, optimum, require_optimum=_expects_optimum(solver))


def check_one_spin(solver):
    """n = 1 (with and without a field): valid spins, consistent with the true minimum."""
    _check_small(solver, 1)


def check_two_spins(solver):
    """n = 2: valid spins, consistent with the true minimum."""
    _check_small(solver, 2)


def check_agrees_with_exhaustive(solver):
    """Random problems with n ≤ 12: never below the minimum; proofs and bounds correct.

    Exact solvers (``exact = True``) and heuristics declaring ``reaches_small_optima = True``
    must find the minimum itself.
    """
    for n, kind, linear, seed in [(3, "gaussian", True, 70), (6, "integer", True, 71), (8, "sparse", False, 72),
                                  (10, "gaussian", False, 73), (12, "gaussian", True, 74), (12, "integer", False, 75)]:
        problem = random_problem(n, seed=seed, kind=kind, linear=linear)
        result = _solve(solver, problem, seed=5)
        _assert_valid_spins(solver, problem, result)
        optimum, _, _ = enumerate_minimum(problem)
        _assert_consistent_with_optimum(solver, problem, result, optimum, require_optimum=_expects_optimum(solver))


def check_time_limit_honoured(solver):
    """With a time limit, the run ends in time (plus a little slack) with valid spins.

    Uses dense problems of n = 34 (too big to enumerate in time) and n = 400 (neal's defaults
    need tens of seconds, CP-SAT cannot prove it, tabu's restarts take minutes). A solver may
    decline a problem (``skip``). The run may exceed :data:`TIME_LIMIT` by the harness's overrun
    slack (10 % + 1 s), which absorbs a busy machine but not a solver that runs 3× its limit.
    """
    warm_up = getattr(solver, "warm_up", None)
    if warm_up is not None:
        warm_up()
    for problem in (random_problem(34, seed=80), random_problem(400, seed=81, linear=False)):
        result = checked_solve(solver, problem, time_limit=TIME_LIMIT, seed=0)
        if result.status == "skipped":
            continue
        assert result.status != "error", f"{display_label(solver)}: failed under a time limit: {result.info.get('error')}"
        assert result.status != "failed", f"{display_label(solver)}: {result.info['error']} (n = {problem.n})"
        assert overrun_seconds(result.wall_time, TIME_LIMIT) is None, (
            f"{display_label(solver)}: ran {result.wall_time:.2f} s with time_limit={TIME_LIMIT} s, more than "
            f"{overrun_slack(TIME_LIMIT):.2f} s over it (n = {problem.n})"
        )
        _assert_valid_spins(solver, problem, result)
        assert math.isfinite(result.energy), f"{display_label(solver)}: no energy under a time limit"


def check_sparse_problem(solver):
    """A sparse problem (CSR Q) is declined through ``skip`` or solved consistently with enumeration."""
    from solvers.problem import sparsify

    problem = sparsify(random_problem(10, seed=90), 0.5)
    skip = getattr(solver, "skip", None)
    if skip is not None and skip(problem)[0]:
        reason = skip(problem)[1]
        assert isinstance(reason, str) and reason, f"{display_label(solver)}: a skip needs a reason"
        return
    assert getattr(solver, "accepts_sparse", False), (
        f"{display_label(solver)}: takes a sparse problem without declaring accepts_sparse = True"
    )
    result = _solve(solver, problem, seed=2)
    _assert_valid_spins(solver, problem, result)
    optimum, _, _ = enumerate_minimum(problem)
    _assert_consistent_with_optimum(solver, problem, result, optimum, require_optimum=_expects_optimum(solver))


CHECKS = (
    check_parameters_are_explicit,
    check_unknown_parameter_rejected,
    check_spins_shape_and_values,
    check_energy_matches_recomputed,
    check_same_seed_same_result,
    check_empty_problem,
    check_one_spin,
    check_two_spins,
    check_agrees_with_exhaustive,
    check_time_limit_honoured,
    check_sparse_problem,
)


def check_conformance(solver, checks=CHECKS) -> None:
    """Run every check on ``solver``; the first failure raises ``AssertionError``.

    Any other exception a check meets (the solver raised, or returned something malformed) is
    raised as an ``AssertionError`` naming the solver and the check, chained to the original.
    """
    for check in checks:
        try:
            check(solver)
        except AssertionError:
            raise
        except Exception as exc:
            raise AssertionError(f"{display_label(solver)}: {check.__name__} raised {type(exc).__name__}: {exc}") from exc


def parametrize_with_checks(solvers, checks=CHECKS):
    """A ``pytest.mark.parametrize`` over (solver, check) pairs, with readable ids.

    The test it decorates takes ``solver`` and ``check`` and calls ``check(solver)``.
    """
    import pytest

    cases = [pytest.param(solver, check, id=f"{display_label(solver)}-{check.__name__}") for solver in solvers for check in checks]
    return pytest.mark.parametrize(("solver", "check"), cases)
