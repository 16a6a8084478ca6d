"""Baseline: libigl's ``bfs_orient`` then ``orient_outward`` (each component away from its centroid)."""

from __future__ import annotations

import numpy as np

from qubo_bench.orienters.base import Orienter, surface_flips, surface_of

__all__ = ["IglOrientOutward"]


class IglOrientOutward(Orienter):
    """libigl: consistent orientation by BFS within each component, then each component turned
    so that its normals point away from its centroid (ray-free, volume-free).

    Needs the ``libigl`` package (imported as ``igl``). 2D polylines are extruded into vertical
    quads first (:func:`extrude_polylines`). As libigl's header admits, ``bfs_orient`` does not
    cut non-orientable regions (MATH.md §7).
    """

    name = "igl"

    def __init__(self):
        pass

    @classmethod
    def available(cls):
        try:
            import igl  # noqa: F401
        except ImportError as exc:
            return False, f"libigl is not installed ({exc})"
        return True, ""

    def _orient(self, instance, seed):
        import igl

        vertices, faces = surface_of(instance)
        vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        faces = np.ascontiguousarray(faces, dtype=np.int64)
        consistent, component = igl.bfs_orient(faces)
        outward, _ = igl.orient_outward(vertices, consistent, np.asarray(component, np.int64).reshape(-1, 1))
        return surface_flips(instance, faces, outward), {"n_components": int(np.max(component)) + 1}
