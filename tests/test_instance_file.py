"""The instance file: round trip and validation."""

import json
import zipfile

import numpy as np
import pytest

from qubo_bench.errors import InputError
from qubo_bench.instance import Instance, is_instance_file, load_instance, save_instance


def test_round_trip_with_every_field(tmp_path):
    rng = np.random.default_rng(0)
    instance = Instance(
        rng.normal(size=(10, 3)),
        rng.integers(0, 10, size=(7, 3)).astype(np.int32),
        truth_flipped=rng.random(7) < 0.5,
        face_source=np.array([0, 0, 1, 2, 2, 2, 3]),
        meta={"family": "gaps3d", "seed": 4, "params": {"gap": 2, "shape": "torus"}},
    )
    path = tmp_path / "i.npz"
    save_instance(instance, path)
    assert is_instance_file(path)
    again = load_instance(path)
    assert again.vertices.dtype == np.float64 and again.faces.dtype == np.int64
    assert np.array_equal(again.vertices, instance.vertices)
    assert np.array_equal(again.faces, instance.faces)
    assert np.array_equal(again.truth_flipped, instance.truth_flipped)
    assert np.array_equal(again.face_source, instance.face_source)
    assert again.meta == instance.meta and again.family == "gaps3d"
    with np.load(path) as data:
        assert json.loads(str(data["meta"]))["params"]["shape"] == "torus"


def test_round_trip_2d_without_optional_fields(tmp_path):
    instance = Instance(np.array([[0, 0], [1, 0], [1, 1]], float), np.array([[0, 1], [1, 2]]))
    save_instance(instance, tmp_path / "p.npz")
    again = load_instance(tmp_path / "p.npz")
    assert again.dim == 2 and again.truth_flipped is None and again.face_source is None and again.meta == {}


def test_apply_truth_reverses_exactly_the_flipped_faces():
    instance = Instance(np.eye(3), np.array([[0, 1, 2], [2, 1, 0]]), truth_flipped=np.array([False, True]))
    true = instance.with_truth_applied()
    assert true.faces.tolist() == [[0, 1, 2], [0, 1, 2]] and not true.truth_flipped.any()
    with pytest.raises(InputError, match="no ground truth"):
        Instance(np.eye(3), np.array([[0, 1, 2]])).with_truth_applied()


@pytest.mark.parametrize(
    "vertices, faces, message",
    [
        (np.array([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]], "NaN"),
        (np.array([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]]), [[0, 1, 2]], "infinite"),
        (np.eye(3), [[0, 1, 3]], "out of range"),
        (np.eye(3), [[0, -1, 2]], "out of range"),
        (np.eye(3), [[0, 1]], "shape"),
        (np.eye(3), [[0, 1, 2, 0]], "shape"),
        (np.zeros((3, 4)), [[0, 1, 2]], "vertices must have shape"),
        (np.eye(3), np.zeros((0, 3), int), "empty"),
        (np.eye(3), [[0, 1, 2.5]], "integers"),
    ],
)
def test_invalid_geometry_is_an_input_error(vertices, faces, message):
    with pytest.raises(InputError, match=message):
        Instance(vertices, np.asarray(faces))


def test_truth_of_the_wrong_length_is_rejected():
    with pytest.raises(InputError, match="truth_flipped"):
        Instance(np.eye(3), np.array([[0, 1, 2]]), truth_flipped=np.array([True, False]))


def test_files_that_are_not_instances(tmp_path):
    np.savez(tmp_path / "other.npz", Q=np.eye(2))
    assert not is_instance_file(tmp_path / "other.npz")
    with pytest.raises(InputError, match="missing vertices, faces"):
        load_instance(tmp_path / "other.npz")
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04 not really a zip")
    assert not is_instance_file(tmp_path / "broken.npz")
    with pytest.raises(InputError, match="unreadable"):
        load_instance(tmp_path / "broken.npz")
    with pytest.raises(InputError, match="no such file"):
        load_instance(tmp_path / "missing.npz")


def test_bad_arrays_inside_a_file_name_the_file(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, vertices=np.eye(3), faces=np.array([[0, 1, 5]]), meta=np.array("{}"))
    with pytest.raises(InputError, match="bad.npz: face indices out of range"):
        load_instance(path)
    with zipfile.ZipFile(path) as archive:
        assert {"vertices.npy", "faces.npy"} <= set(archive.namelist())
