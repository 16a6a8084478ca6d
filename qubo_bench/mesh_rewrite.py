"""Writing an oriented mesh by editing its source file, so that everything but the orientation survives.

Only the records of flipped polygons change: their corner lists are reversed with the first corner
kept (a fan triangulation from it keeps its diagonals), and the normals they carry are negated.
Everything else is copied unchanged: comments, groups and materials, texture coordinates, colours,
custom properties, the binary layout and every number's spelling.

Normals: an OBJ corner's ``vn`` reference of a flipped polygon points to a negated copy (appended
after the last ``vn`` record); a per-vertex normal (OFF ``NOFF``, PLY ``nx ny nz``) is negated when
most polygons around the vertex are flipped; an STL facet normal is negated with its facet.
"""

from __future__ import annotations

import os
import struct

import numpy as np

from qubo_bench.geometry_io import (
    degenerate_face_mask,
    ply_header,
    read_obj_records,
    read_off_polygons,
    read_ply_polygons,
    reversed_polygon,
    triangulate_polygons,
)
from qubo_bench.instance import Instance

__all__ = ["REWRITE_FORMATS", "can_rewrite", "rewrite_oriented", "CannotRewrite"]

REWRITE_FORMATS = ("obj", "off", "ply", "stl")


class CannotRewrite(Exception):
    """The source cannot be edited in place (the caller falls back to writing the geometry)."""


def _suffix(path: str) -> str:
    return os.path.splitext(os.fspath(path))[1].lower().lstrip(".")


def can_rewrite(source, output, instance: Instance) -> bool:
    """Whether :func:`rewrite_oriented` applies: a 3D mesh written in its own source format."""
    return instance.dim == 3 and _suffix(source) == _suffix(output) and _suffix(source) in REWRITE_FORMATS


def rewrite_oriented(source, output, instance: Instance, faces_flipped: np.ndarray) -> dict:
    """Write ``source`` to ``output`` with the faces ``faces_flipped`` reversed.

    Parameters
    ----------
    source, output : str or path-like
        Same format (OBJ, OFF, PLY ascii or binary, STL ascii or binary).
    instance : Instance
        ``source`` as :func:`qubo_bench.geometry_io.load_geometry` read it (not welded).
    faces_flipped : (F,) bool
        Per triangle of ``instance``; the triangles of one polygon must agree.

    Returns
    -------
    dict
        ``polygons_flipped`` and ``normals_negated``.

    Raises
    ------
    CannotRewrite
        The file does not match ``instance`` row for row, or a polygon's triangles disagree.
    """
    source, output = os.fspath(source), os.fspath(output)
    fmt = _suffix(source)
    if fmt == "stl":
        data = open(source, "rb").read()
        corners, write = _stl(data)
        n_facets = len(corners) // 3
        flips = _polygon_flips(instance, corners, np.arange(3 * n_facets).reshape(-1, 3), np.arange(n_facets),
                               faces_flipped)
        content, normals = write(flips)
    else:
        vertices, polygons = _POLYGONS[fmt](source)
        triangles, polygon_of = triangulate_polygons(polygons) if len(polygons) else (np.zeros((0, 3), int), np.zeros(0, int))
        if not np.array_equal(vertices, instance.vertices):
            raise CannotRewrite("the vertices differ from the file's")
        flips = _polygon_flips(instance, vertices, triangles, polygon_of, faces_flipped)
        content, normals = _EDITORS[fmt](source, polygons, flips, len(vertices))
    with open(output, "wb") as handle:
        handle.write(content)
    return {"polygons_flipped": int(flips.sum()), "normals_negated": int(normals)}


def _polygon_flips(instance, vertices, triangles, polygon_of, faces_flipped) -> np.ndarray:
    """(P,) bool flips of the file's polygons from the flips of the instance's triangles.

    ``vertices`` (V, 3) and ``triangles`` (T, 3) are the file's fan triangulation, ``polygon_of``
    (T,) its polygon per triangle; the instance holds the non-degenerate ones, in order.
    """
    kept = ~degenerate_face_mask(vertices, triangles) if len(triangles) else np.zeros(0, bool)
    if not np.array_equal(vertices[triangles[kept]], instance.vertices[instance.faces]):
        raise CannotRewrite("the faces differ from the file's")
    n_polygons = int(polygon_of.max()) + 1 if len(polygon_of) else 0
    flipped_triangles = np.bincount(polygon_of[kept], weights=faces_flipped, minlength=n_polygons)
    kept_triangles = np.bincount(polygon_of[kept], minlength=n_polygons)
    if np.any((flipped_triangles > 0) & (flipped_triangles < kept_triangles)):
        raise CannotRewrite("the triangles of a polygon disagree about its orientation")
    return flipped_triangles > 0


