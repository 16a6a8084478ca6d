"""The field's metrics (MQLib's first-equal, first-strict, mean deviation; mean rank) and reference
values from outside the store, against hand-computed values."""

from __future__ import annotations

import math
import warnings

import pytest

from qubo_bench import scoring
from qubo_bench.campaign.reference_values import match_reference_values, read_reference_csv


def _run(key, instance, family, solver, energy, status="ok"):
    return {"run_key": f"{instance}-{solver}", "instance_key": key, "instance": instance, "family": family, "n": 4,
            "solver": solver, "solver_name": solver, "kind": "solver", "status": status, "energy": energy,
            "wall_time": 1.0, "seed": 0}


# Best energies per instance (A, B in family f1, C in f2); z errs on B and is skipped on C.
#        A     B     C
#   x  -10    -5     2
#   y  -10    -6     3
#   z   -8   err  skip
# A has an outside reference value -12, so E* = (-12, -6, 2).
RUNS = [
    _run("A", "A", "f1", "x", -10.0), _run("A", "A", "f1", "y", -10.0), _run("A", "A", "f1", "z", -8.0),
    _run("B", "B", "f1", "x", -5.0), _run("B", "B", "f1", "y", -6.0), _run("B", "B", "f1", "z", None, "error"),
    _run("C", "C", "f2", "x", 2.0), _run("C", "C", "f2", "y", 3.0), _run("C", "C", "f2", "z", None, "skipped"),
    # a second, worse seed of x on A: each solver is represented by its best run
    {**_run("A", "A", "f1", "x", -1.0), "run_key": "A-x-seed1", "seed": 1},
]
INSTANCES = {key: {"instance_key": key, "label": key, "family": fam, "n": 4, "energy_scale": 1.0}
             for key, fam in (("A", "f1"), ("B", "f1"), ("C", "f2"))}
INSTANCES["A"]["reference_value"] = {"value": -12.0, "source": "a paper", "proven": False, "file": "refs.csv"}


@pytest.fixture(scope="module")
def field_rows():
    scored, optima = scoring.score_runs(RUNS, INSTANCES)
    pairs = scoring.solver_instance_table(scored, n_boot=1)
    return {(r["family"], r["solver"]): r for r in scoring.field_metrics_table(pairs, optima, INSTANCES)}


def test_first_equal_and_first_strict_over_all_instances(field_rows):
    assert field_rows["all", "x"]["first_equal"] == pytest.approx(2 / 3)
    assert field_rows["all", "y"]["first_equal"] == pytest.approx(2 / 3)
    assert field_rows["all", "z"]["first_equal"] == 0.0
    assert field_rows["all", "x"]["first_strict"] == pytest.approx(1 / 3)  # C only (A is a tie)
    assert field_rows["all", "y"]["first_strict"] == pytest.approx(1 / 3)  # B only
    assert field_rows["all", "z"]["first_strict"] == 0.0
    assert [field_rows["all", s]["instances"] for s in "xyz"] == [3, 3, 2]  # z's skip is left out


def test_mean_deviation_is_against_the_best_known_including_outside_values(field_rows):
    assert field_rows["all", "x"]["mean_deviation"] == pytest.approx((2 / 12 + 1 / 6 + 0.0) / 3)
    assert field_rows["all", "y"]["mean_deviation"] == pytest.approx((2 / 12 + 0.0 + 1 / 2) / 3)
    assert field_rows["all", "z"]["mean_deviation"] == pytest.approx(4 / 12)  # its error has no deviation


def test_mean_rank_shares_ties_and_puts_no_solution_last(field_rows):
    assert field_rows["all", "x"]["mean_rank"] == pytest.approx((1.5 + 2 + 1) / 3)
    assert field_rows["all", "y"]["mean_rank"] == pytest.approx((1.5 + 1 + 2) / 3)
    assert field_rows["all", "z"]["mean_rank"] == pytest.approx((3 + 3) / 2)


def test_the_metrics_per_family(field_rows):
    assert field_rows["f1", "x"]["first_equal"] == pytest.approx(1 / 2)
    assert field_rows["f1", "y"]["first_strict"] == pytest.approx(1 / 2)
    assert field_rows["f2", "x"]["first_strict"] == 1.0
    assert field_rows["f2", "y"]["mean_rank"] == 2.0
    assert ("f2", "z") not in field_rows


def test_an_outside_value_below_the_store_becomes_the_reference_with_its_source():
    optima = scoring.reference_optima(RUNS, INSTANCES)
    assert optima["A"].energy == -12.0 and optima["A"].source == "a paper" and optima["A"].run_key is None
    assert not optima["A"].proven
    assert optima["B"].source == "store" and optima["B"].solver == "y"


def test_an_outside_value_equal_to_the_store_keeps_the_run_and_lends_its_proof():
    instances = {**INSTANCES, "B": {**INSTANCES["B"], "reference_value": {"value": -6.0 - 1e-12, "source": "Biq Mac",
                                                                          "proven": True}}}
    ref = scoring.reference_optima(RUNS, instances)["B"]
    assert ref.energy == -6.0 and ref.proven and ref.solver == "y" and ref.source == "store = Biq Mac"


