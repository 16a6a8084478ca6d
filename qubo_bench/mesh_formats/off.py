"""OFF: reader, writer and in-place editor (ASCII OFF, NOFF normals negated by vertex majority).
"""

from __future__ import annotations

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.mesh_formats.polygons import index_text, vertex_text, negate_number, read_lines, reversed_polygon, vertex_majority_flipped, with_tokens

__all__ = ['read_off_polygons', 'off_text', 'edit_off']


def read_off_polygons(path: str):
    """Vertices (V, 3) float64 and polygons (list of lists of int) of an ASCII OFF file."""
    with open(path, encoding="utf-8", errors="strict") as handle:
        tokens_per_line = [line.split("#")[0].split() for line in handle]
    lines = [t for t in tokens_per_line if t]
    if not lines or not lines[0][0].upper().endswith("OFF"):
        raise InputError("not an OFF file (missing OFF header)")
    header = lines[0][1:] if len(lines[0]) > 1 else lines[1]
    body = lines[1:] if len(lines[0]) > 1 else lines[2:]
    n_vertices, n_faces = int(header[0]), int(header[1])
    if len(body) < n_vertices + n_faces:
        raise InputError(f"truncated OFF file: expected {n_vertices} vertices and {n_faces} faces")
    vertices = np.array([[float(x) for x in line[:3]] for line in body[:n_vertices]], np.float64)
    polygons = []
    for line in body[n_vertices : n_vertices + n_faces]:
        count = int(line[0])
        if len(line) < count + 1:
            raise InputError(f"OFF face declares {count} vertices but lists {len(line) - 1}")
        polygons.append([int(i) for i in line[1 : count + 1]])
    return vertices.reshape(-1, 3), polygons


def off_text(vertices: np.ndarray, polygons) -> str:
    return f"OFF\n{len(vertices)} {len(polygons)} 0\n" + vertex_text(vertices) + index_text(polygons, count_prefix=True)


def edit_off(path: str, polygons, flips: np.ndarray, n_vertices: int):
    lines = read_lines(path)
    records = [n for n, line in enumerate(lines) if line.split("#")[0].split()]
    header = lines[records[0]].split("#")[0].split()
    keyword = header[0]  # [ST][C][N][4][n]OFF; a lower-case n is a dimension, not normals
    first_vertex = 1 if len(header) > 1 else 2
    vertex_lines = records[first_vertex : first_vertex + n_vertices]
    face_lines = records[first_vertex + n_vertices : first_vertex + n_vertices + len(polygons)]
    negated = 0
    if "N" in keyword[: -len("OFF")] and "4" not in keyword and "n" not in keyword:
        for vertex in np.nonzero(vertex_majority_flipped(polygons, flips, n_vertices))[0]:
            number = vertex_lines[vertex]
            tokens = lines[number].split("#")[0].split()
            lines[number] = with_tokens(lines[number], tokens[:3] + [negate_number(t) for t in tokens[3:6]] + tokens[6:])
            negated += 1
    for number, flipped in zip(face_lines, flips):
        if flipped:
            tokens = lines[number].split("#")[0].split()
            count = int(tokens[0])
            corners = reversed_polygon(tokens[1 : count + 1])
            lines[number] = with_tokens(lines[number], tokens[:1] + corners + tokens[count + 1 :])
    return "".join(lines).encode("utf-8"), negated
