"""Solid angles and generalized winding numbers at query points (MATH.md §1), 2D and 3D.

Used for figures, for choosing the global sign of an orientation, and in tests.
"""

from __future__ import annotations

import numpy as np

from assembly import _validate
from assembly._kernels_winding import _solid_angles_3d, _winding_numbers_2d, _winding_numbers_3d

__all__ = ["solid_angles", "winding_numbers", "patch_winding_numbers"]


def _points_array(points, dim: int) -> np.ndarray:
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim == 1 and points.shape == (dim,):
        points = points[None, :]
    if points.ndim != 2 or points.shape[1] != dim or not np.all(np.isfinite(points)):
        raise ValueError(f"points must be a finite (P, {dim}) array, got shape {points.shape}")
    return points


def solid_angles(vertices, faces, points) -> np.ndarray:
    """Signed solid angle of each triangle seen from each point, positive from behind.

    Parameters
    ----------
    vertices : (V, 3) float
    faces : (F, 3) int
    points : (P, 3) float

    Returns
    -------
    (P, F) float64, in [−2π, 2π]
    """
    vertices = _validate.vertices_array(vertices, dim=3)
    faces = _validate.index_array(faces, "faces", shape_tail=(3,), upper=len(vertices))
    return _solid_angles_3d(vertices, faces, _points_array(points, 3))


def winding_numbers(vertices, faces, points, face_sign=None) -> np.ndarray:
    """Generalized winding number w(p) = (1/4π) Σ_f σ_f θ_f(p) (3D) or (1/2π) Σ_f σ_f α_f(p) (2D).

    Parameters
    ----------
    vertices : (V, d) float, d ∈ {2, 3}
    faces : (F, d) int
        Triangles (3D) or directed segments (2D).
    points : (P, d) float
    face_sign : (F,) float, optional
        Per-face factor σ_f (±1 flips a face, 0 leaves it out); all ones by default.

    Returns
    -------
    (P,) float64
    """
    vertices = _validate.vertices_array(vertices)
    dim = vertices.shape[1]
    faces = _validate.index_array(faces, "faces", shape_tail=(dim,), upper=len(vertices))
    points = _points_array(points, dim)
    if face_sign is None:
        face_sign = np.ones(len(faces))
    face_sign = np.ascontiguousarray(face_sign, dtype=np.float64)
    if face_sign.shape != (len(faces),):
        raise ValueError(f"face_sign must have shape ({len(faces)},), got {face_sign.shape}")
    kernel = _winding_numbers_3d if dim == 3 else _winding_numbers_2d
    return kernel(vertices, faces, face_sign, points)


def patch_winding_numbers(vertices, oriented_faces, face_patch, spins, points) -> np.ndarray:
    """w_s(p) for the orientation given by patch spins s (s_i = −1 flips patch i, MATH.md §1).

    Parameters
    ----------
    vertices : (V, d) float
    oriented_faces : (F, d) int
        Faces, consistent within each patch (``Patches.oriented_faces``).
    face_patch : (F,) int
    spins : (n,) ±1
    points : (P, d) float

    Returns
    -------
    (P,) float64
    """
    spins = np.asarray(spins)
    if spins.ndim != 1 or not np.all(np.isin(spins, (-1, 1))):
        raise ValueError("spins must be a 1-D vector of ±1")
    face_patch = _validate.index_array(face_patch, "face_patch", upper=len(spins))
    return winding_numbers(vertices, oriented_faces, points, face_sign=spins[face_patch].astype(np.float64))