def test_a_store_energy_below_a_proven_outside_value_is_kept_with_a_warning():
    instances = {**INSTANCES, "C": {**INSTANCES["C"], "reference_value": {"value": 5.0, "source": "wrong",
                                                                          "proven": True}}}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ref = scoring.reference_optima(RUNS, instances)["C"]
    assert ref.energy == 2.0 and ref.source == "store"
    assert any("below the proven outside value" in str(w.message) for w in caught)


def test_an_instance_without_runs_takes_the_outside_value():
    instances = {"D": {"label": "D", "energy_scale": 1.0,
                       "reference_value": {"value": 1.5, "source": "s", "proven": True}}}
    ref = scoring.reference_optima([], instances)["D"]
    assert (ref.energy, ref.proven, ref.run_key) == (1.5, True, None)


def test_the_reference_csv_reads_names_keys_senses_and_proofs(tmp_path):
    path = tmp_path / "refs.csv"
    path.write_text("instance,key,value,source,proven,sense\n"
                    "bqp50.txt#1,,2098,OR-Library,yes,max\n"
                    ",A,-12.5,mine,0,\n")
    rows = read_reference_csv(path)
    assert rows[0] == {"instance": "bqp50.txt#1", "key": None, "value": -2098.0, "source": "OR-Library",
                       "proven": True}
    assert rows[1]["value"] == -12.5 and rows[1]["proven"] is False and rows[1]["key"] == "A"
    instances = {"k1": {"label": "bqp50.txt#1"}, "A": {"label": "other"}}
    matched = match_reference_values(rows, instances, file=str(path))
    assert matched["k1"]["value"] == -2098.0 and matched["A"]["source"] == "mine"


@pytest.mark.parametrize("text, message", [
    ("instance,value,source\nx,1,s\n", "'proven'"),
    ("value,source,proven\n1,s,yes\n", "'instance' or a 'key'"),
    ("instance,value,source,proven\nx,abc,s,yes\n", "refs.csv:2: value 'abc'"),
    ("instance,value,source,proven\nx,nan,s,yes\n", "not finite"),
    ("instance,value,source,proven\nx,1,s,maybe\n", "proven must be"),
    ("instance,value,source,proven\n,1,s,yes\n", "needs an instance name or a key"),
])
def test_a_bad_reference_csv_is_one_clear_error(tmp_path, text, message):
    from qubo_bench.errors import InputError

    path = tmp_path / "refs.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        read_reference_csv(path)


def test_outside_values_travel_through_the_store_to_the_scores_and_the_report_table(tmp_path):
    from qubo_bench.results.reference_values import store_reference_values
    from qubo_bench.results.store import ResultStore
    from qubo_bench.report import tables

    db = tmp_path / "r.sqlite"
    with ResultStore(db) as store:
        store.record_instance({"instance_key": "A", "label": "A", "family": "f1", "n": 4, "energy_scale": 1.0})
        store.record_run(_run("A", "A", "f1", "x", -10.0))
    store_reference_values(db, {"A": {"value": -12.0, "source": "a paper", "proven": True, "file": "refs.csv"}})
    from qubo_bench.results.scored import read_scored

    read = read_scored(db)
    assert read.optima["A"].energy == -12.0 and read.optima["A"].proven
    assert read.scored[0]["gap"] == pytest.approx(2 / 12)
    table = tables.reference_sources(read.instances, read.optima)
    assert table.rows[0]["outside_source"] == "a paper" and table.rows[0]["reference_source"] == "a paper"
    assert math.isclose(table.rows[0]["reference_energy"], -12.0)


def test_a_campaign_names_its_reference_csv_relative_to_itself(tmp_path):
    from qubo_bench.campaign.toml_schema import load_campaign
    from qubo_bench.errors import InputError

    (tmp_path / "refs.csv").write_text("instance,value,source,proven\nx,1,s,yes\n")
    campaign = tmp_path / "c.toml"
    body = ('[[instances]]\nfamily = "random_ising"\nparams = { n = 4 }\n'
            '[[solvers]]\nname = "exhaustive"\n')
    campaign.write_text('[campaign]\nreference_values = "refs.csv"\n' + body)
    parsed = load_campaign(str(campaign))
    assert parsed.reference_values == str(tmp_path / "refs.csv") and parsed.reference_rows[0]["instance"] == "x"
    campaign.write_text('[campaign]\nreference_values = "missing.csv"\n' + body)
    with pytest.raises(InputError, match="no such reference-values file"):
        load_campaign(str(campaign))


def test_export_writes_the_field_metrics_table(tmp_path, capsys):
    import csv
    import io

    from qubo_bench.cli import main
    from qubo_bench.results.store import ResultStore

    db = tmp_path / "r.sqlite"
    with ResultStore(db) as store:
        for key in ("A", "B", "C"):
            store.record_instance({k: v for k, v in INSTANCES[key].items() if k != "reference_value"})
        for run in RUNS:
            store.record_run(run)
    assert main(["export", "--db", str(db), "--table", "field"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert list(rows[0]) == list(scoring.FIELD_METRIC_COLUMNS)
    by = {(r["family"], r["solver"]): r for r in rows}
    # without the outside value of A, x and y tie there: mean rank as hand-computed above
    assert float(by["all", "x"]["mean_rank"]) == pytest.approx(1.5)
    assert float(by["all", "z"]["first_equal"]) == 0.0
