"""The galleries of ``qubo-bench report``: campaign instances seen as input | energy optimum | truth.

The energy optimum is the spins of each instance's reference run (the proven optimum, or the
best found), read from the store; the instance is regenerated from its ``meta`` and reassembled
with the campaign's ε so that the spins refer to the same patches.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.campaign.store import decode_spins
from qubo_bench.energy import assemble_instance
from qubo_bench.errors import InputError
from qubo_bench.generators import FAMILIES, generate
from qubo_bench.orientation import face_flips, outward_spins
from qubo_bench.report.gallery import Orientation, write_gallery
from qubo_bench.report.paper_cases import spins_of_flips
from qubo_bench.scoring import differs_beyond_global_flip

__all__ = ["report_galleries", "GALLERY_ORDER"]

#: Families shown first: the paper's success cases, its failure cases, then the rest.
GALLERY_ORDER = ("gaps2d", "torso2d", "random2d", "gaps3d", "attachments3d", "cracks3d",
                 "nonmanifold3d", "soup3d")


def _regenerate(record):
    meta = record["meta"]
    params = {k: v for k, v in (meta.get("params") or {}).items() if v is not None}
    return generate(meta["family"], seed=meta["seed"], **params)


def _candidates(results, dim):
    """Per family of dimension ``dim``: its smallest instance with ground truth, an optimum, and an
    input that needs some flips (the smallest one at all when no input does)."""
    by_family = {}
    for key, record in results.instances.items():
        meta = record.get("meta") or {}
        if record.get("dim") != dim or not record.get("has_truth") or key not in results.optima:
            continue
        if meta.get("family") not in FAMILIES or "seed" not in meta:
            continue
        by_family.setdefault(meta["family"], []).append((record.get("n") or 0, key, record))
    chosen = {}
    for family, entries in by_family.items():
        entries.sort(key=lambda e: (e[0], e[1]))
        chosen[family] = entries[0][1:]
        for _, key, record in entries:
            instance = _regenerate(record)
            if differs_beyond_global_flip(np.zeros(instance.n_faces, bool), instance.truth_flipped):
                chosen[family] = (key, record)
                break
    order = {family: k for k, family in enumerate(GALLERY_ORDER)}
    return [chosen[f] for f in sorted(chosen, key=lambda f: (order.get(f, len(order)), f))]


def _row(results, key, record):
    meta = record["meta"]
    instance = _regenerate(record)
    eps = (meta.get("assembly") or {}).get("eps_rel")
    model = assemble_instance(instance, **({"eps": eps} if eps else {}))
    reference = results.optima[key]
    run = next(r for r in results.runs if r["run_key"] == reference.run_key)
    spins = np.asarray(decode_spins(run["spins"]), dtype=np.int8)
    if spins.shape != (model.problem.n,):
        raise InputError(f"{record.get('label', key)}: stored spins do not match the reassembled patches")
    spins, _ = outward_spins(instance, model.patches, spins)
    truth, _ = spins_of_flips(model.patches, instance.truth_flipped)
    given, exact = spins_of_flips(model.patches, np.zeros(instance.n_faces, bool))
    orientations = [
        Orientation("input", np.zeros(instance.n_faces, bool), model.problem.energy(given) if exact else None),
        Orientation(f"energy optimum ({reference.solver.split('[', 1)[0]}{', proven' if reference.proven else ''})",
                    face_flips(model.patches, spins), model.problem.energy(spins)),
        Orientation("truth", instance.truth_flipped.copy(), model.problem.energy(truth)),
    ]
    label = f"{meta['family']}, seed {meta['seed']}, n = {model.problem.n}"
    return label, instance, orientations


def report_galleries(results, out_dir, *, per_gallery=3) -> list:
    """Draw the 2D and the 3D gallery of a scored results store.

    Parameters
    ----------
    results : qubo_bench.report.build.Results
    out_dir : path
    per_gallery : int
        At most this many instances (one per family) per gallery.

    Returns
    -------
    list of dict
        ``title``, ``caption`` and ``paths`` (PNG first) of each gallery drawn.
    """
    entries = []
    for dim in (2, 3):
        rows = [_row(results, key, record) for key, record in _candidates(results, dim)[:per_gallery]]
        if not rows:
            continue
        name = f"gallery_{dim}d"
        paths = write_gallery(rows, out_dir, name, dim=dim)
        what = ("polylines over their winding-number field (red w > 0, blue w < 0), arrows giving the "
                "direction, green where opposite to the truth" if dim == 2 else
                "faces blue where oriented as in the truth, red where opposite")
        entries.append({
            "title": f"{dim}D instances",
            "caption": f"Per family, the smallest instance with ground truth whose input needs flips: input | energy optimum "
                       f"(the reference run's spins, global sign by the winding number) | truth; {what}; "
                       "E below each panel.",
            "paths": paths,
        })
    return entries
