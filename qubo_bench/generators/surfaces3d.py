"""3D families built from one closed outward shape: gaps3d, cracks3d and soup3d."""

from __future__ import annotations

import numpy as np

from qubo_bench.generators.common import (
    Part,
    check_params,
    cut_into_regions,
    cut_with_gaps,
    finish,
    split_vertices_by_region,
)
from qubo_bench.generators.shapes3d import base_shape

__all__ = ["gaps3d", "cracks3d", "soup3d"]


def gaps3d(
    rng: np.random.Generator,
    *,
    shape: str = "sphere",
    faces: int = 1280,
    patches: int = 8,
    gap: int = 1,
    flip_prob: float = 0.5,
    mesh: str | None = None,
    subdivide: int = 0,
):
    """A closed shape cut into regions, with rings of faces deleted along every region border
    so that the patch boundaries lie apart (gaps); random patches flipped.

    Size knobs: ``faces`` (resolution of the shape), ``patches``, ``subdivide`` (a user mesh's
    triangles split into 4^subdivide). Difficulty: ``gap``, ``flip_prob``.
    """
    check_params(patches=patches, gap=gap, flip_prob=flip_prob, faces=faces)
    vertices, triangles = base_shape(shape, faces, mesh, subdivide)
    vertices, triangles = cut_with_gaps(vertices, triangles, patches, gap, rng)
    return finish([Part("body", vertices, triangles, closed=False)], rng, flip_prob)


def cracks3d(
    rng: np.random.Generator,
    *,
    shape: str = "sphere",
    faces: int = 1280,
    patches: int = 8,
    flip_prob: float = 0.5,
    mesh: str | None = None,
    subdivide: int = 0,
):
    """A closed shape cut into regions that share no vertex index, so that their boundaries
    coincide geometrically (cracks); random patches flipped.

    Size knobs: ``faces``, ``patches``, ``subdivide`` (as for gaps3d). Difficulty: ``flip_prob``
    (cracks are the easy case for the energy: coincident boundaries must cancel).
    """
    check_params(patches=patches, flip_prob=flip_prob, faces=faces)
    vertices, triangles = base_shape(shape, faces, mesh, subdivide)
    region = cut_into_regions(vertices, triangles, patches, rng)
    triangles, original = split_vertices_by_region(triangles, region)
    return finish([Part("body", vertices[original], triangles, closed=False)], rng, flip_prob)


def soup3d(
    rng: np.random.Generator,
    *,
    shape: str = "sphere",
    faces: int = 80,
    flip_prob: float = 0.5,
    mesh: str | None = None,
):
    """Every face of a closed shape is its own patch (no shared vertices); random faces flipped.

    Size knob: ``faces`` (= number of patches). Difficulty: ``flip_prob``.
    """
    check_params(flip_prob=flip_prob, faces=faces)
    vertices, triangles = base_shape(shape, faces, mesh)
    soup = np.arange(3 * len(triangles), dtype=np.int64).reshape(-1, 3)
    return finish([Part("body", vertices[triangles.ravel()], soup, closed=False)], rng, flip_prob)
