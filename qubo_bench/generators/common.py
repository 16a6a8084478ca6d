"""Building blocks shared by the generators: parts, region cutting, gaps, cracks, random flips.

A generator first builds the geometry in its true orientation (outward, counter-clockwise in 2D)
as a list of :class:`Part`; :func:`finish` joins the parts, flips random patches and records the
ground truth. All randomness comes from the ``rng`` passed in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, dijkstra

from qubo_bench.errors import InputError
from qubo_bench.instance import Instance
from qubo_bench.patches import extract_patches, manifold_adjacency

__all__ = [
    "Part",
    "finish",
    "cut_into_regions",
    "cut_with_gaps",
    "open_gaps",
    "split_vertices_by_region",
    "compact",
    "check_params",
]


@dataclass
class Part:
    """A piece of geometry in its true orientation.

    Attributes
    ----------
    name : str
        What it is ("body", "arm", "wall", ...).
    vertices : (V, d) float64 or None
        None: the faces index the vertex block of the part before (parts sharing vertices).
    faces : (F, d) int64
    closed : bool
        True if the part is a closed curve/surface (it bounds a solid).
    solid : bool
        True if the part belongs to the boundary of the original solid (winding number 1
        inside); False for reference-oriented extras such as walls and fins.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    closed: bool
    solid: bool = True


def finish(parts: list, rng: np.random.Generator, flip_prob: float, **meta) -> Instance:
    """Join parts, flip each patch with probability ``flip_prob`` and record the truth.

    The patches are those :func:`qubo_bench.patches.extract_patches` finds in the true
    orientation (strict mode), so a flip never makes a patch internally inconsistent.

    Returns
    -------
    Instance
        ``truth_flipped`` marks the flipped faces; ``meta["parts"]`` lists each part's name, face
        range ``[start, stop)``, ``closed`` and ``solid``.
    """
    vertex_blocks, face_blocks, described = [], [], []
    block_start = n_vertices = n_faces = 0
    for part in parts:
        if part.vertices is not None:
            block_start = n_vertices
            vertex_blocks.append(np.asarray(part.vertices, np.float64))
            n_vertices += len(part.vertices)
        if len(part.faces) == 0:
            continue
        face_blocks.append(np.asarray(part.faces, np.int64) + block_start)
        described.append(
            {"name": part.name, "faces": [n_faces, n_faces + len(part.faces)], "closed": part.closed, "solid": part.solid}
        )
        n_faces += len(part.faces)
    if not face_blocks:
        raise InputError("the parameters leave no faces at all (gaps too wide?)")
    vertices = np.concatenate(vertex_blocks)
    true_faces = np.concatenate(face_blocks)
    patches = extract_patches((vertices, true_faces), strict=True)
    flipped_patch = rng.random(patches.n_patches) < flip_prob
    truth_flipped = flipped_patch[patches.face_patch]
    faces = np.where(truth_flipped[:, None], true_faces[:, ::-1], true_faces)
    return Instance(vertices, faces, truth_flipped, meta=dict(meta, parts=described))


#: How :func:`check_params` checks a family parameter, by name: counts by their smallest value,
#: shares in [0, 1] (``PROBABILITY``) and lengths > 0 (``POSITIVE``).
PROBABILITY, POSITIVE = "probability", "positive"
PARAMETER_RULES = {
    "faces": 1, "patches": 1, "gap": 1, "pieces": 1, "shapes": 1, "segments": 3, "resolution": 2,
    "open_parts": 0, "closed_parts": 0, "walls": 0, "fins": 0,
    "flip_prob": PROBABILITY, "depth": PROBABILITY, "size": POSITIVE, "fin_height": POSITIVE,
}


def check_params(minimum: dict | None = None, **values) -> None:
    """Check family parameters by :data:`PARAMETER_RULES`, in the order given.

    Parameters
    ----------
    minimum : dict, optional
        Name -> smallest value, where a family needs another bound than the table's.
    **values
        Parameter name -> value.

    Raises
    ------
    InputError
        On the first parameter out of its range.
    """
    for name, value in values.items():
        rule = (minimum or {}).get(name, PARAMETER_RULES[name])
        if rule == PROBABILITY:
            if not 0.0 <= value <= 1.0:
                raise InputError(f"{name} must lie in [0, 1], got {value}")
        elif rule == POSITIVE:
            if value <= 0:
                raise InputError(f"{name} must be positive, got {value}")
        elif value < rule:
            raise InputError(f"{name} must be at least {rule}, got {value}")


