"""Assembly time against n for every assembly method, measured on a campaign's own instances.

A campaign assembles each instance once, with one method; comparing methods needs the other
method's time on the same instances. :func:`measure_assembly_times` rebuilds the stored instances
(:func:`~qubo_bench.report.rebuild.rebuild_instance`) and times
:func:`qubo_bench.energy.assemble_instance` with each method, after a warm-up so that numba's
compilation is never timed.
"""

from __future__ import annotations

from qubo_bench.energy import METHODS, assemble_instance
from qubo_bench.generators import generate
from qubo_bench.report.rebuild import rebuild_instance

__all__ = ["measure_assembly_times", "MAX_QUADRATURE_FACES"]

#: The facet quadrature costs O(F²) facet pairs; instances with more faces are timed by the
#: boundary method only.
MAX_QUADRATURE_FACES = 2000


def _warm_up(methods) -> None:
    """Compile every kernel the timed calls will use (2D and 3D, each method) on tiny instances."""
    for family, params in (("gaps2d", {"segments": 12, "pieces": 2}),
                           ("gaps3d", {"faces": 80, "patches": 2})):
        instance = generate(family, seed=0, **params)
        for method in methods:
            assemble_instance(instance, method=method)


def measure_assembly_times(instances, *, methods=METHODS, max_quadrature_faces=MAX_QUADRATURE_FACES,
                           repeats=3, progress=None) -> list:
    """Time each assembly method on each regenerable instance of a results store.

    Parameters
    ----------
    instances : dict
        ``instance_key -> record`` from the store; instances that do not rebuild identically
        (QUBO files, changed generators, moved files) are left out.
    methods : sequence of str
        Assembly methods (:data:`qubo_bench.energy.METHODS`).
    max_quadrature_faces : int
        Larger instances are not timed with the quadrature method.
    repeats : int
        Each assembly is timed this many times and the fastest kept: the least disturbed by other
        load on the machine (numba's parallel regions wait for every thread).
    progress : callable, optional
        Called with one line per instance.

    Returns
    -------
    rows : list of dict
        ``instance``, ``family``, ``method``, ``dim``, ``n``, ``n_faces``, ``assembly_time`` (seconds,
        the fastest of ``repeats``, patch extraction excluded), ``eps_rel``.
    """
    rows = []
    warmed = False
    for key, record in sorted(instances.items(), key=lambda kv: (kv[1].get("n") or 0, kv[0])):
        prepared = rebuild_instance(record)
        if prepared is None:
            continue
        instance = prepared.instance
        eps = ((record.get("meta") or {}).get("assembly") or {}).get("eps_rel")
        if not warmed:
            _warm_up(methods)
            warmed = True
        for method in methods:
            if method == "quadrature" and instance.n_faces > max_quadrature_faces:
                continue
            seconds = []
            for _ in range(repeats):
                model = assemble_instance(instance, method=method, **({"eps": eps} if eps else {}))
                seconds.append(float(model.timings["assembly"]))
            rows.append({
                "instance": record.get("label", key), "family": record.get("family"), "method": method,
                "dim": instance.dim, "n": model.problem.n, "n_faces": instance.n_faces,
                "assembly_time": min(seconds), "eps_rel": model.eps_rel,
            })
        if progress is not None:
            progress(f"assembly timing: {record.get('label', key)} ({instance.n_faces} faces)")
    return rows
