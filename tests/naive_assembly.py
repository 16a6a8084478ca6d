"""Slow, obvious numpy/scipy versions of every assembly kernel, for the tests (stumpy's tests/naive.py).

Each follows MATH.md literally: no branches for numerical stability, no work splitting, all
ordered pairs, adaptive scipy quadrature for the outer boundary integral.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.integrate import IntegrationWarning, quad


def line_integral(p, c, d, eps):
    """∫₀¹ dv / sqrt(|p − c − v d|² + ε²) by MATH.md §3's asinh formula."""
    q = np.asarray(p, float) - np.asarray(c, float)
    d = np.asarray(d, float)
    L = np.linalg.norm(d)
    qd = q @ d
    h = math.sqrt(max(q @ q - qd**2 / L**2, 0.0) + eps**2)
    return (math.asinh((L**2 - qd) / (L * h)) - math.asinh(-qd / (L * h))) / L


def self_segment(length, eps):
    """∫₀^ℓ∫₀^ℓ ds dt / sqrt((s − t)² + ε²) (MATH.md §3)."""
    return 2.0 * (length * math.asinh(length / eps) - math.sqrt(length**2 + eps**2) + eps)


def segment_pair(a, da, c, db, eps):
    """∫∫ dl·dl′ / sqrt(r² + ε²) of segments a + u·da and c + v·db."""
    a, da, c, db = (np.asarray(x, float) for x in (a, da, c, db))
    if np.allclose(a, c, rtol=0, atol=1e-15) and np.allclose(da, db, rtol=0, atol=1e-15):
        return self_segment(np.linalg.norm(da), eps)
    if np.allclose(a, c + db, rtol=0, atol=1e-15) and np.allclose(da, -db, rtol=0, atol=1e-15):
        return -self_segment(np.linalg.norm(da), eps)
    # Break [0, 1] at the outer parameters nearest to the other segment's ends, graded
    # geometrically towards them and towards 0 and 1, so that quad sees every near-singularity.
    centres = [0.0, 1.0] + [float(np.clip((x - a) @ da / (da @ da), 0, 1)) for x in (c, c + db)]
    breaks = {0.0, 1.0}
    for u in centres:
        breaks.update(float(np.clip(u + sign * 10.0**-k, 0, 1)) for k in range(1, 10) for sign in (-1, 1))
    breaks = sorted(breaks)
    f = lambda u: line_integral(a + u * da, c, db, eps)  # noqa: E731
    with warnings.catch_warnings():  # quad's pessimism at 1e-13; the tests compare the values
        warnings.simplefilter("ignore", IntegrationWarning)
        value = sum(quad(f, lo, hi, epsabs=0.0, epsrel=1e-13, limit=200)[0] for lo, hi in zip(breaks, breaks[1:]) if hi > lo)
    return (da @ db) * value


def boundary_matrix_3d(vertices, edges, edge_patch, n_patches, eps_abs):
    """Q (1/4π Σ over all ordered segment pairs) and Λ (1/2π × signed collinear overlap)."""
    vertices = np.asarray(vertices, float)
    Q = np.zeros((n_patches, n_patches))
    Lambda = np.zeros((n_patches, n_patches))
    for k, (s, e) in enumerate(edges):
        for l, (s2, e2) in enumerate(edges):
            a, da = vertices[s], vertices[e] - vertices[s]
            c, db = vertices[s2], vertices[e2] - vertices[s2]
            i, j = edge_patch[k], edge_patch[l]
            Q[i, j] += segment_pair(a, da, c, db, eps_abs)
            Lambda[i, j] += collinear_overlap(a, da, c, db)
    return Q / (4 * math.pi), Lambda / (2 * math.pi)


def collinear_overlap(a, da, c, db, tol=1e-12):
    """Signed overlap length of two segments on one line (0 if not collinear)."""
    t = da / np.linalg.norm(da)
    off = lambda x: np.linalg.norm((x - a) - ((x - a) @ t) * t)  # noqa: E731
    if off(c) > tol or off(c + db) > tol:
        return 0.0
    b0, b1 = sorted([(c - a) @ t, (c + db - a) @ t])
    overlap = max(0.0, min(np.linalg.norm(da), b1) - max(0.0, b0))
    return float(np.sign(da @ db)) * overlap