def cut_into_regions(vertices: np.ndarray, faces: np.ndarray, n_regions: int, rng: np.random.Generator) -> np.ndarray:
    """Cut a triangle mesh into connected regions grown from random seed faces.

    Regions are the geodesic Voronoi cells of the seeds on the face graph (edges between faces
    sharing a manifold edge, weighted by centroid distance). Every connected component gets at
    least one seed, so there are max(n_regions, n_components) regions.

    Returns
    -------
    region : (F,) int64
    """
    n_faces = len(faces)
    f1, f2, _, _ = manifold_adjacency(faces, len(vertices))
    centroids = vertices[faces].mean(axis=1)
    # Zero weights would mean "no edge" to scipy; a tiny floor keeps coincident centroids joined.
    weights = np.linalg.norm(centroids[f1] - centroids[f2], axis=1) + 1e-12
    graph = coo_matrix((weights, (f1, f2)), shape=(n_faces, n_faces)).tocsr()
    n_components, component = connected_components(graph, directed=False)
    # The faces of every component in increasing order, from one stable sort (not one scan of all
    # faces per component, which is quadratic on meshes of many small pieces).
    by_component = np.argsort(component, kind="stable")
    starts = np.searchsorted(component[by_component], np.arange(n_components + 1))
    seeds = [int(rng.choice(by_component[starts[c] : starts[c + 1]])) for c in range(n_components)]
    unseeded = np.ones(n_faces, bool)
    unseeded[seeds] = False
    others = np.nonzero(unseeded)[0]
    extra = max(0, min(n_regions, n_faces) - n_components)
    seeds = np.concatenate([seeds, rng.choice(others, size=extra, replace=False)]).astype(np.int64)
    _, _, source = dijkstra(graph, directed=False, indices=seeds, return_predecessors=True, min_only=True)
    seed_rank = np.full(n_faces, -1, np.int64)
    seed_rank[seeds] = np.arange(len(seeds))
    return seed_rank[source]


def cut_with_gaps(vertices: np.ndarray, faces: np.ndarray, n_regions: int, rings: int, rng: np.random.Generator):
    """Cut a mesh into regions (:func:`cut_into_regions`) and delete ``rings`` rings of faces along every
    region border (:func:`open_gaps`), so that the patch boundaries lie apart.

    Returns
    -------
    vertices : (V', 3) float64
    faces : (F', 3) int64
        The faces left, indexing only the vertices they use.
    """
    region = cut_into_regions(vertices, faces, n_regions, rng)
    return compact(vertices, faces[open_gaps(faces, region, rings)])


def open_gaps(faces: np.ndarray, region: np.ndarray, rings: int) -> np.ndarray:
    """Faces to keep after deleting ``rings`` rings of faces along every region border.

    The first ring is one-sided: at each vertex shared by several regions, the faces of the
    lowest-numbered region stay and those of the others go. Each further ring adds every face
    touching a deleted one. Afterwards no two regions share a vertex.

    Returns
    -------
    keep : (F,) bool
    """
    n_vertices = int(faces.max()) + 1
    corner_region = np.repeat(region, faces.shape[1])
    lowest = np.full(n_vertices, np.iinfo(np.int64).max)
    highest = np.full(n_vertices, -1)
    np.minimum.at(lowest, faces.ravel(), corner_region)
    np.maximum.at(highest, faces.ravel(), corner_region)
    shared = lowest != highest  # (V,) touched by two or more regions
    deleted = np.any(shared[faces] & (region[:, None] != lowest[faces]), axis=1)
    for _ in range(rings - 1):
        touched = np.zeros(n_vertices, bool)
        touched[faces[deleted].ravel()] = True
        deleted |= touched[faces].any(axis=1)
    return ~deleted


def split_vertices_by_region(faces: np.ndarray, region: np.ndarray):
    """Give every region its own copy of its vertices, so regions share no vertex index.

    Returns
    -------
    faces : (F, k) int64
        Faces indexing the new vertices.
    original_vertex : (V',) int64
        Which input vertex each new vertex copies.
    """
    n_vertices = int(faces.max()) + 1
    keys = np.repeat(region, faces.shape[1]) * np.int64(n_vertices) + faces.ravel()
    unique_keys, new_index = np.unique(keys, return_inverse=True)
    return new_index.reshape(faces.shape), unique_keys % n_vertices


def compact(vertices: np.ndarray, faces: np.ndarray):
    """Drop unreferenced vertices. Returns (vertices (V', d), faces (F, k))."""
    used, new_index = np.unique(faces, return_inverse=True)
    return vertices[used], new_index.reshape(faces.shape)
