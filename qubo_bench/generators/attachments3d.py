"""The attachments3d family (MATH.md §9): a body with holes, plus small open and closed parts.

Open parts are uncapped tubes ("arms") standing on the body along its normal; closed parts are
small tori ("handles") whose axis is tangent to the body. ``depth`` says how far they sink in:
0 touches the body, 0.5 half-inserts them. This is where the Dirichlet energy is expected to
choose the wrong orientation for the small open parts.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.mesh_measures import bounding_box_diagonal, face_centroids, unit_normals
from qubo_bench.generators.common import (
    Part,
    check_params,
    cut_with_gaps,
    finish,
)
from qubo_bench.generators.shapes3d import base_shape, open_tube

__all__ = ["attachments3d"]


def attachments3d(
    rng: np.random.Generator,
    *,
    shape: str = "capsule",
    faces: int = 1000,
    patches: int = 4,
    gap: int = 1,
    open_parts: int = 2,
    closed_parts: int = 1,
    size: float = 0.06,
    depth: float = 0.5,
    flip_prob: float = 0.5,
    mesh: str | None = None,
):
    """A body with holes (cut into patches with gaps between them), plus small open tubes
    ("arms") and closed tori ("handles") that penetrate or touch it at random places.

    Size knobs: ``faces``, ``patches``, ``open_parts``, ``closed_parts``. Difficulty: ``size``
    (attachment radius relative to the body's bounding-box diagonal), ``depth``, ``gap``,
    ``flip_prob``.
    """
    check_params(patches=patches, gap=gap, open_parts=open_parts, closed_parts=closed_parts,
                 flip_prob=flip_prob, depth=depth, size=size, faces=faces)
    vertices, triangles = base_shape(shape, faces, mesh)
    vertices, triangles = cut_with_gaps(vertices, triangles, patches, gap, rng)
    radius = size * bounding_box_diagonal(vertices)
    n_sites = open_parts + closed_parts
    if n_sites > len(triangles):
        raise InputError(f"{n_sites} attachments do not fit on a body of {len(triangles)} faces")
    sites = rng.choice(len(triangles), size=n_sites, replace=False)
    centres = face_centroids(vertices, triangles[sites])  # (n, 3)
    normals = unit_normals(vertices, triangles[sites])
    parts = [Part("body", vertices, triangles, closed=False)]
    for k in range(open_parts):
        length = 4.0 * radius
        tube_vertices, tube_faces = open_tube(radius, length, sections=12, rings=4)
        centre = centres[k] + (0.5 - depth) * length * normals[k]
        parts.append(Part(f"arm{k + 1}", _place(tube_vertices, centre, normals[k]), tube_faces, closed=False, solid=False))
    for k in range(open_parts, n_sites):
        torus_vertices, torus_faces = _handle(radius)
        tangent = _perpendicular(normals[k], rng)
        reach = 2.0 * radius + 0.5 * radius  # major + minor radius
        centre = centres[k] + (1.0 - 2.0 * depth) * reach * normals[k]
        parts.append(Part(f"handle{k - open_parts + 1}", _place(torus_vertices, centre, tangent), torus_faces, closed=True, solid=False))
    return finish(parts, rng, flip_prob)


def _handle(radius: float):
    import trimesh

    torus = trimesh.creation.torus(2.0 * radius, 0.5 * radius, major_sections=16, minor_sections=8)
    return np.asarray(torus.vertices, np.float64), np.asarray(torus.faces, np.int64)


def _perpendicular(direction: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random unit vector perpendicular to ``direction``."""
    trial = rng.normal(size=3)
    trial -= trial.dot(direction) * direction
    return trial / np.linalg.norm(trial)


def _place(vertices: np.ndarray, centre: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """Rotate ``vertices`` so that +z goes to ``axis`` (a proper rotation), then move to ``centre``."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return vertices @ np.stack([x, y, z]) + centre