def _vertex_majority_flipped(polygons, flips: np.ndarray, n_vertices: int) -> np.ndarray:
    """(V,) bool: vertices most of whose polygons are flipped (their normals are negated)."""
    sizes = np.fromiter((len(p) for p in polygons), np.int64, len(polygons))
    corners = np.fromiter((int(i) for p in polygons for i in p), np.int64, int(sizes.sum()))
    vote = np.bincount(corners, weights=np.repeat(np.where(flips, 1.0, -1.0), sizes), minlength=n_vertices)
    return vote > 0


def _negate(token: str) -> str:
    """A number's text, negated without reformatting it."""
    if token.startswith("-"):
        return token[1:]
    return "-" + (token[1:] if token.startswith("+") else token)


# --- OBJ -----------------------------------------------------------------------------------


def _edit_obj(path: str, polygons, flips: np.ndarray, n_vertices: int):
    lines = _read_text(path)
    counts = {"v": 0, "vt": 0, "vn": 0}
    last_normal_line = -1
    parsed = []  # (line number, corner tokens resolved to absolute 1-based indices)
    for number, line in enumerate(lines):
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        if parts[0] in counts:
            counts[parts[0]] += 1
            if parts[0] == "vn":
                last_normal_line = number
        elif parts[0] == "f":
            parsed.append((number, [_absolute_corner(t, counts) for t in parts[1:]]))
    if len(parsed) != len(flips):
        raise CannotRewrite("the OBJ face records do not match")
    normals = [line.split("#", 1)[0].split() for line in lines if line.split()[:1] == ["vn"]]
    negated = {}  # original vn index (1-based) -> index of its negated copy
    for (number, corners), flipped in zip(parsed, flips):
        if not flipped:
            continue
        corners = [list(corner) for corner in reversed_polygon(corners)]  # parsed stays as read
        for corner in corners:
            if len(corner) == 3 and corner[2]:
                original = int(corner[2])
                corner[2] = str(negated.setdefault(original, counts["vn"] + len(negated) + 1))
        lines[number] = _with_tokens(lines[number], ["f"] + ["/".join(c) for c in corners])
    if negated:
        last = lines[last_normal_line]
        newline = last[len(last.rstrip("\r\n")):] or ("\r\n" if lines[0].endswith("\r\n") else "\n")
        extra = "".join("vn " + " ".join(_negate(t) for t in normals[original - 1][1:4]) + newline
                        for original in sorted(negated, key=negated.get))
        lines[last_normal_line] = last + ("" if last.endswith("\n") else newline) + extra
        # later faces that count vn back from the latest one would now reach the copies
        for number, corners in parsed:
            if number > last_normal_line and _counts_normals_back(lines[number]):
                lines[number] = _with_tokens(lines[number], ["f"] + ["/".join(c) for c in corners])
    return "".join(lines).encode("utf-8"), len(negated)


def _counts_normals_back(line: str) -> bool:
    """Whether a face record refers to a normal by a negative (relative) index."""
    corners = line.split("#", 1)[0].split()[1:]
    return any(len(fields) == 3 and fields[2].startswith("-") for fields in (c.split("/") for c in corners))


def _absolute_corner(token: str, counts: dict) -> list:
    """A face corner 'v[/vt[/vn]]' as a list of absolute 1-based indices (text; '' where empty)."""
    fields = token.split("/")
    for k, (field, kind) in enumerate(zip(fields, ("v", "vt", "vn"))):
        if field.startswith("-"):
            fields[k] = str(counts[kind] + int(field) + 1)
    return fields


def _with_tokens(line: str, tokens: list) -> str:
    """``line`` with its tokens replaced, keeping its indentation, trailing space, comment and line ending."""
    content = line.rstrip("\r\n")
    ending = line[len(content):]
    body, hash_, comment = content.partition("#")
    indent = body[: len(body) - len(body.lstrip())]
    space = body[len(body.rstrip()):]
    if hash_:
        return indent + " ".join(tokens) + (space or " ") + hash_ + comment + ending
    return indent + " ".join(tokens) + space + ending


def _split_lines(text: str) -> list:
    """Lines with their endings, split at ``\n`` only (``\r`` and other characters stay in the line)."""
    lines = [line + "\n" for line in text.split("\n")]
    lines[-1] = lines[-1][:-1]
    return lines if lines[-1] else lines[:-1]


def _read_text(path: str) -> list:
    with open(path, encoding="utf-8", newline="") as handle:
        return _split_lines(handle.read())


# --- OFF -----------------------------------------------------------------------------------


