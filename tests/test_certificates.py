"""Certified gaps: the bounds table of a campaign, scoring against it, the report tables, 'qubo-bench bound'."""

import json
import math

import numpy as np
import pytest

from qubo_bench.scoring.certificates import apply_bounds, certificate_rows, certified_gap, largest_certified
from qubo_bench.cli import main
from qubo_bench.campaign.certify import compute_bounds
from qubo_bench.results.bounds_table import attach_bounds, stored_bounds
from qubo_bench.campaign.prepared import prepare_instance
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.results.store import ResultStore
from qubo_bench.energy_model import assemble_instance
from qubo_bench.generators import generate
from qubo_bench.scoring import Reference, score_runs
from solvers.testing import enumerate_minimum as brute_force, random_problem
from solvers import formats
from solvers.problem import IsingProblem

CAMPAIGN = """
[campaign]
name = "certified"
time_limit = 5.0
hard_limit = 60.0

[[instances]]
family = "gaps2d"
params = { segments = 48 }
grid = { pieces = [4, 8] }

[[instances]]
family = "random_ising"
params = { n = 10 }

[[solvers]]
name = "exhaustive"

[[solvers]]
name = "spectral"
params = { polish = true }
"""


def test_certified_gap_definition():
    gap = certified_gap(-10.0, -10.0 - 5e-9)
    assert gap.absolute == pytest.approx(5e-9) and gap.relative == pytest.approx(5e-10) and gap.certified_optimal
    assert not certified_gap(-10.0, -10.1).certified_optimal
    assert math.isnan(certified_gap(None, 1.0).relative)
    # E ≈ 0: the scale is the denominator
    assert certified_gap(0.0, -1e-3, scale=1e3).relative == pytest.approx(1e-6)


def test_apply_bounds_marks_runs_and_promotes_references():
    instances = {"a": {"energy_scale": 10.0, "lower_bound": -5.0}, "b": {"energy_scale": 1.0}}
    runs = [{"instance_key": "a", "status": "ok", "energy": -5.0}, {"instance_key": "a", "status": "ok", "energy": -4.0},
            {"instance_key": "a", "status": "error", "energy": None}, {"instance_key": "b", "status": "ok", "energy": 1.0}]
    optima = {"a": Reference(-5.0, False, "r1", "x"), "b": Reference(1.0, False, "r3", "y")}
    updated = apply_bounds(runs, optima, instances)
    assert updated["a"].proven and not updated["b"].proven and not optima["a"].proven
    assert [r["certified_optimal"] for r in runs] == [True, False, False, None]
    assert runs[1]["certified_gap"] == pytest.approx(0.25) and math.isnan(runs[2]["certified_gap"])


@pytest.fixture(scope="module")
def certified_db(tmp_path_factory):
    db = tmp_path_factory.mktemp("certified") / "results.sqlite"
    campaign = parse_campaign(CAMPAIGN, path="certified.toml")
    with ResultStore(db) as store:
        run_campaign(campaign, store, LocalExecutor(1), progress=False, bounds_max_n=5000)
        runs, instances = store.runs(), store.instances()
    return db, runs, instances


def test_campaign_stores_one_bound_per_instance_below_every_energy(certified_db):
    db, runs, instances = certified_db
    bounds = stored_bounds(db)
    assert set(bounds) == set(instances)
    for key, row in bounds.items():
        assert row["wall_time"] >= 0 and row["certificate"] == "cholesky" and row["rigorous"]
        energies = [r["energy"] for r in runs if r["instance_key"] == key and r["status"] == "ok"]
        assert row["lower_bound"] <= min(energies)
        exact = [r for r in runs if r["instance_key"] == key and r["solver_name"] == "exhaustive"]
        assert row["lower_bound"] <= exact[0]["energy"]


