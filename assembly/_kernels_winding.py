"""Numba kernels for solid angles and winding numbers (MATH.md §1). Private: no validation."""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _solid_angle(px, py, pz, a, b, c):
    """Signed solid angle of triangle (a, b, c) seen from p; positive for p behind it (MATH.md §1).

    θ = 2·atan2(A·(B×C), |A||B||C| + (A·B)|C| + (B·C)|A| + (C·A)|B|), A = a − p, ...
    """
    ax = a[0] - px
    ay = a[1] - py
    az = a[2] - pz
    bx = b[0] - px
    by = b[1] - py
    bz = b[2] - pz
    cx = c[0] - px
    cy = c[1] - py
    cz = c[2] - pz
    la = math.sqrt(ax * ax + ay * ay + az * az)
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    lc = math.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
           + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * math.atan2(det, den)


@njit(cache=True)
def _plane_angle(px, py, a, b):
    """Signed angle from a − p to b − p, in (−π, π]; positive counter-clockwise (MATH.md §1)."""
    ax = a[0] - px
    ay = a[1] - py
    bx = b[0] - px
    by = b[1] - py
    return math.atan2(ax * by - ay * bx, ax * bx + ay * by)


@njit(parallel=True, cache=True)
def _solid_angles_3d(vertices, faces, points):
    """(P, F) solid angles θ_f(p)."""
    out = np.empty((points.shape[0], faces.shape[0]))
    for p in prange(points.shape[0]):
        for f in range(faces.shape[0]):
            out[p, f] = _solid_angle(points[p, 0], points[p, 1], points[p, 2], vertices[faces[f, 0]],
                                     vertices[faces[f, 1]], vertices[faces[f, 2]])
    return out


@njit(parallel=True, cache=True)
def _winding_numbers_3d(vertices, faces, face_sign, points):
    """(P,) w(p) = (1/4π) Σ_f sign_f θ_f(p)."""
    out = np.empty(points.shape[0])
    for p in prange(points.shape[0]):
        total = 0.0
        for f in range(faces.shape[0]):
            if face_sign[f] != 0.0:
                total += face_sign[f] * _solid_angle(points[p, 0], points[p, 1], points[p, 2],
                                                     vertices[faces[f, 0]], vertices[faces[f, 1]],
                                                     vertices[faces[f, 2]])
        out[p] = total / (4.0 * math.pi)
    return out


@njit(parallel=True, cache=True)
def _winding_numbers_2d(vertices, segments, face_sign, points):
    """(P,) w(p) = (1/2π) Σ_f sign_f · angle_f(p)."""
    out = np.empty(points.shape[0])
    for p in prange(points.shape[0]):
        total = 0.0
        for f in range(segments.shape[0]):
            if face_sign[f] != 0.0:
                total += face_sign[f] * _plane_angle(points[p, 0], points[p, 1], vertices[segments[f, 0]],
                                                     vertices[segments[f, 1]])
        out[p] = total / (2.0 * math.pi)
    return out
