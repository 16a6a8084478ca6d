"""open3d: open surfaces with no inside (a wavy sheet, a bowl, an open tube) cut into patches with gaps.

"Outward" is undefined on them: the truth is a consistent orientation, known up to a global flip,
so these instances are scored by ``accuracy_up_to_flip`` (MATH.md §8). Ray visibility has nothing
to go on (both sides of every patch see out); only consistency, which the Dirichlet energy
measures, can orient them.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.generators.common import (
    Part,
    check_params,
    compact,
    cut_with_gaps,
    finish,
)
from qubo_bench.generators.shapes3d import open_tube

__all__ = ["OPEN_SHAPES", "open_shape", "open3d"]

OPEN_SHAPES = ("sheet", "bowl", "tube")


def _grid(rows: int, cols: int):
    """Triangles (2·rows·cols, 3) of a rows × cols grid of quads over (rows + 1)(cols + 1) vertices."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    a = r * (cols + 1) + c
    b, d = a + 1, a + cols + 1
    return np.concatenate([np.stack([a, d + 1, b], -1).reshape(-1, 3), np.stack([a, d, d + 1], -1).reshape(-1, 3)])


def open_shape(shape: str, faces: int):
    """Vertices (V, 3) and consistently oriented triangles (about ``faces``) of an open surface.

    - ``sheet``: the square [−1, 1]² lifted to z = 0.25·sin(1.5πx)·cos(πy), normals towards +z;
    - ``bowl``: the unit sphere below z = 0.3, normals away from the centre;
    - ``tube``: an open cylinder of radius 0.5 and length 2, normals away from the axis.
    """
    side = max(2, int(round(np.sqrt(faces / 2.0))))
    if shape == "sheet":
        u = np.linspace(-1.0, 1.0, side + 1)
        x, y = np.meshgrid(u, u, indexing="ij")
        z = 0.25 * np.sin(1.5 * np.pi * x) * np.cos(np.pi * y)
        vertices = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
        return vertices, _grid(side, side)  # (x, y) right-handed: normals towards +z
    if shape == "bowl":
        polar = np.linspace(np.pi, np.arccos(0.3), side + 1)  # from the bottom pole up to z = 0.3
        azimuth = np.linspace(0.0, 2 * np.pi, max(3, side), endpoint=False)
        p, a = np.meshgrid(polar, azimuth, indexing="ij")
        ring = np.column_stack([(np.sin(p) * np.cos(a)).ravel(), (np.sin(p) * np.sin(a)).ravel(), np.cos(p).ravel()])
        n_az = len(azimuth)
        r, c = np.meshgrid(np.arange(side), np.arange(n_az), indexing="ij")
        i00 = r * n_az + c
        i01 = r * n_az + (c + 1) % n_az
        i10, i11 = i00 + n_az, i01 + n_az
        triangles = np.concatenate([np.stack([i00, i01, i11], -1).reshape(-1, 3),
                                    np.stack([i00, i11, i10], -1).reshape(-1, 3)])
        # the first ring is the pole repeated: drop its zero-area triangles and merge its vertices
        pole = np.arange(n_az)
        remap = np.arange(len(ring))
        remap[pole] = 0
        triangles = remap[triangles]
        keep = (triangles[:, 0] != triangles[:, 1]) & (triangles[:, 1] != triangles[:, 2]) & \
               (triangles[:, 0] != triangles[:, 2])
        vertices, triangles = compact(ring, triangles[keep])
        normals = np.cross(vertices[triangles[:, 1]] - vertices[triangles[:, 0]],
                           vertices[triangles[:, 2]] - vertices[triangles[:, 0]])
        if np.einsum("ij,ij->", normals, vertices[triangles].mean(axis=1)) < 0:
            triangles = triangles[:, ::-1].copy()
        return vertices, triangles
    if shape == "tube":
        sections = max(3, 2 * side)
        return open_tube(0.5, 2.0, sections, max(1, side // 2))
    raise InputError(f"unknown open shape '{shape}' (choose one of {', '.join(OPEN_SHAPES)})")


def open3d(
    rng: np.random.Generator,
    *,
    shape: str = "sheet",
    faces: int = 1280,
    patches: int = 8,
    gap: int = 1,
    flip_prob: float = 0.5,
):
    """An open surface with no inside (shape sheet, bowl or tube) cut into regions with gaps between
    them; random patches flipped; the truth holds up to a global flip (score accuracy_up_to_flip).

    Size knobs: ``faces``, ``patches``. Difficulty: ``gap``, ``flip_prob``.
    """
    check_params({"faces": 8}, patches=patches, gap=gap, flip_prob=flip_prob, faces=faces)
    vertices, triangles = open_shape(shape, faces)
    vertices, triangles = cut_with_gaps(vertices, triangles, patches, gap, rng)
    return finish([Part(shape, vertices, triangles, closed=False, solid=False)], rng, flip_prob,
                  truth_up_to_flip=True)
