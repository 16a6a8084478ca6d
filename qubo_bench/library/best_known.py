"""Best-known solutions of library instances: scored against the truth, proven or certified, and improved.

A library instance's energy file holds its truth (``truth_flipped`` per face, ``face_measure``,
``face_patch``, ``patch_flip``), so any spin vector is scored without the geometry: its energy
is recomputed from Q, its truth accuracy is the area-weighted share of faces oriented as in the
truth up to a global flip (the Dirichlet energy has E(s) = E(−s)), with the existing scorers of
:mod:`qubo_bench.scoring.truth`.

**Optimality** of a best-known energy E_best: ``proven optimal`` when an exact solver's run
proved it (its recomputed energy within the tolerance of E_best); ``certified optimal`` when a
certified lower bound meets it (:func:`qubo_bench.scoring.certificates.certified_gap`, relative
gap ≤ 1e-9); else ``neither``.

**argmin E differs from the truth**: yes when some solution has an energy below the truth's by
more than the tolerance (then no minimizer is the truth); no when the truth's energy attains a
proven or certified optimum (the truth is a minimizer); unknown (None) otherwise. Where the truth
splits a patch (no spin vector is the truth), the answer is the best-known solution's own
mismatch with the truth, when that solution is proven or certified optimal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from qubo_bench.scoring.certificates import certified_gap
from qubo_bench.scoring.metrics import reached_reference, reference_tolerance

__all__ = ["OPTIMALITY", "InstanceTruth", "load_instance_truth", "solution_scores", "optimality_of",
           "argmin_differs"]

#: The three answers to "is the best-known energy optimal?".
OPTIMALITY = ("proven optimal", "certified optimal", "neither")


@dataclass
class InstanceTruth:
    """What scoring a spin vector of a library instance needs, read from its energy file.

    Attributes
    ----------
    problem : solvers.problem.IsingProblem
    face_patch : (F,) int64
    patch_flip : (F,) bool
    truth_flipped : (F,) bool or None
    face_measure : (F,) float64 or None
        Face areas (segment lengths in 2D): the weights of the accuracy.
    """

    problem: object
    face_patch: np.ndarray
    patch_flip: np.ndarray
    truth_flipped: np.ndarray | None
    face_measure: np.ndarray | None


def load_instance_truth(path) -> InstanceTruth:
    """Read a library instance's energy file (:func:`solvers.formats.read_energy_npz` and its truth arrays)."""
    from solvers.formats import read_energy_npz

    problem = read_energy_npz(path)
    with np.load(path, allow_pickle=False) as archive:
        def get(key):
            return archive[key] if key in archive.files else None

        return InstanceTruth(problem, get("face_patch"), get("patch_flip"), get("truth_flipped"), get("face_measure"))


def solution_scores(truth: InstanceTruth, spins) -> dict:
    """Energy (recomputed from Q), truth accuracy up to a global flip and mismatch of one solution.

    Parameters
    ----------
    truth : InstanceTruth
    spins : (n,) ±1

    Returns
    -------
    dict
        ``energy``; ``accuracy`` (area-weighted, up to a global flip) and ``truth_mismatch``
        (differs from the truth by more than a global flip), both None without a truth.
    """
    from qubo_bench.orientation import face_flips
    from qubo_bench.scoring.truth import ground_truth_scores

    spins = np.asarray(spins, dtype=np.int8)
    if spins.shape != (truth.problem.n,) or not np.all(np.abs(spins) == 1):
        raise ValueError(f"spins must be a ({truth.problem.n},) vector of ±1, got shape {spins.shape}")
    out = {"energy": float(truth.problem.energy(spins)), "accuracy": None, "truth_mismatch": None}
    if truth.truth_flipped is None or truth.face_patch is None:
        return out
    patches = SimpleNamespace(n_patches=truth.problem.n, face_patch=truth.face_patch, patch_flip=truth.patch_flip)
    scores = ground_truth_scores(face_flips(patches, spins), truth.truth_flipped, truth.face_measure)
    out.update(accuracy=scores["accuracy_up_to_flip"], truth_mismatch=bool(scores["truth_mismatch"]))
    return out


def optimality_of(energy: float, scale: float, *, proven_energies=(), lower_bound=None) -> str:
    """One of :data:`OPTIMALITY` for the best-known ``energy``.

    Parameters
    ----------
    energy : float
    scale : float
        The instance's energy scale (tolerances).
    proven_energies : iterable of float
        Recomputed energies of runs that proved their solution optimal.
    lower_bound : float, optional
        A certified lower bound on min E.
    """
    if any(reached_reference(e, energy, scale) and reached_reference(energy, e, scale) for e in proven_energies):
        return "proven optimal"
    if lower_bound is not None and certified_gap(energy, lower_bound, scale).certified_optimal:
        return "certified optimal"
    return "neither"


def argmin_differs(best_energy: float, optimality: str, truth_energy, scale: float, best_mismatch=None):
    """True, False or None (unknown): whether argmin E differs from the truth (module docstring)."""
    optimal = optimality != "neither"
    if truth_energy is None or not math.isfinite(truth_energy):
        return bool(best_mismatch) if optimal and best_mismatch is not None else None
    if best_energy < truth_energy - reference_tolerance(best_energy, scale):
        return True
    return False if optimal else None

