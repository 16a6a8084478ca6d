"""Writing an oriented mesh by editing its source: only flipped polygons and their normals change."""

import struct

import numpy as np
import pytest

from qubo_bench.cli import main
from qubo_bench.geometry_io import CannotRewrite, can_rewrite, load_geometry, rewrite_oriented

# A unit cube: 8 vertices, 6 outward quads; quads 2 and 5 are given reversed.
CORNERS = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]]
QUADS = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]
GIVEN = [q[::-1] if k in (2, 5) else q for k, q in enumerate(QUADS)]
FLIPPED_QUADS = np.array([False, False, True, False, False, True])


def canonical(cycle):
    """A cyclic sequence rotated to start at its smallest entry (orientation kept)."""
    k = min(range(len(cycle)), key=cycle.__getitem__)
    return tuple(cycle[k:]) + tuple(cycle[:k])


def oriented_triangles(instance, flipped=None):
    """The triangles as oriented corner cycles (coordinates), sorted: comparable across vertex lists."""
    flipped = np.zeros(instance.n_faces, bool) if flipped is None else flipped
    corners = [list(map(tuple, t)) for t in instance.vertices[instance.faces].tolist()]
    return sorted(canonical(c[::-1]) if fl else canonical(c) for c, fl in zip(corners, flipped))


def rewrite(tmp_path, name, content, flipped_polygons=FLIPPED_QUADS):
    """Write ``content`` to ``name``, flip the given polygons by rewriting, and check the geometry."""
    source = tmp_path / name
    source.write_bytes(content if isinstance(content, bytes) else content.encode())
    out = tmp_path / ("out" + source.suffix)
    given = load_geometry(source)
    source_polygon = given.face_source if given.face_source is not None else np.arange(given.n_faces)
    flipped = np.asarray(flipped_polygons)[source_polygon]
    assert can_rewrite(source, out, given)
    info = rewrite_oriented(source, out, given, flipped)
    written = load_geometry(out)
    if source.suffix != ".stl":  # STL has no vertex list: its corners move with the facets
        np.testing.assert_array_equal(written.vertices, given.vertices)
    assert oriented_triangles(written) == oriented_triangles(given, flipped)
    return out, info


def test_obj_keeps_every_other_line_and_negates_the_flipped_corners_normals(tmp_path):
    normals = [[0, 0, -1], [0, 0, 1], [0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0]]
    lines = ["# a cube", "mtllib cube.mtl", "o cube"]
    lines += [f"v {x}.0 {y}.0 {z}.0" for x, y, z in CORNERS]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    lines += [f"vn {x} {y} {z}" for x, y, z in normals]
    lines += ["usemtl red", "g sides"]
    # face k uses normal k+1, which points opposite to the given winding for the reversed quads
    lines += ["f " + " ".join(f"{v + 1}/{t + 1}/{k + 1}" for t, v in enumerate(q)) + f"  # face {k}"
              for k, q in enumerate(GIVEN)]
    out, info = rewrite(tmp_path, "cube.obj", "\n".join(lines) + "\n")
    written = out.read_text().splitlines()
    assert info == {"polygons_flipped": 2, "normals_negated": 2}
    # untouched lines are identical; two negated normals follow the last vn line
    last_vn = max(n for n, line in enumerate(lines) if line.startswith("vn "))
    assert written[: last_vn + 1] == lines[: last_vn + 1]
    assert written[last_vn + 1 : last_vn + 3] == ["vn -0 1 -0", "vn 1 -0 -0"]  # -(0 -1 0), -(-1 0 0)
    assert written[last_vn + 3 :] != lines[last_vn + 1 :]
    faces = written[last_vn + 5 :]
    for k, line in enumerate(faces):
        if not FLIPPED_QUADS[k]:
            assert line == lines[last_vn + 3 + k]
    # a flipped quad: first corner kept, the rest reversed, normal index -> its negated copy
    assert faces[2] == "f 5/1/7 1/4/7 2/3/7 6/2/7  # face 2"
    assert faces[5] == "f 8/1/8 4/4/8 1/3/8 5/2/8  # face 5"


