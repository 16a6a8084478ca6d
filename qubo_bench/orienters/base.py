"""The orienter interface: anything that turns an instance into per-face flips.

Orienters are the methods geometry users run today (trimesh, libigl, ray visibility) and the
energy-based ones; they are scored on the same ground truth as the QUBO solvers (MATH.md §8).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.instance import Instance
from qubo_bench.mesh_measures import bounding_box_diagonal
from solvers.component import Component

__all__ = ["Orienter", "OrientResult", "face_flips_between", "extrude_polylines", "surface_of", "surface_flips"]


@dataclass
class OrientResult:
    """What an orienter returns.

    Parameters
    ----------
    flipped : (F,) bool
        True where the orienter reverses the input face.
    wall_time : float
        Seconds spent in :meth:`Orienter.orient` (after any warm-up).
    info : dict
        Orienter-specific details (patch count, energy, stage times, ...).
    """

    flipped: np.ndarray
    wall_time: float
    info: dict = field(default_factory=dict)


class Orienter(Component):
    """Base class: a name, explicit keyword-only parameters, and :meth:`orient`.

    The parameter machinery (``get_params``, ``label``, ``requires``/``check_available``, unknown
    parameters refused) is :class:`solvers.component.Component`'s, shared with the solvers.
    Subclasses set ``name`` and ``dims`` (the dimensions they accept) and implement :meth:`_orient`.
    """

    kind = "orienter"
    dims: tuple[int, ...] = (2, 3)

    @classmethod
    def available(cls) -> tuple[bool, str]:
        """``(True, "")``, or ``(False, reason)`` when an optional dependency is missing."""
        return cls.check_available()

    def orient(self, instance: Instance, *, seed=None) -> OrientResult:
        """Orient ``instance``; returns the flips relative to its faces as given.

        Parameters
        ----------
        instance : Instance
            Geometry to orient; ``truth_flipped`` is never looked at.
        seed : int, optional
            Seed for every random choice the orienter makes.
        """
        ok, reason = self.available()
        if not ok:
            raise InputError(f"orienter {self.name!r} is unavailable: {reason}")
        if instance.dim not in self.dims:
            raise InputError(f"orienter {self.name!r} takes {self.dims}-D geometry, got {instance.dim}-D")
        start = time.perf_counter()
        flipped, info = self._orient(instance, seed)
        wall_time = time.perf_counter() - start
        flipped = np.asarray(flipped, dtype=bool)
        if flipped.shape != (instance.n_faces,):
            raise RuntimeError(f"{self.name}: flips of shape {flipped.shape}, expected ({instance.n_faces},)")
        return OrientResult(flipped, wall_time, info)

    def _orient(self, instance: Instance, seed) -> tuple[np.ndarray, dict]:
        raise NotImplementedError


def face_flips_between(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Which faces of ``after`` run opposite to the same faces of ``before``.

    Parameters
    ----------
    before, after : (F, k) int
        The same faces (same vertex sets, row for row), possibly re-wound or rotated.

    Returns
    -------
    flipped : (F,) bool
        True where ``after[f]`` is not a cyclic rotation of ``before[f]``.
    """
    before = np.asarray(before)
    after = np.asarray(after)
    if before.shape != after.shape:
        raise ValueError(f"face arrays differ in shape: {before.shape} vs {after.shape}")
    same_way = np.zeros(len(before), dtype=bool)
    for shift in range(before.shape[1]):
        same_way |= np.all(np.roll(before, shift, axis=1) == after, axis=1)
    return ~same_way


def extrude_polylines(vertices: np.ndarray, segments: np.ndarray, height: float | None = None):
    """Extrude 2D directed segments into vertical quads, so 3D methods can run on polylines.

    Segment a→b becomes the two triangles (a₀, b₀, b₁) and (a₀, b₁, a₁), where x₀ lies at z = 0
    and x₁ at z = ``height``. Their normal points to the right of a→b, which is the 2D front
    (MATH.md §1), and shared vertices stay shared, so connectivity carries over.

    Parameters
    ----------
    vertices : (V, 2) float
    segments : (F, 2) int
    height : float, optional
        Extrusion height; the bounding-box diagonal by default.

    Returns
    -------
    vertices3 : (2V, 3) float64
    triangles : (2F, 3) int64
        Triangles ``2k`` and ``2k + 1`` come from segment ``k``.
    height : float
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    segments = np.asarray(segments, dtype=np.int64)
    if height is None:
        height = bounding_box_diagonal(vertices) or 1.0
    V = len(vertices)
    vertices3 = np.concatenate(
        [np.column_stack([vertices, np.zeros(V)]), np.column_stack([vertices, np.full(V, height)])]
    )
    a, b = segments[:, 0], segments[:, 1]
    triangles = np.empty((2 * len(segments), 3), dtype=np.int64)
    triangles[0::2] = np.column_stack([a, b, b + V])
    triangles[1::2] = np.column_stack([a, b + V, a + V])
    return vertices3, triangles, height


def surface_of(instance):
    """The triangles a 3D method orients: the instance's own, or its polylines extruded into quads.

    Returns
    -------
    vertices : (V', 3) float
    faces : (F', 3) int
        F' = F in 3D, 2F in 2D (:func:`extrude_polylines`).
    """
    if instance.dim == 2:
        vertices, faces, _ = extrude_polylines(instance.vertices, instance.faces)
        return vertices, faces
    return instance.vertices, instance.faces


def surface_flips(instance, faces, oriented) -> np.ndarray:
    """(F,) bool: the instance's faces that a 3D method reversed, from the faces of
    :func:`surface_of` before and after (both triangles of a segment's quad move together)."""
    flipped = face_flips_between(faces, oriented)
    return flipped[0::2] if instance.dim == 2 else flipped
