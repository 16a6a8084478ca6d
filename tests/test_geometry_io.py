"""Reading and writing meshes and polylines: polygons, soups, welding, SVG, degenerate faces, errors."""

import logging

import numpy as np
import pytest

from qubo_bench.errors import InputError
from qubo_bench.geometry_io import load_geometry, write_geometry
from qubo_bench.mesh_formats.polygons import triangulate_polygons
from qubo_bench.mesh_measures import weld_vertices
from qubo_bench.instance import Instance, save_instance
from qubo_bench.patches import extract_patches

CUBE_OBJ = """# unit cube, outward quads
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2/1 3/1 7/1 6/1
f 3 4 8 7
f -5 -8 -4 -1
"""
CUBE_QUADS = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [1, 2, 6, 5], [2, 3, 7, 6], [3, 0, 4, 7]]


@pytest.fixture
def cube_obj(tmp_path):
    path = tmp_path / "cube.obj"
    path.write_text(CUBE_OBJ)
    return path


def polygons_of(path):
    """Face records of an OBJ/OFF/PLY text file as 0-based vertex lists."""
    text = path.read_text().splitlines()
    if path.suffix == ".obj":
        return [[int(i) - 1 for i in line.split()[1:]] for line in text if line.startswith("f ")]
    start = text.index("end_header") + 1 if path.suffix == ".ply" else 2
    n_vertices = int(text[2].split()[-1]) if path.suffix == ".ply" else int(text[1].split()[0])
    return [[int(i) for i in line.split()[1:]] for line in text[start + n_vertices :]]


def same_cycle(a, b):
    return len(a) == len(b) and any(list(np.roll(a, k)) == list(b) for k in range(len(a)))


def test_obj_quads_are_triangulated_with_their_source(cube_obj):
    cube = load_geometry(cube_obj)
    assert cube.n_faces == 12 and cube.face_source.tolist() == np.repeat(np.arange(6), 2).tolist()
    patches = extract_patches(cube)
    assert patches.n_patches == 1 and patches.n_boundary_edges == 0 and not patches.patch_flip.any()


@pytest.mark.parametrize("suffix", ["obj", "off", "ply"])
def test_polygons_are_written_back_with_flips(cube_obj, tmp_path, suffix):
    cube = load_geometry(cube_obj)
    flipped = np.isin(cube.face_source, [1, 4])
    out = tmp_path / f"out.{suffix}"
    write_geometry(cube, out, faces_flipped=flipped)
    written = polygons_of(out)
    assert len(written) == 6
    for k, (polygon, quad) in enumerate(zip(written, CUBE_QUADS)):
        assert same_cycle(polygon, quad[::-1] if k in (1, 4) else quad)
    again = load_geometry(out)
    assert np.allclose(again.vertices, cube.vertices)
    assert np.array_equal(again.face_source, cube.face_source)
    expected = np.where(flipped[:, None], cube.faces[:, ::-1], cube.faces)
    assert extract_patches(again, strict=True).n_patches == extract_patches(Instance(cube.vertices, expected), strict=True).n_patches == 2


def test_polygon_whose_triangles_disagree_is_written_as_triangles(cube_obj, tmp_path):
    cube = load_geometry(cube_obj)
    flipped = np.zeros(12, bool)
    flipped[0] = True
    write_geometry(cube, tmp_path / "out.obj", faces_flipped=flipped)
    assert len(polygons_of(tmp_path / "out.obj")) == 7


def test_fan_triangulation():
    triangles, source = triangulate_polygons([[0, 1, 2], [3, 4, 5, 6, 7]])
    assert triangles.tolist() == [[0, 1, 2], [3, 4, 5], [3, 5, 6], [3, 6, 7]]
    assert source.tolist() == [0, 1, 1, 1]


def test_stl_soup_stays_a_soup_unless_welded(cube_obj, tmp_path):
    write_geometry(load_geometry(cube_obj), tmp_path / "cube.stl")
    soup = load_geometry(tmp_path / "cube.stl")
    assert soup.n_faces == 12 and len(soup.vertices) == 36
    assert extract_patches(soup).n_patches == 12
    welded = load_geometry(tmp_path / "cube.stl", weld=1e-6)
    assert len(welded.vertices) == 8 and welded.meta["weld"] == 1e-6
    assert extract_patches(welded).n_patches == 1


