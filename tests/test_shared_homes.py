"""The one home of each shared job: value convention, JSON cleaning, mesh measures, the component
base shared by solvers and orienters, the random problem generator."""

import ast
import glob
import json
import math
import os

import numpy as np
import pytest

from qubo_bench import mesh_measures
from qubo_bench.cli import main
from qubo_bench.orienters import ORIENTERS, get_orienter
from qubo_bench.scoring import format_table
from qubo_bench.values import csv_cell, json_safe, text_cell
from solvers.params import ParameterError
from solvers.component import Component
from solvers.random_problems import random_ising_problem


def test_one_value_convention_for_text_csv_and_json():
    assert [text_cell(v) for v in (None, math.nan, math.inf, -math.inf, True, False)] == ["—", "—", "∞", "−∞", "yes", "no"]
    assert [csv_cell(v) for v in (None, math.nan, math.inf, True, False, 0.1, {"b": 1, "a": [1]})] == [
        "", "", "inf", 1, 0, "0.1", '{"a":[1],"b":1}']
    assert json.dumps(json_safe({"x": [math.nan, math.inf, np.float32(2.5), np.arange(2)], 3: None}),
                      allow_nan=False) == '{"x": [null, "inf", 2.5, [0, 1]], "3": null}'
    # qubo-bench run's terminal table follows the same convention as the report
    table = format_table([{"a": math.nan, "b": math.inf, "c": True, "d": None}])
    assert table.splitlines()[-1].split() == ["—", "∞", "yes", "—"]


def _naive_measures(vertices, faces):
    out = []
    for face in faces:
        p = vertices[face]
        if len(face) == 2:
            d = p[1] - p[0]
            out.append((np.hypot(*d), np.array([d[1], -d[0]])))
        else:
            n = np.cross(p[1] - p[0], p[2] - p[0])
            out.append((0.5 * np.sqrt(n @ n), n))
    return np.array([m for m, _ in out]), np.array([n for _, n in out])


@pytest.mark.parametrize("dim", [2, 3])
def test_mesh_measures_match_a_naive_loop(dim):
    rng = np.random.default_rng(dim)
    vertices = rng.normal(size=(12, dim))
    faces = rng.integers(0, 12, size=(20, dim))
    faces[0] = faces[0, 0]  # a degenerate face (repeated vertex)
    measures, normals = _naive_measures(vertices, faces)
    np.testing.assert_allclose(mesh_measures.face_measures(vertices, faces), measures, rtol=1e-12)
    np.testing.assert_allclose(mesh_measures.face_normals(vertices, faces), normals, rtol=1e-12, atol=1e-15)
    unit = mesh_measures.unit_normals(vertices, faces)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=1), (measures > 0).astype(float))  # zero rows where degenerate
    np.testing.assert_allclose(mesh_measures.face_centroids(vertices, faces), vertices[faces].mean(axis=1))
    assert mesh_measures.bounding_box_diagonal(vertices) == pytest.approx(
        np.linalg.norm(vertices.max(0) - vertices.min(0)))
    assert mesh_measures.bounding_box_diagonal(np.zeros((0, dim))) == 0.0
    mask = mesh_measures.degenerate_face_mask(vertices, faces)
    assert mask[0] and mask.sum() == sum(len(set(f)) < dim for f in faces.tolist())


def test_orienters_share_the_component_base():
    assert all(issubclass(cls, Component) for cls in ORIENTERS.values())
    rays = get_orienter("rays", rays_per_patch=8)
    assert rays.label == "rays[rays_per_patch=8]" and rays.with_params(rays_per_patch=64).label == "rays"
    with pytest.raises(ParameterError, match="orienter 'rays' has no parameter 'speed'"):
        type(rays)(speed=2)
    with pytest.raises(TypeError, match="keyword-only"):
        class Positional(type(rays)):
            def __init__(self, value=1):
                self.value = value