def _edit_off(path: str, polygons, flips: np.ndarray, n_vertices: int):
    lines = _read_text(path)
    records = [n for n, line in enumerate(lines) if line.split("#")[0].split()]
    header = lines[records[0]].split("#")[0].split()
    keyword = header[0]  # [ST][C][N][4][n]OFF; a lower-case n is a dimension, not normals
    first_vertex = 1 if len(header) > 1 else 2
    vertex_lines = records[first_vertex : first_vertex + n_vertices]
    face_lines = records[first_vertex + n_vertices : first_vertex + n_vertices + len(polygons)]
    negated = 0
    if "N" in keyword[: -len("OFF")] and "4" not in keyword and "n" not in keyword:
        for vertex in np.nonzero(_vertex_majority_flipped(polygons, flips, n_vertices))[0]:
            number = vertex_lines[vertex]
            tokens = lines[number].split("#")[0].split()
            lines[number] = _with_tokens(lines[number], tokens[:3] + [_negate(t) for t in tokens[3:6]] + tokens[6:])
            negated += 1
    for number, flipped in zip(face_lines, flips):
        if flipped:
            tokens = lines[number].split("#")[0].split()
            count = int(tokens[0])
            corners = reversed_polygon(tokens[1 : count + 1])
            lines[number] = _with_tokens(lines[number], tokens[:1] + corners + tokens[count + 1 :])
    return "".join(lines).encode("utf-8"), negated


# --- PLY -----------------------------------------------------------------------------------

_NORMAL_FIELDS = ("nx", "ny", "nz")


def _edit_ply(path: str, polygons, flips: np.ndarray, n_vertices: int):
    data = open(path, "rb").read()
    body_start = data.index(b"\n", data.find(b"end_header")) + 1
    encoding, elements = ply_header(data[:body_start].decode("ascii").splitlines())
    normal_flips = _vertex_majority_flipped(polygons, flips, n_vertices)
    if encoding == "ascii":
        body, negated = _edit_ply_text(data[body_start:].decode("ascii"), elements, flips, normal_flips)
        return data[:body_start] + body.encode("ascii"), negated
    endian = "<" if encoding == "binary_little_endian" else ">"
    body, negated = _edit_ply_binary(data[body_start:], endian, elements, flips, normal_flips)
    return data[:body_start] + body, negated


def _edit_ply_text(body: str, elements, flips, normal_flips):
    lines = _split_lines(body)
    records = [n for n, line in enumerate(lines) if line.split()]
    at, negated = 0, 0
    for name, count, properties in elements:
        names = [p[0] for p in properties]
        for record in range(count):
            if at >= len(records):
                raise CannotRewrite("the PLY body has fewer records than its header")
            number = records[at]
            at += 1
            if name == "vertex" and normal_flips[record] and set(_NORMAL_FIELDS) <= set(names):
                tokens = lines[number].split()
                if len(tokens) != len(properties):
                    raise CannotRewrite("a PLY vertex record is not one line")
                for field in _NORMAL_FIELDS:
                    tokens[names.index(field)] = _negate(tokens[names.index(field)])
                lines[number] = _with_tokens(lines[number], tokens)
                negated += 1
            elif name == "face" and flips[record]:
                lines[number] = _with_tokens(lines[number], _reversed_ply_face(lines[number].split(), properties))
        if name == "face":
            break  # later elements are copied as they are
    return "".join(lines), negated


def _reversed_ply_face(tokens: list, properties) -> list:
    """A text face record with its vertex index list reversed (first corner kept)."""
    out, at = [], 0
    for prop, _, size in properties:
        if size is None:
            out.append(tokens[at])
            at += 1
            continue
        n = int(tokens[at])
        items = tokens[at + 1 : at + 1 + n]
        out += [tokens[at]] + (reversed_polygon(items) if prop in ("vertex_indices", "vertex_index") else items)
        at += 1 + n
    if at != len(tokens):
        raise CannotRewrite("a PLY face record is not one line")
    return out


def _edit_ply_binary(body: bytes, endian: str, elements, flips, normal_flips):
    out, at, negated = [], 0, 0
    for name, count, properties in elements:
        if all(size is None for _, _, size in properties):
            dtype = np.dtype([(p, endian + kind) for p, kind, _ in properties])
            table = np.frombuffer(body, dtype, count, at).copy()
            at += count * dtype.itemsize
            if name == "vertex" and set(_NORMAL_FIELDS) <= set(dtype.names):
                for field in _NORMAL_FIELDS:
                    table[field][normal_flips] *= -1
                negated = int(normal_flips.sum())
            out.append(table.tobytes())
            continue
        chunk, at = _edit_ply_list_records(body, at, endian, count, properties, flips if name == "face" else None)
        out.append(chunk)
        if name == "face":
            break
    return b"".join(out) + body[at:], negated