def test_crlf_endings_trailing_spaces_and_comments_survive(tmp_path):
    lines = ["# made on Windows"] + [f"v {x} {y} {z} " for x, y, z in CORNERS] + ["vn 0 0 1"]
    lines += ["f " + " ".join(f"{v + 1}//1" for v in q) + " \t# quad" for q in GIVEN]
    content = "\r\n".join(lines) + "\r\n"
    out, info = rewrite(tmp_path, "windows.obj", content.encode())
    written = out.read_bytes().decode().split("\r\n")
    assert "\n" not in "".join(written)  # every line still ends in CRLF
    original = content.split("\r\n")
    assert written[:10] == original[:10] and written[10] == "vn -0 -0 -1"
    for k, line in enumerate(written[11:17]):
        assert line == original[10 + k] if not FLIPPED_QUADS[k] else line.endswith("//2 \t# quad")
    assert info["normals_negated"] == 1


def test_obj_relative_indices_are_resolved_where_normals_are_added(tmp_path):
    lines = [f"v {x} {y} {z}" for x, y, z in CORNERS] + ["vn 0 0 1"]
    lines += ["f " + " ".join(f"{v - 8}//-1" for v in q) for q in GIVEN]  # all relative
    out, info = rewrite(tmp_path, "relative.obj", "\n".join(lines) + "\n")
    assert info["normals_negated"] == 1
    text = out.read_text().splitlines()
    assert text[9] == "vn -0 -0 -1"
    assert text[10] == "f " + " ".join(f"{v + 1}//1" for v in GIVEN[0])  # no longer relative to the copy
    assert text[12] == "f 5//2 1//2 2//2 6//2"


def test_off_keeps_colours_and_negates_majority_vertex_normals(tmp_path):
    lines = ["NOFF", "# normals pointing away from the centre", "8 6 12"]
    lines += [f"{x} {y} {z} {2 * x - 1} {2 * y - 1} {2 * z - 1}" for x, y, z in CORNERS]
    lines += [f"4 {' '.join(map(str, q))} 0.5 0.25 1" for q in GIVEN]  # face colours
    # flip quads 1 and 2 (top and front)
    flips = np.array([False, True, True, False, False, False])
    out, info = rewrite(tmp_path, "cube.off", "\n".join(lines) + "\n", flips)
    written = out.read_text().splitlines()
    assert written[:3] == lines[:3]
    # vertices 4 and 5 have two of their three quads flipped: their normals are negated
    assert written[3 + 4] == "0 0 1 1 1 -1" and written[3 + 5] == "1 0 1 -1 1 -1"
    assert [written[3 + v] for v in (0, 1, 2, 3, 6, 7)] == [lines[3 + v] for v in (0, 1, 2, 3, 6, 7)]
    assert info["normals_negated"] == 2
    assert written[3 + 8 + 1] == "4 4 7 6 5 0.5 0.25 1"
    assert written[3 + 8 + 0] == lines[3 + 8 + 0]


def ply_header(encoding, n_faces=6):
    return (f"ply\nformat {encoding} 1.0\ncomment made by a test\nelement vertex 8\nproperty float x\nproperty float y\n"
            "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
            f"element face {n_faces}\nproperty list uchar int vertex_indices\nproperty uchar quality\n"
            "element material 1\nproperty uchar shade\nend_header\n")


def test_ply_ascii_keeps_properties_and_later_elements(tmp_path):
    body = "".join(f"{x} {y} {z} {2 * x - 1} {2 * y - 1} {2 * z - 1} {10 * v}\n" for v, (x, y, z) in enumerate(CORNERS))
    body += "".join(f"4 {' '.join(map(str, q))} {k}\n" for k, q in enumerate(GIVEN))
    body += "7\n"
    out, info = rewrite(tmp_path, "cube.ply", ply_header("ascii") + body)
    written = out.read_text()
    assert written.startswith(ply_header("ascii"))
    faces = written.splitlines()[-7:-1]
    assert faces[2] == "4 4 0 1 5 2" and faces[5] == "4 7 3 0 4 5" and faces[0] == "4 0 3 2 1 0"
    assert written.endswith("\n7\n")
    # vertices 0 and 4 lie on both flipped quads (two of their three): their normals are negated
    vertices = written.splitlines()[-15:-7]
    assert vertices[0] == "0 0 0 1 1 1 0" and vertices[4] == "0 0 1 1 1 -1 40"
    assert vertices[1] == "1 0 0 1 -1 -1 10"
    assert info["normals_negated"] == 2