def test_solvers_command_lists_orienters_with_availability(capsys):
    assert main(["solvers", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    orienters = {r["name"]: r for r in rows if r["kind"] == "orienter"}
    assert set(orienters) == set(ORIENTERS)
    assert orienters["rays"]["parameters"] == {"rays_per_patch": 64, "engine": "fastest", "max_rays": 524288}
    assert all(isinstance(r["available"], bool) and (r["available"] or r["reason"]) for r in rows)


def test_random_ising_problem_is_seeded_and_symmetric():
    a = random_ising_problem(9, seed=4, density=0.5, field=1.0)
    b = random_ising_problem(9, seed=4, density=0.5, field=1.0)
    assert np.array_equal(a.Q, b.Q) and np.array_equal(a.h, b.h)
    assert np.array_equal(a.Q, a.Q.T) and np.all(np.diag(a.Q) == 0)
    ties = random_ising_problem(6, seed=1, integer=True, diagonal=True)
    assert np.all(2 * ties.Q == np.round(2 * ties.Q)) and np.any(np.diag(ties.Q) != 0)
    with pytest.raises(ValueError, match="density"):
        random_ising_problem(3, seed=0, density=2.0)


def test_a_missing_extra_is_one_line_naming_it(monkeypatch, tmp_path, capsys):
    import importlib

    from qubo_bench import extras

    real = importlib.import_module

    def without_lxml(name, *args):
        if name.split(".")[0] in ("lxml", "distributed"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args)

    monkeypatch.setattr(extras.importlib, "import_module", without_lxml)
    drawing = tmp_path / "d.svg"
    drawing.write_text('<svg xmlns="http://www.w3.org/2000/svg"><path d="M0 0 L1 1"/></svg>')
    assert main(["info", str(drawing)]) == 2
    assert main(["run", "--executor", "dask", "--scheduler", "tcp://127.0.0.1:1", "--dry-run"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 2 and "'svg' extra" in lines[0] and "'dask' extra" in lines[1]


def test_wall_clock_columns_are_marked():
    from qubo_bench.report.writers import CLOCK_NOTE, Column, Table, to_csv, to_latex, to_markdown

    table = Table("t", "T", [Column("solver", "solver", ""), Column("tts99", "TTS99 [s]", ".3g", clock=True),
                             Column("gap", "gap", ".3g")], rows=[{"solver": "a", "tts99": 1.0, "gap": 0.0}])
    markdown = to_markdown(table)
    assert markdown.splitlines()[0] == "| solver | TTS99 [s] † | gap |" and CLOCK_NOTE in markdown
    assert r"TTS99 [s] $^\dagger$" in to_latex(table)
    assert to_csv(table).splitlines()[0] == "solver,tts99,gap"  # CSV keeps the plain keys
    plain = Table("u", "U", [Column("gap", "gap", ".3g")], rows=[{"gap": 0.0}])
    assert CLOCK_NOTE not in to_markdown(plain)


def test_the_orienter_comparison_is_a_shipped_campaign():
    import os

    from qubo_bench.campaign.toml_schema import load_campaign

    path = os.path.join(os.path.dirname(mesh_measures.__file__), "campaign", "orienters.toml")
    campaign = load_campaign(path)
    assert {s.name for s in campaign.solvers if s.kind == "orienter"} == {
        "dirichlet", "dirichlet+rays", "dirichlet+winding", "trimesh", "igl", "rays"}
    assert len({i.family for i in campaign.instances}) == 8


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

#: Names a module exports from another on purpose: names that belong to the module's own API (the exception it raises, the weights it scores with).
DELIBERATE_REEXPORTS = {
    "solvers/base.py": {"ParameterError"},
    "qubo_bench/values.py": {"json_safe"},
    "qubo_bench/geometry_io.py": {"CannotRewrite"},
    "qubo_bench/scoring/truth.py": {"face_measures"},
    "qubo_bench/orienters/evaluate.py": {"accuracy_table"},
}


def test_each_public_name_has_one_home():
    # A package's __init__ gathers its modules' names; any other module's __all__ lists only what it
    # defines, so that nothing is imported from a second home. The re-export modules of the split are gone.
    found = {}
    for package in ("assembly", "solvers", "qubo_bench"):
        for path in glob.glob(os.path.join(ROOT, package, "**", "*.py"), recursive=True):
            if path.endswith("__init__.py"):
                continue
            tree = ast.parse(open(path, encoding="utf-8").read())
            imported = {alias.asname or alias.name for node in tree.body
                        if isinstance(node, (ast.Import, ast.ImportFrom)) for alias in node.names}
            exported = {element.value for node in tree.body if isinstance(node, ast.Assign)
                        and any(getattr(target, "id", None) == "__all__" for target in node.targets)
                        for element in getattr(node.value, "elts", []) if isinstance(element, ast.Constant)}
            if exported & imported:
                found[os.path.relpath(path, ROOT).replace(os.sep, "/")] = exported & imported
    assert found == DELIBERATE_REEXPORTS
    for old in ("qubo_bench/campaign/definition.py", "qubo_bench/campaign/instances.py", "qubo_bench/mesh_rewrite.py",
                "qubo_bench/problems.py", "qubo_bench/testing.py", "qubo_bench/orienters/campaign_table.py",
                "qubo_bench/campaign/store.py", "qubo_bench/campaign/sandbox.py", "qubo_bench/campaign/bounds.py",
                "qubo_bench/scoring/from_store.py"):
        assert not os.path.exists(os.path.join(ROOT, old))
