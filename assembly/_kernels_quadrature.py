"""Numba kernels of the facet-quadrature method, the paper's formula (MATH.md §2, §4). Private.

F(τ, μ) = (1/4π) ∫_τ ∇θ_μ · n̂_τ dS in 3D and (1/2π) ∫_τ ∇θ_μ · n̂_τ dl in 2D, with closed-form
gradients. Faces are sorted by patch; item t (a run of faces of one patch i) pairs each of its
faces τ with every face μ of the patches j > i and accumulates into its own row out[t, j]
(race-free, thread-count independent). Pairs within one patch are not evaluated.
"""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _edge_field(ax, ay, az, bx, by, bz):
    """One edge's Biot–Savart term (A×B)(|A|+|B|) / (|A||B|(|A||B| + A·B)), A = a − p, B = b − p."""
    la = math.sqrt(ax * ax + ay * ay + az * az)
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    scale = (la + lb) / (la * lb * (la * lb + ax * bx + ay * by + az * bz))
    return ((ay * bz - az * by) * scale, (az * bx - ax * bz) * scale, (ax * by - ay * bx) * scale)


@njit(cache=True)
def _solid_angle_gradient(px, py, pz, a, b, c):
    """∇θ_μ(p) for the triangle μ = (a, b, c) (MATH.md §2), as a tuple (gx, gy, gz)."""
    ax = a[0] - px
    ay = a[1] - py
    az = a[2] - pz
    bx = b[0] - px
    by = b[1] - py
    bz = b[2] - pz
    cx = c[0] - px
    cy = c[1] - py
    cz = c[2] - pz
    g1 = _edge_field(ax, ay, az, bx, by, bz)
    g2 = _edge_field(bx, by, bz, cx, cy, cz)
    g3 = _edge_field(cx, cy, cz, ax, ay, az)
    return g1[0] + g2[0] + g3[0], g1[1] + g2[1] + g3[1], g1[2] + g2[2] + g3[2]


@njit(parallel=True, cache=True)
def _facet_items_3d(vertices, faces, face_patch, patch_stop, item_first, item_stop, n_patches,
                    barycentric, weights):
    """Σ F(τ, μ)·4π over τ in each item and μ in later patches.

    Parameters
    ----------
    vertices : (V, 3) float64
    faces : (F, 3) int64, consistently oriented within patches, sorted by patch
    face_patch : (F,) int64, non-decreasing
    patch_stop : (n_patches,) int64
        Index one past the last face of each patch.
    item_first, item_stop : (T,) int64
    barycentric : (K, 3) float64, weights : (K,) float64 summing to 1

    Returns
    -------
    out : (T, n_patches) float64
    """
    n_items = item_first.shape[0]
    n_faces = faces.shape[0]
    n_points = weights.shape[0]
    out = np.zeros((n_items, n_patches))
    for item in prange(n_items):
        nodes = np.empty((n_points, 3))
        for t in range(item_first[item], item_stop[item]):
            a = vertices[faces[t, 0]]
            b = vertices[faces[t, 1]]
            c = vertices[faces[t, 2]]
            # n̂ dS = (area normal) dλ: half the cross product, with weights summing to 1.
            e1x = b[0] - a[0]
            e1y = b[1] - a[1]
            e1z = b[2] - a[2]
            e2x = c[0] - a[0]
            e2y = c[1] - a[1]
            e2z = c[2] - a[2]
            nx = 0.5 * (e1y * e2z - e1z * e2y)
            ny = 0.5 * (e1z * e2x - e1x * e2z)
            nz = 0.5 * (e1x * e2y - e1y * e2x)
            for g in range(n_points):
                for d in range(3):
                    nodes[g, d] = barycentric[g, 0] * a[d] + barycentric[g, 1] * b[d] + barycentric[g, 2] * c[d]
            for mu in range(patch_stop[face_patch[t]], n_faces):
                ma = vertices[faces[mu, 0]]
                mb = vertices[faces[mu, 1]]
                mc = vertices[faces[mu, 2]]
                total = 0.0
                for g in range(n_points):
                    gx, gy, gz = _solid_angle_gradient(nodes[g, 0], nodes[g, 1], nodes[g, 2], ma, mb, mc)
                    total += weights[g] * (gx * nx + gy * ny + gz * nz)
                out[item, face_patch[mu]] += total
    return out


@njit(parallel=True, cache=True)
def _facet_items_2d(vertices, segments, face_patch, patch_stop, item_first, item_stop, n_patches,
                    nodes, weights):
    """2D analogue: Σ F(τ, μ)·2π, ∇θ_μ(p) = G(p − b) − G(p − a), G(r) = (−r_y, r_x)/|r|².

    n̂_τ dl is the right normal (t_y, −t_x) of τ's direction t = b − a (outward lies to the
    right of travel, MATH.md §1) times du, with weights on [0, 1] summing to 1.

    Parameters
    ----------
    vertices : (V, 2) float64
    segments : (F, 2) int64, sorted by patch
    nodes, weights : (K,) float64 Gauss–Legendre on [0, 1]
    """
    n_items = item_first.shape[0]
    n_faces = segments.shape[0]
    out = np.zeros((n_items, n_patches))
    for item in prange(n_items):
        for t in range(item_first[item], item_stop[item]):
            ax = vertices[segments[t, 0], 0]
            ay = vertices[segments[t, 0], 1]
            tx = vertices[segments[t, 1], 0] - ax
            ty = vertices[segments[t, 1], 1] - ay
            for mu in range(patch_stop[face_patch[t]], n_faces):
                sx = vertices[segments[mu, 0], 0]
                sy = vertices[segments[mu, 0], 1]
                ex = vertices[segments[mu, 1], 0]
                ey = vertices[segments[mu, 1], 1]
                total = 0.0
                for g in range(nodes.shape[0]):
                    px = ax + nodes[g] * tx
                    py = ay + nodes[g] * ty
                    rex = px - ex
                    rey = py - ey
                    rsx = px - sx
                    rsy = py - sy
                    re2 = rex * rex + rey * rey
                    rs2 = rsx * rsx + rsy * rsy
                    gx = -rey / re2 + rsy / rs2
                    gy = rex / re2 - rsx / rs2
                    total += weights[g] * (gx * ty - gy * tx)
                out[item, face_patch[mu]] += total
    return out
