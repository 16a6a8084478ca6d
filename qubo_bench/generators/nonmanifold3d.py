"""The nonmanifold3d family: a box of cells with internal walls, and fins standing on its top.

Walls and fins share lattice vertices with the box, so their border edges carry three faces
(non-manifold edges). They have no inside or outside: their "true" orientation is a reference
(walls face +x, fins face +y), and ``meta["parts"]`` marks them ``solid: false``.
"""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.generators.common import Part, check_params, compact, finish
from qubo_bench.generators.shapes3d import Lattice, box_sheets

__all__ = ["nonmanifold3d"]


def nonmanifold3d(
    rng: np.random.Generator,
    *,
    walls: int = 2,
    fins: int = 2,
    resolution: int = 4,
    fin_height: float = 0.5,
    flip_prob: float = 0.5,
):
    """A closed box of unit cells in a row, split by internal walls, with vertical fins rising
    from random, disjoint stretches of the top's centre line (edges with three faces).

    There are ``walls + 1`` cells and ``fins`` fins.

    Size knobs: ``resolution`` (cells per unit; 12·r²·(walls+1)-ish faces), ``walls``.
    Difficulty: ``walls``, ``fins``, ``fin_height``, ``flip_prob``.
    """
    check_params(walls=walls, fins=fins, resolution=resolution, flip_prob=flip_prob, fin_height=fin_height)
    r = resolution - resolution % 2  # even, so the top's centre line runs along lattice edges
    lattice = Lattice(r)
    cells = [(walls + 1) * r, r, r]
    parts = [("body", box_sheets(lattice, cells), True)]
    for wall in range(1, walls + 1):
        parts.append((f"wall{wall}", lattice.sheet(0, wall * r, [(0, r), (0, r)], +1), False))
    height = max(1, int(np.round(fin_height * r)))
    slot = cells[0] // max(fins, 1)  # fins get disjoint stretches of the centre line
    if fins and slot < 2:
        raise InputError(f"{fins} fins do not fit on a centre line of {cells[0]} cells (raise resolution)")
    for fin in range(fins):
        length = int(rng.integers(1, slot))
        start = fin * slot + int(rng.integers(0, slot - length))
        parts.append((f"fin{fin + 1}", lattice.sheet(1, r // 2, [(start, start + length), (r, r + height)], +1), False))
    names, face_blocks, solids = zip(*parts)
    vertices, faces = compact(lattice.vertices(), np.concatenate(face_blocks))
    bounds = np.cumsum([0] + [len(f) for f in face_blocks])
    return finish(
        [
            Part(name, vertices if k == 0 else None, faces[bounds[k] : bounds[k + 1]], closed=solid, solid=solid)
            for k, (name, solid) in enumerate(zip(names, solids))
        ],
        rng,
        flip_prob,
    )