@pytest.mark.parametrize("endian", ["<", ">"])
def test_ply_binary_reverses_lists_in_place(tmp_path, endian):
    encoding = "binary_little_endian" if endian == "<" else "binary_big_endian"
    vertex = np.dtype([(name, endian + "f4") for name in ("x", "y", "z", "nx", "ny", "nz")] + [("red", "u1")])
    table = np.zeros(8, vertex)
    for k, name in enumerate("xyz"):
        table[name] = np.array(CORNERS)[:, k]
        table["n" + name] = 2 * np.array(CORNERS)[:, k] - 1
    table["red"] = np.arange(8) * 10
    face = np.dtype([("n", "u1"), ("v", endian + "i4", (4,)), ("quality", "u1")])
    faces = np.zeros(6, face)
    faces["n"], faces["v"], faces["quality"] = 4, GIVEN, np.arange(6)
    # flip quads 1 and 2: vertices 4 and 5 have two of three quads flipped
    flips = np.array([False, True, True, False, False, False])
    content = ply_header(encoding).encode() + table.tobytes() + faces.tobytes() + b"\x07"
    out, info = rewrite(tmp_path, "cube.ply", content, flips)
    data = out.read_bytes()
    start = len(ply_header(encoding))
    written = np.frombuffer(data, vertex, 8, start)
    expected = table.copy()
    for name in ("nx", "ny", "nz"):
        expected[name][[4, 5]] *= -1
    np.testing.assert_array_equal(written, expected)
    written_faces = np.frombuffer(data, face, 6, start + table.nbytes)
    np.testing.assert_array_equal(written_faces["quality"], np.arange(6))
    np.testing.assert_array_equal(written_faces["v"][1], [4, 7, 6, 5])
    np.testing.assert_array_equal(written_faces["v"][0], GIVEN[0])
    assert data.endswith(b"\x07") and len(data) == len(content)
    assert info["normals_negated"] == 2


def test_ply_binary_with_mixed_polygon_sizes(tmp_path):
    polygons = [[0, 3, 2], [0, 2, 1]] + GIVEN[1:]  # the bottom quad as two triangles
    flips = np.array([True, True, False, True, False, False, True])
    vertex = np.array(CORNERS, "<f4").tobytes()
    faces = b"".join(struct.pack(f"<B{len(p)}iB", len(p), *p, k) for k, p in enumerate(polygons))
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
              "property float z\nelement face 7\nproperty list uchar int vertex_indices\nproperty uchar quality\n"
              "end_header\n").encode()
    out, info = rewrite(tmp_path, "mixed.ply", header + vertex + faces, flips)
    expected = [p[:1] + p[:0:-1] if f else p for p, f in zip(polygons, flips)]
    assert out.read_bytes() == header + vertex + b"".join(
        struct.pack(f"<B{len(p)}iB", len(p), *p, k) for k, p in enumerate(expected))
    assert info == {"polygons_flipped": 4, "normals_negated": 0}


def cube_triangles():
    """The given quads fan-triangulated: (12, 3) corner indices, and the quad of each."""
    triangles = [[q[0], q[i], q[i + 1]] for q in GIVEN for i in (1, 2)]
    return np.array(triangles), np.repeat(np.arange(6), 2)


