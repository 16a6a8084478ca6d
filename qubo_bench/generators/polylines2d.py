"""2D families: gaps2d (one outline with missing pieces), torso2d (the paper's failure figure)
and random2d (many polylines from several shapes)."""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.generators.common import Part, check_params, finish
from qubo_bench.generators.shapes2d import OUTLINES, cut_outline, outline, torso_outline

__all__ = ["gaps2d", "torso2d", "random2d"]


def _polyline_part(name: str, points: np.ndarray, closed: bool = False, solid: bool = True) -> Part:
    """A polyline through ``points`` (L, 2); a closed one repeats its first point at the end."""
    n = len(points) - 1 if closed else len(points)
    index = np.arange(len(points) - 1)
    segments = np.stack([index, (index + 1) % n], axis=1)
    return Part(name, points[:n], segments, closed=closed, solid=solid)


def _pieces_parts(name: str, pieces: list) -> list:
    closed = len(pieces) == 1 and np.array_equal(pieces[0][0], pieces[0][-1])
    return [_polyline_part(f"{name}{k + 1}", piece, closed=closed) for k, piece in enumerate(pieces)]


def gaps2d(
    rng: np.random.Generator,
    *,
    shape: str = "circle",
    segments: int = 64,
    pieces: int = 4,
    gap: int = 1,
    flip_prob: float = 0.5,
):
    """A closed outline (circle, star or random polygon) cut into pieces, with a few segments
    missing at each cut; random pieces flipped.

    Size knobs: ``segments``, ``pieces``. Difficulty: ``gap``, ``flip_prob``.
    """
    check_params({"gap": 0}, segments=segments, pieces=pieces, gap=gap, flip_prob=flip_prob)
    points = outline(shape, segments, rng)
    return finish(_pieces_parts("piece", cut_outline(points, pieces, gap, rng)), rng, flip_prob)


def torso2d(
    rng: np.random.Generator,
    *,
    segments: int = 96,
    pieces: int = 4,
    gap: int = 2,
    attachment_size: float = 0.12,
    attachment_offset: float = 0.0,
    flip_prob: float = 0.5,
):
    """A torso outline (about 2 high) cut into pieces with gaps, plus two small open arcs
    attached at the shoulder and at the side, as in the paper's failure figure.

    Each attachment is a half-ellipse bulging outward whose two endpoints lie on the torso outline
    (moved inward by ``attachment_offset`` × the torso height; negative moves them out). Its true
    direction continues the body's counter-clockwise direction, i.e. it is the outside of a small
    object stuck onto the torso.

    Size knobs: ``segments``, ``pieces``. Difficulty: ``attachment_size`` (arc chord as a fraction
    of the torso height; smaller is harder), ``attachment_offset``, ``gap``, ``flip_prob``.
    """
    check_params({"segments": 24, "gap": 0}, segments=segments, pieces=pieces, gap=gap, flip_prob=flip_prob)
    if not 0 < attachment_size < 0.5:
        raise InputError(f"attachment_size must lie in (0, 0.5), got {attachment_size}")
    points = torso_outline(segments)
    n = len(points)
    height = float(np.ptp(points[:, 1]))
    # Shoulder: the outline point with the largest x above the chest; side: at the waist.
    upper = points[:, 1] > 0.4
    shoulder = np.nonzero(upper)[0][np.argmax(points[upper, 0])]
    side_range = np.abs(points[:, 1] + 0.2) < 0.15
    side = np.nonzero(side_range & (points[:, 0] < 0))[0]
    side = side[np.argmin(points[side, 0])]
    step = float(np.linalg.norm(points[1] - points[0]))  # the outline is evenly spaced
    half = max(1, int(np.round(attachment_size * height / (2 * step))))  # chord = 2·half segments
    # The body stays whole under each attachment (and one segment beyond), so that the small
    # part is attached to a large one, as in the paper's figure.
    under = np.zeros(n, bool)
    for at in (shoulder, side):
        under[(at + np.arange(-half - 1, half + 1)) % n] = True
    parts = _pieces_parts("body", cut_outline(points, pieces, gap, rng, keep=under))
    for name, at in (("shoulder", shoulder), ("side", side)):
        parts.append(_attachment(name, points, at, half, attachment_offset * height))
    return finish(parts, rng, flip_prob)


def _attachment(name: str, outline_points: np.ndarray, at: int, half: int, offset: float, n_arc: int = 9) -> Part:
    """A half-ellipse from outline point ``at - half`` to ``at + half``, bulging outward."""
    n = len(outline_points)
    a, b = outline_points[(at - half) % n], outline_points[(at + half) % n]
    along = (b - a) / np.linalg.norm(b - a)
    outward = np.array([along[1], -along[0]])  # right of the CCW direction of travel
    a, b = a - offset * outward, b - offset * outward
    t = np.linspace(np.pi, 0, n_arc)
    centre = (a + b) / 2
    half_chord = np.linalg.norm(b - a) / 2
    arc = centre + half_chord * np.cos(t)[:, None] * along + 0.8 * half_chord * np.sin(t)[:, None] * outward
    return _polyline_part(name, arc, solid=False)


def random2d(
    rng: np.random.Generator,
    *,
    shapes: int = 4,
    segments: int = 48,
    pieces: int = 3,
    gap: int = 1,
    flip_prob: float = 0.5,
):
    """Several random outlines (circles, stars, random polygons) of random size, each cut into
    pieces with gaps, placed apart on a jittered grid; random pieces flipped.

    Size knobs: ``shapes``, ``segments`` (per shape), ``pieces`` (per shape). Difficulty: ``gap``,
    ``flip_prob``.
    """
    check_params({"gap": 0}, shapes=shapes, segments=segments, pieces=pieces, gap=gap, flip_prob=flip_prob)
    columns = int(np.ceil(np.sqrt(shapes)))
    parts = []
    for k in range(shapes):
        kind = OUTLINES[int(rng.integers(len(OUTLINES)))]
        scale = rng.uniform(0.35, 0.75)  # at most 1.05 across: shapes in cells 3 apart never touch
        cell = np.array([k % columns, k // columns], np.float64) * 3.0
        centre = cell + rng.uniform(-0.4, 0.4, size=2)
        points = centre + scale * outline(kind, segments, rng)
        parts += _pieces_parts(f"{kind}{k + 1}_", cut_outline(points, pieces, gap, rng))
    return finish(parts, rng, flip_prob)
