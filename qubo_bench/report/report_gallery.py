"""The galleries of ``qubo-bench report``: campaign instances seen as input | energy optimum | truth.

The energy optimum is the spins of each instance's reference run (the proven optimum, or the
best found), read from the store; the instance is rebuilt from its stored recipe and checked to be
the same one (:func:`~qubo_bench.report.rebuild.rebuild_instance`), so the spins refer to the same
patches.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.results.store import decode_spins
from qubo_bench.orientation import face_flips, outward_spins
from qubo_bench.report.gallery import Orientation, write_gallery
from qubo_bench.orientation import spins_of_flips
from qubo_bench.report.rebuild import rebuild_instance
from qubo_bench.report.writers import short_labels
from qubo_bench.scoring import differs_beyond_global_flip

__all__ = ["report_galleries", "GALLERY_ORDER"]

#: Families shown first: the paper's success cases, its failure cases, then the rest.
GALLERY_ORDER = ("gaps2d", "torso2d", "random2d", "gaps3d", "attachments3d", "cracks3d",
                 "nonmanifold3d", "soup3d")


def _candidates(results, dim, skipped=None):
    """Per family of dimension ``dim``: its smallest instance with ground truth, an optimum, and an
    input that needs some flips (the smallest one at all when no input does), rebuilt.

    Returns
    -------
    list of (key, record, PreparedInstance)
        In :data:`GALLERY_ORDER`; instances that do not rebuild identically are passed over, and
        families none of whose instances does are appended to ``skipped`` (a list) when given.
    """
    by_family = {}
    for key, record in results.instances.items():
        if record.get("dim") == dim and record.get("has_truth") and key in results.optima:
            by_family.setdefault(record.get("family"), []).append((record.get("n") or 0, key, record))
    chosen = {}
    for family, entries in by_family.items():
        for _, key, record in sorted(entries, key=lambda e: (e[0], e[1])):
            prepared = rebuild_instance(record)
            if prepared is None:
                continue
            chosen.setdefault(family, (key, record, prepared))
            if differs_beyond_global_flip(np.zeros(prepared.instance.n_faces, bool),
                                          prepared.instance.truth_flipped):
                chosen[family] = (key, record, prepared)
                break
    if skipped is not None:
        skipped.extend(sorted(str(f) for f in set(by_family) - set(chosen)))
    order = {family: k for k, family in enumerate(GALLERY_ORDER)}
    return [chosen[f] for f in sorted(chosen, key=lambda f: (order.get(f, len(order)), str(f)))]


def _row(results, key, record, prepared):
    instance, patches, problem = prepared.instance, prepared.patches, prepared.problem
    reference = results.optima[key]
    run = next(r for r in results.runs if r["run_key"] == reference.run_key)
    spins = np.asarray(decode_spins(run["spins"]), dtype=np.int8)
    spins, _ = outward_spins(instance, patches, spins)
    truth, _ = spins_of_flips(patches, instance.truth_flipped)
    given, exact = spins_of_flips(patches, np.zeros(instance.n_faces, bool))
    orientations = [
        Orientation("input", np.zeros(instance.n_faces, bool), problem.energy(given) if exact else None),
        Orientation(f"energy optimum ({short_labels(r['solver'] for r in results.runs)[reference.solver]}"
                    f"{', proven' if reference.proven else ''})",
                    face_flips(patches, spins), problem.energy(spins)),
        Orientation("truth", instance.truth_flipped.copy(), problem.energy(truth)),
    ]
    meta = instance.meta
    label = f"{meta.get('family', record.get('family'))}, seed {meta.get('seed', '?')}, n = {problem.n}"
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
        skipped = []
        rows = [_row(results, *candidate) for candidate in _candidates(results, dim, skipped)[:per_gallery]]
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
                       "E below each panel."
                       + (f" Left out: {', '.join(skipped)} (no instance rebuilds identically from its stored "
                          "recipe: the generator or file changed since the campaign)." if skipped else ""),
            "paths": paths,
        })
    return entries