def test_stl_binary_keeps_header_and_attribute_bytes(tmp_path):
    triangles, quad = cube_triangles()
    records = b"".join(struct.pack("<12fH", 0.0, 0.0, float(k), *np.array(CORNERS, float)[t].ravel(), 1000 + k)
                       for k, t in enumerate(triangles))
    content = b"solid cube, binary".ljust(80, b" ") + struct.pack("<I", len(triangles)) + records
    out, info = rewrite(tmp_path, "cube.stl", content, FLIPPED_QUADS[quad])
    data = out.read_bytes()
    assert data[:84] == content[:84] and len(data) == len(content)
    for k in range(len(triangles)):
        values = struct.unpack("<12fH", data[84 + 50 * k : 134 + 50 * k])
        original = struct.unpack("<12fH", content[84 + 50 * k : 134 + 50 * k])
        assert values[12] == 1000 + k
        if FLIPPED_QUADS[quad[k]]:
            assert values[2] == -k and values[3:6] == original[3:6]
            assert values[6:9] == original[9:12] and values[9:12] == original[6:9]
        else:
            assert values == original


def test_stl_ascii_negates_normals_and_swaps_two_corners(tmp_path):
    triangles, quad = cube_triangles()
    lines = ["solid cube"]
    for t in triangles:
        lines += ["  facet normal 0 0 1", "    outer loop"]
        lines += [f"      vertex {x} {y} {z}" for x, y, z in np.array(CORNERS)[t].tolist()]
        lines += ["    endloop", "  endfacet"]
    lines.append("endsolid cube")
    out, _ = rewrite(tmp_path, "cube.stl", "\n".join(lines) + "\n", FLIPPED_QUADS[quad])
    written = out.read_text().splitlines()
    for k in range(len(triangles)):
        block, original = written[1 + 7 * k : 8 + 7 * k], lines[1 + 7 * k : 8 + 7 * k]
        if FLIPPED_QUADS[quad[k]]:
            assert block[0] == "  facet normal -0 -0 -1"
            assert block[2:5] == [original[2], original[4], original[3]]
        else:
            assert block == original


def test_degenerate_polygons_are_copied_unchanged(tmp_path):
    lines = [f"v {x} {y} {z}" for x, y, z in CORNERS]
    lines += ["f " + " ".join(str(v + 1) for v in q) for q in GIVEN] + ["f 1 1 2"]
    out, info = rewrite(tmp_path, "degenerate.obj", "\n".join(lines) + "\n", list(FLIPPED_QUADS) + [False])
    assert out.read_text().splitlines()[-1] == "f 1 1 2"
    assert info["polygons_flipped"] == 2


def test_a_file_that_does_not_match_the_instance_is_refused(tmp_path):
    source = tmp_path / "cube.obj"
    source.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in CORNERS)
                      + "".join("f " + " ".join(str(v + 1) for v in q) + "\n" for q in GIVEN))
    given = load_geometry(source)
    other = tmp_path / "other.obj"
    other.write_text(source.read_text().replace("f 1 4 3 2", "f 1 2 3 4"))
    with pytest.raises(CannotRewrite):
        rewrite_oriented(other, tmp_path / "out.obj", given, np.zeros(given.n_faces, bool))
    half = np.zeros(given.n_faces, bool)
    half[0] = True  # one triangle of quad 0 only
    with pytest.raises(CannotRewrite):
        rewrite_oriented(source, tmp_path / "out.obj", given, half)
    assert not can_rewrite(source, tmp_path / "out.ply", given)


def test_orient_keeps_obj_attributes_and_reports_it(tmp_path, capsys):
    lines = [f"v {x} {y} {z}" for x, y, z in CORNERS] + ["vt 0.5 0.5", "vn 0 0 1", "s 1"]
    lines += ["f " + " ".join(f"{v + 1}/1/1" for v in q) for q in GIVEN]
    source = tmp_path / "cube.obj"
    source.write_text("\n".join(lines) + "\n")
    assert main(["orient", str(source), "-o", str(tmp_path / "out.obj")]) == 0
    assert "everything else kept" in capsys.readouterr().out
    written = (tmp_path / "out.obj").read_text().splitlines()
    assert written[:10] == lines[:10] and written[10] == "vn -0 -0 -1" and written[11] == "s 1"
    assert written[12:] != lines[11:]
    assert main(["orient", str(source), "-o", str(tmp_path / "out.ply")]) == 0
    assert "vertices and polygons only" in capsys.readouterr().out
