"""Baseline: trimesh's ``repair.fix_normals`` (BFS winding fix, then outward by signed volume)."""

from __future__ import annotations

import numpy as np

from qubo_bench.orienters.base import Orienter, surface_flips, surface_of

__all__ = ["TrimeshFixNormals"]


class TrimeshFixNormals(Orienter):
    """trimesh ``fix_normals``: make each connected piece consistent, then invert closed bodies
    whose volume is negative.

    Runs on the faces as given (``process=False``: no welding), as every orienter does. 2D
    polylines are extruded into vertical quads first (:func:`extrude_polylines`).

    Parameters
    ----------
    multibody : bool
        Passed to ``fix_normals``: fix the inversion of every watertight body, not only of a
        watertight mesh as a whole.
    """

    name = "trimesh"

    def __init__(self, *, multibody: bool = True):
        self.multibody = bool(multibody)

    def _orient(self, instance, seed):
        import trimesh

        vertices, faces = surface_of(instance)
        mesh = trimesh.Trimesh(vertices=vertices, faces=faces.copy(), process=False, validate=False)
        trimesh.repair.fix_normals(mesh, multibody=self.multibody)
        return surface_flips(instance, faces, np.asarray(mesh.faces)), {"watertight": bool(mesh.is_watertight)}