def test_scoring_and_tables_with_bounds(certified_db):
    db, runs, instances = certified_db
    with_bounds = attach_bounds(instances, db)
    scored, optima = score_runs(runs, with_bounds)
    assert all("certified_gap" in r for r in scored)
    rows = certificate_rows(scored, with_bounds, optima)
    assert {r["family"] for r in rows} == {"gaps2d", "random_ising"}
    for row in rows:
        assert row["bounded"] == row["instances"] and row["exact_proof_rate"] == 1.0 and row["certified"] == 1.0
    largest = {r["family"]: r for r in largest_certified(scored, with_bounds, optima)}
    assert "exhaustive" in largest["random_ising"]["how"]
    # gaps2d instances are nearly gauge-ferromagnetic: the bound itself certifies them
    assert any(r["certified_by_bound"] == 1.0 for r in rows if r["family"] == "gaps2d")
    assert "bound" in largest["gaps2d"]["how"]


def test_bounds_are_recomputed_only_for_better_spins(certified_db):
    db, runs, instances = certified_db
    before = stored_bounds(db)
    campaign = parse_campaign(CAMPAIGN, path="certified.toml")
    prepared = [prepare_instance(spec, campaign.assembly) for spec in campaign.instances]
    assert compute_bounds(db, prepared, runs) == {}
    assert stored_bounds(db) == before


def test_report_writes_certificate_tables(certified_db, tmp_path):
    from qubo_bench.report.build import build_report

    db, _, _ = certified_db
    written = build_report(db, tmp_path, gallery=False, n_boot=20)
    names = {p.rsplit("/", 1)[-1] for p in written["tables"]}
    assert {"certified.csv", "largest_certified.csv", "solver_certified_gaps.csv"} <= names
    assert "largest n at which optimality was certified" in open(written["readme"], encoding="utf-8").read()


# ------------------------------------------------------------------------------- qubo-bench bound


def test_bound_command_json_and_text(tmp_path, capsys):
    problem = random_problem(9, seed=2, kind="integer", offset=1.5)
    path = tmp_path / "p.npz"
    formats.write_energy_npz(path, problem)
    assert main(["bound", str(path), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert {"lower_bound", "n", "wall_time"} <= set(payload) and payload["n"] == 9
    assert payload["lower_bound"] <= brute_force(problem)[0]
    assert main(["bound", str(path), "--solver", "exhaustive"]) == 0
    out = capsys.readouterr().out
    assert "lower bound" in out and "exhaustive" in out


def test_bound_command_certifies_a_geometric_instance(tmp_path, capsys):
    instance = generate("gaps2d", seed=0, segments=64, pieces=12)
    path = tmp_path / "energy.npz"
    formats.write_energy_npz(path, assemble_instance(instance).problem)
    assert main(["bound", str(path), "--solver", "spectral", "--param", "polish=true", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["certified_optimal"] is True and payload["lower_bound"] <= payload["energy"]


@pytest.mark.parametrize("args,message", [
    (["nowhere.npz"], "no such file"),
    (["{p}", "--max-sweeps", "0"], "--max-sweeps 0 needs --solver"),
    (["{p}", "--param", "x=1"], "--param applies to --solver"),
    (["{p}", "--max-sweeps", "-1"], "--max-sweeps must be"),
])
def test_bound_command_bad_input_is_one_line(tmp_path, capsys, args, message):
    path = tmp_path / "p.npz"
    formats.write_energy_npz(path, IsingProblem(np.array([[0.0, 1.0], [1.0, 0.0]])))
    code = main(["bound"] + [a.format(p=path) for a in args])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_reading_bounds_changes_nothing(tmp_path):
    from qubo_bench.results.store import ResultStore

    db = tmp_path / "plain.sqlite"
    ResultStore(db).close()
    before = db.read_bytes()
    assert stored_bounds(db) == {} and attach_bounds({"k": {"n": 1}}, db) == {"k": {"n": 1}}
    assert db.read_bytes() == before
    assert stored_bounds(tmp_path / "missing.sqlite") == {}
