"""Small geometric cases shared by the assembly tests: random separated patches, reference pairs."""

from __future__ import annotations

import numba
import numpy as np

#: MATH.md §6 reference pairs.
REF_3D_VERTICES = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0), (0.3, 0.2, 0.5), (1.2, 0.4, 0.9), (0.1, 1.1, 0.7)], float)
REF_3D_FACES = np.array([(0, 1, 2), (3, 4, 5)])
REF_3D_EDGES = np.array([(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3)])
REF_3D_EDGE_PATCH = np.array([0, 0, 0, 1, 1, 1])
REF_3D_Q12 = 0.030507060888704

REF_2D_VERTICES = np.array([(0, 0), (1, 0.2), (1.5, 1.0), (0.2, 1.5), (-0.5, 1.0), (-0.3, 0.4)], float)
REF_2D_SEGMENTS = np.array([(0, 1), (1, 2), (3, 4), (4, 5)])
REF_2D_ENDPOINTS = np.array([0, 2, 3, 5])
REF_2D_CHARGE = np.array([-1, 1, -1, 1])
REF_2D_ENDPOINT_PATCH = np.array([0, 0, 1, 1])
REF_2D_Q12 = -0.225450302081


def random_fan_patches(rng, n_patches=4, spacing=2.5, rim_points=(5, 8)):
    """Separated, non-planar triangle fans, one patch each, on a line of centres.

    Returns
    -------
    vertices : (V, 3), faces : (F, 3), face_patch : (F,), edges : (m, 2), edge_patch : (m,)
        ``edges`` are the directed boundary loops of the consistently oriented fans.
    """
    vertices, faces, face_patch, edges, edge_patch = [], [], [], [], []
    for patch in range(n_patches):
        k = int(rng.integers(rim_points[0], rim_points[1] + 1))
        frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        angles = np.sort(rng.uniform(0, 2 * np.pi, k))
        radius = rng.uniform(0.4, 0.6, k)
        local = np.column_stack([radius * np.cos(angles), radius * np.sin(angles), rng.uniform(-0.15, 0.15, k)])
        centre = np.array([spacing * patch, rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)])
        hub = len(vertices)
        vertices.append(centre + frame @ np.array([0, 0, rng.uniform(-0.1, 0.1)]))
        vertices.extend(centre + local @ frame.T)
        rim = hub + 1 + np.arange(k)
        for i in range(k):
            faces.append((hub, rim[i], rim[(i + 1) % k]))
            face_patch.append(patch)
            edges.append((rim[i], rim[(i + 1) % k]))
            edge_patch.append(patch)
    return (np.array(vertices), np.array(faces), np.array(face_patch), np.array(edges), np.array(edge_patch))


def random_polylines(rng, n_patches=4, spacing=2.5, points=(3, 6)):
    """Separated random open polylines in 2D, one patch each.

    Returns
    -------
    vertices : (V, 2), segments : (F, 2), segment_patch : (F,), endpoints : (m,), charge : (m,),
    endpoint_patch : (m,)
    """
    vertices, segments, segment_patch, endpoints, charge, endpoint_patch = [], [], [], [], [], []
    for patch in range(n_patches):
        k = int(rng.integers(points[0], points[1] + 1))
        start = len(vertices)
        centre = np.array([spacing * patch, rng.uniform(-0.3, 0.3)])
        vertices.extend(centre + rng.uniform(-0.5, 0.5, (k, 2)))
        for i in range(k - 1):
            segments.append((start + i, start + i + 1))
            segment_patch.append(patch)
        endpoints += [start, start + k - 1]
        charge += [-1, 1]
        endpoint_patch += [patch, patch]
    return (np.array(vertices), np.array(segments), np.array(segment_patch), np.array(endpoints),
            np.array(charge), np.array(endpoint_patch))


def sphere_with_gaps(subdivisions=2, gap=0.12):
    """An outward icosphere with bands of faces removed around x = 0 and z = 0: separated patches.

    Returns
    -------
    vertices : (V, 3), faces : (F, 3) int, consistently outward
    """
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    centroids = sphere.triangles_center
    keep = (np.abs(centroids[:, 0]) > gap) & (np.abs(centroids[:, 2]) > gap)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces[keep])


def on_one_and_two_threads(compute):
    """(compute() on 1 numba thread, compute() on 2), restoring the thread count."""
    previous = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = compute()
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = compute()
    finally:
        numba.set_num_threads(previous)
    return one, two