def test_weld_tolerance_is_relative_to_the_diagonal():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-4, 0, 0], [0, -1, 0]], float)
    instance = Instance(vertices, np.array([[0, 1, 2], [3, 4, 1]]))
    diagonal = np.linalg.norm(np.ptp(vertices, axis=0))
    assert len(weld_vertices(instance, 2e-4 / diagonal).vertices) == 4
    assert len(weld_vertices(instance, 0.5e-4 / diagonal).vertices) == 5
    with pytest.raises(InputError):
        weld_vertices(instance, -1.0)


def test_weld_that_collapses_faces_drops_them_as_degenerate(tmp_path, caplog):
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-9, 0, 0]], float)
    path = tmp_path / "sliver.npz"
    save_instance(Instance(vertices, np.array([[0, 1, 2], [0, 3, 2]])), path)
    with caplog.at_level(logging.WARNING):
        welded = load_geometry(path, weld=1e-6)
    assert welded.n_faces == 1 and welded.meta["degenerate_faces_dropped"] == 1
    assert "dropped 1 degenerate" in caplog.text


def test_degenerate_faces_are_dropped_with_a_warning_and_counted(tmp_path, caplog):
    path = tmp_path / "bad.obj"
    path.write_text(CUBE_OBJ + "f 1 1 2\nf 1 2 2 3\nv 2 0 0\nf 1 2 9\n")
    with caplog.at_level(logging.WARNING):
        cube = load_geometry(path)
    # The repeated-vertex triangle, one triangle of the quad 1 2 2 3, and the collinear triangle.
    assert cube.meta["degenerate_faces_dropped"] == 3
    assert cube.n_faces == 13 and len(cube.face_source) == 13
    assert "dropped 3 degenerate face(s)" in caplog.text
    assert len(caplog.records) == 1


def test_svg_paths_and_polylines(tmp_path):
    path = tmp_path / "drawing.svg"
    path.write_text(
        '<svg xmlns="http://www.w3.org/2000/svg">'
        '<path d="M 0 0 L 10 0 L 10 10 Z"/>'
        '<polyline points="20,0 25,5 30,0"/>'
        '<path d="M 40 0 C 45 10 50 10 55 0"/>'
        "</svg>"
    )
    drawing = load_geometry(path)
    assert drawing.dim == 2
    patches = extract_patches(drawing)
    assert patches.n_patches == 3
    closed = patches.face_patch[0]
    assert np.count_nonzero(patches.face_patch == closed) == 3
    assert closed not in patches.endpoint_patch  # "Z" closes the triangle
    assert patches.n_boundary_edges == 4


def test_svg_round_trip_of_a_2d_instance(tmp_path):
    angles = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    vertices = np.column_stack([np.cos(angles), np.sin(angles)]) * 3.7 + 0.25
    segments = np.array([[i, i + 1] for i in range(8)] + [[10, 9], [11, 10]])
    instance = Instance(vertices, segments)
    flipped = np.zeros(10, bool)
    flipped[-2:] = True
    write_geometry(instance, tmp_path / "ring.svg", faces_flipped=flipped)
    again = load_geometry(tmp_path / "ring.svg")
    used = vertices[np.unique(segments)]
    assert np.allclose(np.sort(again.vertices, axis=0), np.sort(used, axis=0))
    back = {tuple(np.round(again.vertices[s].ravel(), 9)) for s in again.faces}
    expected = np.where(flipped[:, None], segments[:, ::-1], segments)
    assert back == {tuple(np.round(vertices[s].ravel(), 9)) for s in expected}


def test_2d_obj_export_uses_line_elements(tmp_path):
    instance = Instance(np.array([[0, 0], [1, 0], [1, 1]], float), np.array([[0, 1], [1, 2]]))
    write_geometry(instance, tmp_path / "lines.obj")
    lines = (tmp_path / "lines.obj").read_text().splitlines()
    assert lines.count("l 1 2") == 1 and lines.count("l 2 3") == 1
    again = load_geometry(tmp_path / "lines.obj")
    assert again.dim == 2 and np.array_equal(again.faces, instance.faces)
    assert np.array_equal(again.vertices, instance.vertices)


