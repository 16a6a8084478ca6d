"""Closed, consistently outward-oriented triangle meshes to cut into patches.

``base_shape(shape, faces, mesh)`` gives the sphere, torus, capsule, box, a union of separate
primitives, or a user-supplied closed consistent mesh, each with roughly ``faces`` triangles.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError

__all__ = ["SHAPES", "base_shape", "subdivided", "open_tube", "grid_box", "box_sheets", "Lattice", "signed_volume"]

SHAPES = ("sphere", "torus", "capsule", "box", "union", "mesh")


def _trimesh_arrays(mesh):
    return np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64)


def sphere(faces: int):
    """Icosphere with the subdivision level whose 20·4^s faces come closest to ``faces``."""
    import trimesh

    level = int(np.clip(np.round(np.log(max(faces, 20) / 20) / np.log(4)), 0, 7))
    return _trimesh_arrays(trimesh.creation.icosphere(subdivisions=level, radius=1.0))


def torus(faces: int):
    import trimesh

    minor = max(3, int(np.round(np.sqrt(faces / 8))))
    major = max(3, int(np.round(faces / (2 * minor))))
    return _trimesh_arrays(trimesh.creation.torus(1.0, 0.35, major_sections=major, minor_sections=minor))


def capsule(faces: int, radius: float = 0.5, height: float = 1.5):
    """Capsule along z (cylinder of ``height`` with hemispherical caps), with near-uniform
    triangles: rings are evenly spaced by arc length along the profile."""
    profile_length = np.pi * radius + height
    # A grid of n_rows × n_around quads has about 2·n_rows·n_around triangles.
    spacing = np.sqrt(2 * np.pi * radius * profile_length / max(faces / 2, 8))
    n_around = max(6, int(np.round(2 * np.pi * radius / spacing)))
    n_rows = max(3, int(np.round(profile_length / spacing)))
    s = np.linspace(0, profile_length, n_rows + 1)[1:-1]  # arc length from the bottom pole
    cap = np.pi * radius / 2
    angle = np.clip(s, None, cap) / radius - np.pi / 2  # latitude on the bottom cap
    top_angle = (np.clip(s - cap - height, 0, None)) / radius
    r = np.where(s < cap, radius * np.cos(angle), np.where(s > cap + height, radius * np.cos(top_angle), radius))
    z = np.where(
        s < cap,
        -height / 2 + radius * np.sin(angle),
        np.where(s > cap + height, height / 2 + radius * np.sin(top_angle), s - cap - height / 2),
    )
    phi = 2 * np.pi * np.arange(n_around) / n_around
    rings = np.stack(
        [np.outer(r, np.cos(phi)).ravel(), np.outer(r, np.sin(phi)).ravel(), np.repeat(z, n_around)], axis=1
    )
    n_rings = len(s)
    bottom, top = n_rings * n_around, n_rings * n_around + 1
    vertices = np.concatenate([rings, [[0, 0, -height / 2 - radius], [0, 0, height / 2 + radius]]])
    row, col = np.meshgrid(np.arange(n_rings - 1), np.arange(n_around), indexing="ij")
    a = row * n_around + col
    b = row * n_around + (col + 1) % n_around
    c, d = a + n_around, b + n_around
    around = np.arange(n_around)
    following = (around + 1) % n_around
    last_ring = (n_rings - 1) * n_around
    triangles = np.concatenate(
        [
            np.stack([a, b, d], -1).reshape(-1, 3),
            np.stack([a, d, c], -1).reshape(-1, 3),
            np.stack([np.full(n_around, bottom), following, around], -1),
            np.stack([np.full(n_around, top), last_ring + around, last_ring + following], -1),
        ]
    )
    return vertices, triangles.astype(np.int64)


def box(faces: int):
    """Unit cube [-0.5, 0.5]^3 with an n × n grid on each side (12 n² faces)."""
    n = max(1, int(np.round(np.sqrt(faces / 12))))
    return grid_box((1, 1, 1), n, origin=(-0.5, -0.5, -0.5))


def union(faces: int):
    """A sphere, a torus and a box side by side (separate closed components)."""
    pieces = [sphere(faces / 3), torus(faces / 3), box(faces / 3)]
    offsets = [(-2.6, 0.0, 0.0), (0.0, 0.0, 0.0), (2.6, 0.0, 0.0)]
    vertices, triangles, n = [], [], 0
    for (v, f), offset in zip(pieces, offsets):
        vertices.append(v + offset)
        triangles.append(f + n)
        n += len(v)
    return np.concatenate(vertices), np.concatenate(triangles)


def user_mesh(path: str):
    """A closed, consistently oriented mesh from a file, flipped outward if its volume is negative.

    ``path`` may also name a mesh of the meshes extra (``pymeshlab/cow``, ``qubo_bench.real_meshes``)."""
    import os

    from qubo_bench.geometry_io import load_geometry
    from qubo_bench.patches import extract_patches
    from qubo_bench.real_meshes import REAL_MESHES, real_mesh_path

    if not os.path.exists(path) and path in REAL_MESHES:
        path = real_mesh_path(path)
    instance = load_geometry(path)
    if instance.dim != 3:
        raise InputError(f"{path}: --mesh needs a 3D triangle mesh")
    patches = extract_patches(instance, strict=True)
    if patches.n_boundary_edges or patches.n_nonmanifold_edges:
        raise InputError(
            f"{path}: --mesh needs a closed, manifold, consistently oriented mesh "
            f"({patches.n_boundary_edges} boundary edges, {patches.n_nonmanifold_edges} non-manifold edges)"
        )
    vertices, faces = instance.vertices, instance.faces
    if signed_volume(vertices, faces) < 0:
        faces = faces[:, ::-1].copy()
    return vertices, faces


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed mesh; positive when it is oriented outward."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


_BUILDERS = {"sphere": sphere, "torus": torus, "capsule": capsule, "box": box, "union": union}


def subdivided(vertices: np.ndarray, faces: np.ndarray, levels: int):
    """Midpoint subdivision, ``levels`` times: every triangle into four (4^levels × the faces), the
    surface unchanged (new vertices on the edges), orientation kept.

    Returns
    -------
    vertices : (V', 3) float64
    faces : (4^levels F, 3) int64
    """
    from trimesh.remesh import subdivide

    for _ in range(int(levels)):
        vertices, faces = subdivide(vertices, faces)
    return np.asarray(vertices, np.float64), np.asarray(faces, np.int64)


def base_shape(shape: str, faces: int, mesh: str | None = None, subdivide: int = 0):
    """Vertices (V, 3) and outward triangles (F, 3) of a closed base shape.

    ``mesh`` (a path) selects the user's mesh and overrides ``shape``; ``subdivide`` splits every
    triangle of the user's mesh into 4^subdivide (:func:`subdivided`), to reach 10⁵–10⁶ faces from a
    real mesh.
    """
    if int(subdivide) < 0:
        raise InputError(f"subdivide must be >= 0, got {subdivide}")
    if mesh:
        return subdivided(*user_mesh(mesh), subdivide)
    if subdivide:
        raise InputError("subdivide applies to a user mesh (mesh=...)")
    if shape == "mesh":
        raise InputError("shape 'mesh' needs --mesh IN")
    if shape not in _BUILDERS:
        raise InputError(f"unknown shape '{shape}' (choose one of {', '.join(SHAPES)})")
    return _BUILDERS[shape](faces)


def open_tube(radius: float, length: float, sections: int, rings: int):
    """An open cylinder along +z from z = -length/2 to length/2, normals pointing away from the axis.

    Returns
    -------
    vertices : ((rings + 1) * sections, 3) float64
    faces : (2 * rings * sections, 3) int64
    """
    angle = 2 * np.pi * np.arange(sections) / sections
    z = np.linspace(-length / 2, length / 2, rings + 1)
    vertices = np.stack(
        [np.tile(radius * np.cos(angle), rings + 1), np.tile(radius * np.sin(angle), rings + 1), np.repeat(z, sections)],
        axis=1,
    )
    row, col = np.meshgrid(np.arange(rings), np.arange(sections), indexing="ij")
    a = row * sections + col
    b = row * sections + (col + 1) % sections
    c = a + sections
    d = b + sections
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return vertices, faces


def grid_box(size, n_per_unit: int, origin=(0.0, 0.0, 0.0)):
    """Closed, outward box surface of ``size`` whole units with ``n_per_unit`` cells per unit.

    Returns
    -------
    vertices : (V, 3) float64
    faces : (12 n² size-products, 3) int64
    """
    lattice = Lattice(n_per_unit, origin)
    faces = box_sheets(lattice, [int(s) * n_per_unit for s in size])
    return lattice.vertices(), faces


def box_sheets(lattice: "Lattice", cells) -> np.ndarray:
    """(F, 3) int64 outward faces of the lattice box [0, cells[0]] × [0, cells[1]] × [0, cells[2]]."""
    faces = []
    for axis in range(3):
        others = [(0, cells[i]) for i in range(3) if i != axis]
        faces.append(lattice.sheet(axis, 0, others, -1))
        faces.append(lattice.sheet(axis, cells[axis], others, +1))
    return np.concatenate(faces)


class Lattice:
    """Vertices on the integer lattice scaled by 1/n, created on demand and shared by sheets.

    ``sheet(axis, index, ranges, sign)`` triangulates the lattice square grid lying in the plane
    ``axis = index`` over the two other axes' index ``ranges``; its normal points along
    ``sign`` × the axis.
    """

    def __init__(self, n_per_unit: int, origin=(0.0, 0.0, 0.0)):
        self.n = n_per_unit
        self.origin = np.asarray(origin, np.float64)
        self.index = {}

    def vertex(self, point) -> int:
        key = tuple(int(p) for p in point)
        if key not in self.index:
            self.index[key] = len(self.index)
        return self.index[key]

    def vertices(self) -> np.ndarray:
        points = np.array(list(self.index.keys()), np.float64).reshape(-1, 3)
        return self.origin + points / self.n

    def sheet(self, axis: int, index: int, ranges, sign: int) -> np.ndarray:
        u_axis, v_axis = [i for i in range(3) if i != axis]
        (u0, u1), (v0, v1) = ranges
        ids = np.empty((u1 - u0 + 1, v1 - v0 + 1), np.int64)
        point = [0, 0, 0]
        point[axis] = index
        for i, u in enumerate(range(u0, u1 + 1)):
            for j, v in enumerate(range(v0, v1 + 1)):
                point[u_axis], point[v_axis] = u, v
                ids[i, j] = self.vertex(point)
        a, b, c, d = ids[:-1, :-1], ids[1:, :-1], ids[1:, 1:], ids[:-1, 1:]
        faces = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
        # (u, v, axis) is right-handed for axis = 0 and 2 and left-handed for axis = 1.
        right_handed = axis != 1
        if (sign > 0) != right_handed:
            faces = faces[:, ::-1]
        return faces