def boundary_matrix_2d(vertices, endpoints, charge, endpoint_patch, n_patches, eps_abs):
    """Q = −(1/2π) Σ c_a c_b ½ ln(r² + ε²) and Λ = (1/2π) Σ_coincident c_a c_b."""
    x = np.asarray(vertices, float)[endpoints]
    r2 = np.sum((x[:, None] - x[None]) ** 2, axis=-1)
    cc = np.outer(charge, charge).astype(float)
    Q = np.zeros((n_patches, n_patches))
    Lambda = np.zeros((n_patches, n_patches))
    pi, pj = np.meshgrid(endpoint_patch, endpoint_patch, indexing="ij")
    np.add.at(Q, (pi, pj), -cc * 0.5 * np.log(r2 + eps_abs**2) / (2 * math.pi))
    np.add.at(Lambda, (pi, pj), cc * (r2 < 1e-24) / (2 * math.pi))
    return Q, Lambda


def solid_angle(a, b, c, p):
    """MATH.md §1's atan2 formula, vectorised over points p (P, 3)."""
    A, B, C = a - p, b - p, c - p
    la, lb, lc = (np.linalg.norm(X, axis=-1) for X in (A, B, C))
    det = np.einsum("ij,ij->i", A, np.cross(B, C))
    den = la * lb * lc + np.einsum("ij,ij->i", A, B) * lc + np.einsum("ij,ij->i", B, C) * la + np.einsum("ij,ij->i", C, A) * lb
    return 2 * np.arctan2(det, den)


def winding_numbers(vertices, faces, points, face_sign=None):
    vertices = np.asarray(vertices, float)
    points = np.asarray(points, float)
    sign = np.ones(len(faces)) if face_sign is None else np.asarray(face_sign, float)
    total = np.zeros(len(points))
    for f, face in enumerate(faces):
        if vertices.shape[1] == 3:
            total += sign[f] * solid_angle(*vertices[face], points)
        else:
            A, B = vertices[face[0]] - points, vertices[face[1]] - points
            total += sign[f] * np.arctan2(A[:, 0] * B[:, 1] - A[:, 1] * B[:, 0], np.sum(A * B, axis=1))
    return total / (4 * math.pi if vertices.shape[1] == 3 else 2 * math.pi)


def solid_angle_gradient(a, b, c, p):
    """∇θ(p) (P, 3) by MATH.md §2's Biot–Savart sum over the edges a→b, b→c, c→a."""
    total = np.zeros_like(p)
    for s, e in ((a, b), (b, c), (c, a)):
        A, B = s - p, e - p
        la, lb = np.linalg.norm(A, axis=-1), np.linalg.norm(B, axis=-1)
        total += np.cross(A, B) * ((la + lb) / (la * lb * (la * lb + np.sum(A * B, axis=-1))))[:, None]
    return total


def angle_gradient(a, b, p):
    """2D ∇θ(p) = G(p − b) − G(p − a), G(r) = (−r_y, r_x)/|r|² (MATH.md §4)."""
    def G(r):
        return np.column_stack([-r[:, 1], r[:, 0]]) / np.sum(r * r, axis=1)[:, None]
    return G(p - b) - G(p - a)


def facet_quadrature_matrix(vertices, faces, face_patch, n_patches, points, weights):
    """Σ F(τ, μ) over τ ∈ P_i, μ ∈ P_j, i < j, mirrored; zero diagonal (MATH.md §2, §4)."""
    vertices = np.asarray(vertices, float)
    dim = vertices.shape[1]
    Q = np.zeros((n_patches, n_patches))
    for t, tau in enumerate(faces):
        corners = vertices[tau]
        if dim == 3:
            nodes = points @ corners
            normal_area = 0.5 * np.cross(corners[1] - corners[0], corners[2] - corners[0])
        else:
            nodes = corners[0] + np.outer(points, corners[1] - corners[0])
            direction = corners[1] - corners[0]
            normal_area = np.array([direction[1], -direction[0]])
        for mu, face in enumerate(faces):
            i, j = face_patch[t], face_patch[mu]
            if i >= j:
                continue
            if dim == 3:
                grad = solid_angle_gradient(*vertices[face], nodes)
            else:
                grad = angle_gradient(*vertices[face], nodes)
            Q[i, j] += weights @ (grad @ normal_area) / ((4 if dim == 3 else 2) * math.pi)
    return Q + Q.T