def test_write_refuses_mismatched_dimension_and_format(tmp_path):
    square = Instance(np.array([[0, 0], [1, 0]], float), np.array([[0, 1]]))
    with pytest.raises(InputError, match="2D"):
        write_geometry(square, tmp_path / "x.stl")
    cube = Instance(np.eye(3), np.array([[0, 1, 2]]))
    with pytest.raises(InputError, match="3D"):
        write_geometry(cube, tmp_path / "x.svg")
    with pytest.raises(InputError, match="cannot write"):
        write_geometry(cube, tmp_path / "x.xyz")
    with pytest.raises(InputError, match="faces_flipped"):
        write_geometry(cube, tmp_path / "x.obj", faces_flipped=np.zeros(3, bool))


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "NaN"),
        ("inf.off", "OFF\n3 1 0\ninf 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "NaN or infinite"),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "out of range"),
        ("empty.obj", "v 0 0 0\nv 1 0 0\n", "empty"),
        ("garbage.obj", "v 0 zero 0\n", "unreadable"),
        ("short.off", "OFF\n3 1 0\n0 0 0\n", "truncated"),
        ("short.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n", "truncated PLY"),
        ("notoff.off", "hello\n", "OFF header"),
        ("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "at least 3"),
        ("binary.ply", "\x00\x01garbage", "not a PLY file"),
        ("drawing.svg", "<svg", "unreadable"),
        ("model.xyz", "1 2 3\n", "unknown format"),
        ("noext", "1 2 3\n", "no file suffix"),
    ],
)
def test_bad_files_raise_one_clear_input_error(tmp_path, name, text, message):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError, match=message) as error:
        load_geometry(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_geometry(tmp_path / "missing.obj")
    with pytest.raises(InputError, match="not a regular file"):
        load_geometry(tmp_path)


def binary_ply(path, vertices, polygons, endian="<", face_colour=False):
    tag = "little" if endian == "<" else "big"
    header = [
        "ply",
        f"format binary_{tag}_endian 1.0",
        f"element vertex {len(vertices)}",
        "property float x",
        "property float y",
        "property float z",
        f"element face {len(polygons)}",
        "property list uchar int vertex_indices",
    ]
    header += ["property uchar red"] if face_colour else []
    body = np.asarray(vertices, endian + "f4").tobytes()
    for polygon in polygons:
        body += np.uint8(len(polygon)).tobytes() + np.asarray(polygon, endian + "i4").tobytes()
        body += b"\x07" if face_colour else b""
    path.write_bytes(("\n".join(header + ["end_header"]) + "\n").encode() + body)


@pytest.mark.parametrize("endian", ["<", ">"])
@pytest.mark.parametrize("face_colour", [False, True])
@pytest.mark.parametrize("polygons", [[[0, 3, 2, 1], [1, 2, 4]], [[0, 3, 2, 1], [1, 4, 2, 0]]])
def test_binary_ply_polygons_of_any_size(tmp_path, endian, face_colour, polygons):
    vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]]
    binary_ply(tmp_path / "p.ply", vertices, polygons, endian, face_colour)
    mesh = load_geometry(tmp_path / "p.ply")
    assert np.allclose(mesh.vertices, vertices)
    expected, source = triangulate_polygons(polygons)
    assert np.array_equal(mesh.faces, expected) and np.array_equal(mesh.face_source, source)


def test_truncated_binary_ply_is_unreadable(tmp_path):
    binary_ply(tmp_path / "p.ply", [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    data = (tmp_path / "p.ply").read_bytes()
    (tmp_path / "p.ply").write_bytes(data[:-5])
    with pytest.raises(InputError, match="p.ply"):
        load_geometry(tmp_path / "p.ply")


def test_trimesh_written_ply_and_glb_read_back(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    for name in ("s.ply", "s.glb"):
        sphere.export(tmp_path / name)
        mesh = load_geometry(tmp_path / name)
        assert mesh.n_faces == len(sphere.faces) and mesh.face_source is None
        assert extract_patches(mesh).n_patches == 1