def _edit_ply_list_records(body: bytes, at: int, endian: str, count: int, properties, flips):
    """Copy ``count`` binary records that hold lists, reversing vertex lists where ``flips``."""
    uniform = _uniform_list_records(body, at, endian, count, properties)
    if uniform is not None:
        table = uniform.copy()
        if flips is not None:
            for prop, _, size in properties:
                if size is not None and prop in ("vertex_indices", "vertex_index"):
                    items = table[prop]
                    items[flips] = items[flips][:, np.r_[0, items.shape[1] - 1 : 0 : -1]]
        return table.tobytes(), at + table.nbytes
    out = bytearray()
    for record in range(count):
        for prop, kind, size in properties:
            if size is None:
                width = np.dtype(kind).itemsize
                out += body[at : at + width]
                at += width
                continue
            n = int(np.frombuffer(body, endian + size, 1, at)[0])
            width = np.dtype(size).itemsize + n * np.dtype(kind).itemsize
            items = np.frombuffer(body, endian + kind, n, at + np.dtype(size).itemsize)
            out += body[at : at + np.dtype(size).itemsize]
            if flips is not None and flips[record] and prop in ("vertex_indices", "vertex_index"):
                items = items[np.r_[0, n - 1 : 0 : -1]] if n else items
            out += items.tobytes()
            at += width
    if at > len(body):
        raise CannotRewrite("truncated PLY file")
    return bytes(out), at


def _uniform_list_records(body: bytes, at: int, endian: str, count: int, properties):
    """The records as one structured array when every list has the length of the first record's
    (all triangles, all quads), else None. List lengths are fields ``<name>#n``."""
    fields, offset, lengths = [], at, []
    for prop, kind, size in properties:
        if size is None:
            fields.append((prop, endian + kind))
            offset += np.dtype(kind).itemsize
            continue
        if offset + np.dtype(size).itemsize > len(body) or count == 0:
            return None
        n = int(np.frombuffer(body, endian + size, 1, offset)[0])
        lengths.append(n)
        fields += [(prop + "#n", endian + size), (prop, endian + kind, (n,))]
        offset += np.dtype(size).itemsize + n * np.dtype(kind).itemsize
    dtype = np.dtype(fields)
    if min(lengths) == 0 or at + count * dtype.itemsize > len(body):
        return None
    table = np.frombuffer(body, dtype, count, at)
    for prop, _, size in properties:
        if size is not None and np.any(table[prop + "#n"] != table[prop].shape[1]):
            return None
    return table


# --- STL -----------------------------------------------------------------------------------


def _stl(data: bytes):
    """The facets' corners (F, 3, 3) float64 and a writer ``flips -> (bytes, normals negated)``."""
    if len(data) >= 84:
        (count,) = struct.unpack("<I", data[80:84])
        if len(data) == 84 + 50 * count:
            return _stl_binary(data, count)
    return _stl_text(data.decode("ascii", errors="strict"))


def _stl_binary(data: bytes, count: int):
    records = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    table = np.frombuffer(data, records, count, 84).copy()

    def write(flips):
        table["normal"][flips] *= -1
        table["corners"][flips] = table["corners"][flips][:, [0, 2, 1]]
        return data[:84] + table.tobytes(), int(flips.sum())

    return table["corners"].astype(np.float64).reshape(-1, 3), write


def _stl_text(text: str):
    lines = _split_lines(text)
    facets = []  # (normal line, [three vertex lines])
    for number, line in enumerate(lines):
        words = line.split()
        if words[:2] == ["facet", "normal"]:
            facets.append((number, []))
        elif words[:1] == ["vertex"] and facets:
            facets[-1][1].append(number)
    if any(len(corners) != 3 for _, corners in facets):
        raise CannotRewrite("an STL facet does not have three vertices")
    corners = np.array([[float(x) for n in c for x in lines[n].split()[1:4]] for _, c in facets], np.float64)

    def write(flips):
        for (normal, (_, b, c)), flipped in zip(facets, flips):
            if flipped:
                words = lines[normal].split()
                lines[normal] = _with_tokens(lines[normal], words[:2] + [_negate(t) for t in words[2:5]])
                lines[b], lines[c] = _swap_text(lines[b], lines[c])
        return "".join(lines).encode("ascii"), int(np.sum(flips))

    return corners.reshape(-1, 3), write


def _swap_text(first: str, second: str):
    """Swap two lines' content, each keeping its own line ending."""
    def split(line):
        content = line.rstrip("\r\n")
        return content, line[len(content):]

    (a, end_a), (b, end_b) = split(first), split(second)
    return b + end_a, a + end_b


_POLYGONS = {
    "obj": lambda path: read_obj_records(path)[:2],
    "off": read_off_polygons,
    "ply": read_ply_polygons,
}
_EDITORS = {"obj": _edit_obj, "off": _edit_off, "ply": _edit_ply}
