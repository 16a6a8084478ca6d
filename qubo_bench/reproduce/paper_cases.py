"""The seed paper's experiments as data, and their analysis by brute-force minimization.

Takayama et al. (paper/000_deffcfbb0ba78bd7.txt, §Results) show 2D cases where the input is the
boundary of a solid with missing pieces (the energy orients them correctly), and a torso with two
small attachments (they come out inside-out); they state that "the same argument also holds in
3D" without showing it. :data:`CASES` rebuilds each with the project's generators, plus 3D
analogues and a cracks case where patch boundaries coincide (the paper's infinite entries).
:func:`analyse_case` minimizes exhaustively, as the paper did, and records what is needed to
judge the paper's claim, including the ε-free finite part Q_fin = Q(ε) − ln(1/ε)·Λ (MATH.md §5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from qubo_bench import scoring
from qubo_bench.energy_model import assemble_instance
from qubo_bench.generators import generate
from qubo_bench.orientation import face_flips, outward_spins, spins_of_flips
from solvers.harness import checked_solve as run_solver
from solvers.registry import make_solver
from solvers.problem import IsingProblem

__all__ = ["Case", "CaseResult", "CASES", "QUICK_CASES", "EPS_VALUES", "analyse_case",
           "exact_minimum", "exact_solver",
           "illustrative_instance", "truth_standing"]

#: ε (relative to the bounding-box diagonal) at which each verdict is re-checked.
EPS_VALUES = (1e-2, 1e-3, 1e-4, 1e-6)

CLAIM_GOOD = ("orients the facets consistently and correctly identifies the shape's interior "
              "(Fig. 'good')")
CLAIM_BAD = "the small attachments at the shoulder and the side come out inside-out (Fig. 'bad')"
CLAIM_3D_GOOD = ("not shown; the paper states that 'the same argument also holds in 3D', i.e. a solid "
                 "with missing pieces is oriented correctly")
CLAIM_3D_BAD = ("not shown; the paper states that 'the same argument also holds in 3D', i.e. small "
                "attachments come out inside-out")
CLAIM_INFINITE = ("entries with coincident boundary edges are infinite; the paper keeps the "
                  "finite entries of a fine discretization (§'Convergence')")


@dataclass(frozen=True)
class Case:
    """One experiment.

    Parameters
    ----------
    key : str
        Short file-safe name.
    title : str
    family : str
        Generator family.
    params : dict
        Generator parameters.
    seed : int
        The first seed tried; :func:`illustrative_instance` takes the first seed from here on whose
        input is neither the truth nor its global flip, so that there is something to orient.
    expects_truth : bool
        What the paper says (or implies, for 3D) the energy optimum does: True = it is the truth.
    claim : str
        The paper's claim in words.
    """

    key: str
    title: str
    family: str
    params: dict
    seed: int
    expects_truth: bool
    claim: str


CASES = (
    Case("circle", "2D circle, 4 pieces, gaps", "gaps2d",
         {"shape": "circle", "segments": 64, "pieces": 4, "gap": 2}, 0, True, CLAIM_GOOD),
    Case("star", "2D star, 5 pieces, gaps", "gaps2d",
         {"shape": "star", "segments": 80, "pieces": 5, "gap": 2}, 1, True, CLAIM_GOOD),
    Case("polygon", "2D random polygon, 6 pieces, gaps", "gaps2d",
         {"shape": "polygon", "segments": 96, "pieces": 6, "gap": 2}, 2, True, CLAIM_GOOD),
    Case("torso", "2D torso with attachments", "torso2d", {}, 0, False, CLAIM_BAD),
    Case("sphere", "3D sphere, 8 patches, gaps", "gaps3d",
         {"shape": "sphere", "faces": 1280, "patches": 8, "gap": 1}, 0, True, CLAIM_3D_GOOD),
    Case("torus", "3D torus, 8 patches, gaps", "gaps3d",
         {"shape": "torus", "faces": 1600, "patches": 8, "gap": 1}, 1, True, CLAIM_3D_GOOD),
    Case("attachments", "3D capsule with arms and a handle", "attachments3d", {}, 0, False, CLAIM_3D_BAD),
    Case("cracks", "3D sphere cut along coincident boundaries", "cracks3d",
         {"shape": "sphere", "faces": 1280, "patches": 8}, 0, True, CLAIM_INFINITE),
)

#: The reduced setting of ``qubo-bench reproduce --quick``: one case of each kind, coarser.
QUICK_CASES = (
    Case("circle", "2D circle, 4 pieces, gaps", "gaps2d",
         {"shape": "circle", "segments": 48, "pieces": 4, "gap": 2}, 0, True, CLAIM_GOOD),
    Case("torso", "2D torso with attachments", "torso2d", {"segments": 64}, 0, False, CLAIM_BAD),
    Case("sphere", "3D sphere, 6 patches, gaps", "gaps3d",
         {"shape": "sphere", "faces": 320, "patches": 6, "gap": 1}, 0, True, CLAIM_3D_GOOD),
    Case("attachments", "3D capsule with arms and a handle", "attachments3d",
         {"faces": 600, "patches": 3}, 0, False, CLAIM_3D_BAD),
)


#: Largest n the reproduction minimizes exhaustively (2^(n−1) assignments).
MAX_EXHAUSTIVE_N = 30


def exact_solver():
    """The exhaustive solver (the paper's brute force), from the solver registry."""
    return make_solver("exhaustive", max_n=MAX_EXHAUSTIVE_N)


def exact_minimum(problem: IsingProblem, solver=None):
    """Exact minimum of ``problem``: (spins (n,) int8, energy, number of optimal assignments)."""
    result = run_solver(solver or exact_solver(), problem, catch_errors=False)
    if result.status != "ok" or not result.proven_optimal:
        raise RuntimeError(f"exhaustive search did not finish (status {result.status})")
    return result.spins, float(result.energy), int(result.info.get("degeneracy") or 0)


@dataclass
class CaseResult:
    """The analysis of one :class:`Case` (all energies are E(s) = sᵀQ(ε)s at the case's ε).

    ``standing``, ``finite_part_standing`` and the values of ``eps_standings`` (ε -> standing)
    are :func:`truth_standing` for Q(ε), for Q_fin and for Q at other ε.
    """

    case: Case
    seed: int
    instance: object
    model: object
    eps_rel: float
    n: int
    input_spins: np.ndarray | None
    truth_spins: np.ndarray
    optimum_spins: np.ndarray
    energy_input: float | None
    energy_truth: float
    energy_optimum: float
    degeneracy: int
    standing: str
    scores: dict
    wrong_parts: list
    attachment_parts: list
    closed_parts: list
    n_coincident_pairs: int
    n_closed_patches: int
    finite_part_standing: str
    finite_part_gap: float
    eps_standings: dict = field(default_factory=dict)

    @property
    def truth_is_minimizer(self) -> bool:
        """E(truth) = E*: the truth is one of the minimizers (up to the global flip)."""
        return self.standing != "no"

    @property
    def unique_truth(self) -> bool:
        """The truth and its global flip are the only minimizers."""
        return self.standing == "yes"

    @property
    def verdict(self) -> str:
        """``holds``, ``partly`` or ``contradicted``: our minimizers against the paper's claim.

        A tie (the truth is one of several minimizers, e.g. a closed part the energy cannot see)
        only partly supports either claim.
        """
        if not self.unique_truth and self.truth_is_minimizer:
            return "partly"
        if self.case.expects_truth:
            return "holds" if self.unique_truth else "contradicted"
        if self.unique_truth:
            return "contradicted"
        if self.wrong_parts and set(self.wrong_parts) <= set(self.attachment_parts):
            return "holds"
        return "partly"


def _wrong_parts(instance, optimum_flipped):
    """Names of the generator's open parts mostly wrong in the optimum, aligned to the truth's sign.

    Closed parts are left out: their row of Q is zero, so any orientation of them is optimal and
    the one brute force returns says nothing about the energy.
    """
    wrong = np.asarray(optimum_flipped, bool) != instance.truth_flipped
    weights = scoring.face_measures(instance.vertices, instance.faces)
    if np.sum(weights[wrong]) > 0.5 * np.sum(weights):
        wrong = ~wrong  # the energy does not see the global sign: compare up to a global flip
    names = []
    for part in instance.meta.get("parts", []):
        if part.get("closed"):
            continue
        start, stop = part["faces"]
        if np.sum(weights[start:stop][wrong[start:stop]]) > 0.5 * np.sum(weights[start:stop]):
            names.append(part["name"])
    return names


def truth_standing(problem, truth_spins, minimum, degeneracy) -> str:
    """Where the truth stands against the exact minimum of ``problem``.

    Decided on energies (E(truth) ≤ E* + tolerance, :func:`qubo_bench.scoring.reached_reference`),
    not on the one minimizer a solver returns, which orients tied parts arbitrarily.

    Returns
    -------
    str
        ``"yes"``: the truth and its global flip are the only minimizers; ``"tie (k)"``: the truth
        is one of k minimizers; ``"no"``: the truth is not a minimizer.
    """
    if not scoring.reached_reference(problem.energy(truth_spins), minimum, scoring.energy_scale(problem.Q)):
        return "no"
    return "yes" if degeneracy <= 2 else f"tie ({degeneracy})"


#: Seeds tried after ``Case.seed`` before giving up on an input with something to orient.
MAX_SEED_TRIES = 50


def illustrative_instance(case: Case):
    """The case's instance: the first seed from ``case.seed`` on whose input needs some flips.

    An input equal to the truth or to its global flip would show nothing in the figures, so such
    seeds are passed over (flip_prob 0.5 gives one with probability 2^(1-k) for k pieces).

    Returns
    -------
    instance : Instance
    seed : int
    """
    for seed in range(case.seed, case.seed + MAX_SEED_TRIES):
        instance = generate(case.family, seed=seed, **case.params)
        if scoring.differs_beyond_global_flip(np.zeros(instance.n_faces, bool), instance.truth_flipped):
            return instance, seed
    raise RuntimeError(f"case {case.key}: no seed in {case.seed}..{seed} gives an input with flips")


def analyse_case(case: Case, *, eps=None, eps_values=EPS_VALUES, solver=None) -> CaseResult:
    """Generate, assemble and minimize one case exhaustively; compare with the truth and the paper.

    Parameters
    ----------
    case : Case
    eps : float, optional
        ε relative to the bounding-box diagonal (the assembly default when None).
    eps_values : sequence of float
        Further ε at which only the truth's standing is recomputed.
    solver : Solver, optional
        An exact solver; :func:`exact_solver` by default.

    Returns
    -------
    CaseResult
    """
    solver = solver or exact_solver()
    instance, seed = illustrative_instance(case)
    kwargs = {} if eps is None else {"eps": eps}
    model = assemble_instance(instance, **kwargs)
    patches, problem = model.patches, model.problem
    spins, energy, degeneracy = exact_minimum(problem, solver)
    spins, _ = outward_spins(instance, patches, spins)
    truth_spins, exact = spins_of_flips(patches, instance.truth_flipped)
    if not exact:
        raise RuntimeError(f"case {case.key}: the truth is not a spin state of the patches")
    input_spins, input_exact = spins_of_flips(patches, np.zeros(instance.n_faces, bool))
    energy_truth = problem.energy(truth_spins)
    scale = scoring.energy_scale(problem.Q)
    optimum_flipped = face_flips(patches, spins)
    weights = scoring.face_measures(instance.vertices, instance.faces)

    # The ε-free finite part (MATH.md §5): what is left of Q when the ln(1/ε)·Λ divergence is removed.
    finite = IsingProblem(problem.Q - math.log(1.0 / model.eps_abs) * model.Lambda)
    _, finite_energy, finite_degeneracy = exact_minimum(finite, solver)
    upper = np.triu_indices(problem.n, 1)
    tol = 1e-9 * max(1.0, float(np.abs(model.Lambda).max(initial=0.0)))
    standings = {}
    for value in eps_values:
        other = assemble_instance(instance, eps=value, patches=patches).problem
        _, minimum, count = exact_minimum(other, solver)
        standings[value] = truth_standing(other, truth_spins, minimum, count)

    return CaseResult(
        case=case, seed=seed, instance=instance, model=model, eps_rel=model.eps_rel, n=problem.n,
        input_spins=input_spins if input_exact else None, truth_spins=truth_spins, optimum_spins=spins,
        energy_input=problem.energy(input_spins) if input_exact else None,
        energy_truth=energy_truth, energy_optimum=energy, degeneracy=degeneracy,
        standing=truth_standing(problem, truth_spins, energy, degeneracy),
        scores=scoring.ground_truth_scores(optimum_flipped, instance.truth_flipped, weights),
        wrong_parts=_wrong_parts(instance, optimum_flipped),
        attachment_parts=[p["name"] for p in instance.meta.get("parts", []) if not p.get("solid", True)],
        closed_parts=[p["name"] for p in instance.meta.get("parts", []) if p.get("closed")],
        n_coincident_pairs=int(np.count_nonzero(np.abs(model.Lambda[upper]) > tol)),
        n_closed_patches=int(np.count_nonzero(np.all(np.abs(problem.Q) <= 1e-12 * scale, axis=1))),
        finite_part_standing=truth_standing(finite, truth_spins, finite_energy, finite_degeneracy),
        finite_part_gap=float(finite.energy(truth_spins) - finite_energy),
        eps_standings=standings,
    )
