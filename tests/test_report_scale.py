"""The scale report: time to target from traces, best energies and winners, on a tiny synthetic store."""

import csv
import math
import os

import pytest

from qubo_bench.sandbox.environment import environment_info
from qubo_bench.results.store import ResultStore
from qubo_bench.report import scale
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.scoring import time_to_target
from qubo_bench.report.build import build_report, load_results

SCALE = 100.0  # energy scale of every synthetic instance


def _run(**fields):
    base = dict(status="ok", energy=1.0, wall_time=1.0, trace=[], reference_energy=1.0, energy_scale=SCALE,
                n=100, solver="neal", campaign="scale", kind="solver", instance_key="a", family="f",
                gap=0.0, message=None)
    base.update(fields)
    return base


def test_nominal_size_rounds_to_1_2_3_5_steps_in_log_scale():
    assert [nominal_size(n) for n in (96, 104, 939, 945, 1001, 2816, 3002, 9380, 10010, 20, 480)] == [
        100, 100, 1000, 1000, 1000, 3000, 3000, 10000, 10000, 20, 500]


def test_time_to_target_reads_the_trace_and_falls_back_on_the_final_energy():
    run = _run(energy=10.0, reference_energy=10.0, trace=[(0.1, 30.0), (0.5, 10.05), (2.0, 10.0)], wall_time=3.0)
    assert time_to_target(run, 0.0) == 2.0
    assert time_to_target(run, 0.01) == 0.5  # 10.05 is 0.5 % above E* = 10
    assert time_to_target(run, 2.5) == 0.1
    # No trace: the final energy at the end of the run.
    assert time_to_target(_run(energy=10.0, reference_energy=10.0, wall_time=3.0), 0.0) == 3.0
    # Never within the target; no solution at all.
    assert time_to_target(_run(energy=12.0, reference_energy=10.0, trace=[(1.0, 12.0)]), 0.1) == math.inf
    assert time_to_target(_run(status="skipped", energy=None), 0.5) == math.inf
    assert time_to_target(_run(status="timeout", energy=None, wall_time=9.0), 0.5) == math.inf
    # A trace that claims less than the recomputed final energy is not believed.
    liar = _run(energy=12.0, reference_energy=10.0, trace=[(0.2, 10.0)], wall_time=1.0)
    assert time_to_target(liar, 0.0) == math.inf


def test_zero_reference_uses_the_energy_scale():
    run = _run(energy=0.5, reference_energy=0.0, trace=[(0.3, 0.5)])
    assert time_to_target(run, 0.01) == 0.3  # 0.5 / SCALE = 0.5 %
    assert time_to_target(run, 0.001) == math.inf


def test_rule_skips_are_left_out_and_declines_kept():
    rows = [
        _run(status="skipped", energy=None, message="n = 1000 > max_n = 316"),
        _run(status="skipped", energy=None, message="family x not in ['y']"),
        _run(status="skipped", energy=None, message="exhaustive search refuses n = 100 > max_n = 36 (2^100)"),
        _run(campaign="default"),
        _run(kind="orienter"),
        _run(),
    ]
    kept = scale.scale_runs(rows)
    assert len(kept) == 2 and kept[0]["message"].startswith("exhaustive")


def test_curve_steps_at_each_arrival_and_counts_failures_in_the_denominator():
    runs = [_run(solver="neal", trace=[(t, 1.0)], wall_time=t + 0.5) for t in (0.5, 1.0, 2.0)]
    runs.append(_run(solver="neal", energy=3.0, trace=[(0.1, 3.0)], wall_time=4.0))  # never
    runs += [_run(solver="tabu", trace=[(0.25, 1.0)], wall_time=0.3),
             _run(solver="tabu", status="skipped", energy=None, message="declined")]
    runs.append(_run(solver="neal", n=1000, trace=[(9.0, 1.0)]))  # another size
    curve = scale.time_to_target_curve(runs, 100, 0.0)
    by_label = {s.label: s for s in curve.series}
    assert set(by_label) == {"neal", "tabu"}
    assert curve.title == "n ≈ 100 (1 instances, 6 runs)"
    neal = by_label["neal"]
    assert list(neal.x[1:-1]) == [0.5, 1.0, 2.0] and list(neal.y) == [0.0, 0.25, 0.5, 0.75, 0.75]
    assert neal.x[0] < 0.25 and neal.x[-1] >= 4.0  # from before the first arrival to after the last run
    tabu = by_label["tabu"]
    assert list(tabu.y) == [0.0, 0.5, 0.5]
    assert curve.name == "time_to_target_n100_best"
    assert scale.time_to_target_curve(runs, 100, 0.01).name == "time_to_target_n100_1pct"


def test_best_energy_rows_and_winner():
    runs = []
    for seed, (e_neal, e_tabu, e_spec) in enumerate([(1.0, 1.0, 1.2), (1.0, 1.3, 1.2), (1.1, 1.0, 1.2)]):
        for solver, energy, t in (("neal", e_neal, 2.0), ("tabu", e_tabu, 1.0), ("spectral", e_spec, 0.1)):
            gap = (energy - 1.0) / 1.0
            runs.append(_run(solver=solver, energy=energy, gap=gap, trace=[(t, energy)], seed=seed))
    runs.append(_run(solver="cpsat", status="skipped", energy=None, gap=math.nan, message="too big"))
    rows = {r["solver"]: r for r in scale.best_energy_rows(runs, {})}
    assert rows["neal"]["reached"] == pytest.approx(2 / 3) and rows["tabu"]["reached"] == pytest.approx(2 / 3)
    assert rows["neal"]["median_time_to_best"] == 2.0 and rows["tabu"]["median_time_to_best"] == 1.0
    assert rows["spectral"]["best_energy"] == 1.2 and rows["spectral"]["reached"] == 0.0
    assert rows["spectral"]["median_gap"] == pytest.approx(0.2)
    assert rows["cpsat"]["declined"] == 1 and math.isnan(rows["cpsat"]["best_energy"])
    solvers, pivot = scale.gap_pivot_rows(list(rows.values()))
    assert solvers == ["cpsat", "neal", "spectral", "tabu"] and len(pivot) == 1
    assert pivot[0]["spectral"] == pytest.approx(0.2) and pivot[0]["neal"] == 0.0 and math.isnan(pivot[0]["cpsat"])
    (winner,) = scale.winner_rows(list(rows.values()))
    # neal and tabu reach E* equally often; tabu gets there sooner.
    assert winner["winner"] == "tabu" and winner["runner_up"] == "neal" and winner["also_reaching"] == "neal"


def _write_scale_store(path):
    """Two instances (n = 95 and n = 1010), three solvers with budgets that follow n (one label each),
    three seeds, traces; a rule-skip row as older stores hold them."""
    with ResultStore(path) as store:
        env = store.record_environment(environment_info())
        for key, n in (("small", 95), ("large", 1010)):
            store.record_instance(dict(instance_key=key, label=key, family="soup3d", dim=3, n=n, n_faces=n,
                                       energy_scale=SCALE, has_truth=False, source=None, meta={}))
            for solver, energies in (("neal", [5.0, 5.0, 6.0]), ("spectral", [5.5, 5.5, 5.5]),
                                     ("cpsat", [None, None, None])):
                for seed, energy in enumerate(energies):
                    status = "skipped" if energy is None else "timeout"
                    message = "the model would not fit" if energy is None else None
                    trace = [] if energy is None else [(0.01 * (seed + 1), energy + 1.0), (0.1 * (seed + 1), energy)]
                    store.record_run(dict(
                        run_key=f"{key}-{solver}-{seed}", campaign="scale-test", instance_key=key, instance=key,
                        family="soup3d", dim=3, n=n, kind="solver", solver=solver, solver_name=solver,
                        params={"sweeps": 10 if n < 100 else 1}, seed=seed, time_limit=n / 100, status=status, message=message, energy=energy,
                        spins=None if energy is None else [1] * n, wall_time=0.5, proven_optimal=False,
                        lower_bound=None, trace=trace, info={}, environment_id=env))
                # An older store's row of another size's entry skipped by rule: not a run of this solver.
                store.record_run(dict(
                    run_key=f"{key}-{solver}-rule", campaign="scale-test", instance_key=key, instance=key,
                    family="soup3d", dim=3, n=n, kind="solver", solver=f"{solver}@other", solver_name=solver,
                    params={}, seed=0, time_limit=1.0, status="skipped", message=f"n = {n} > max_n = 10",
                    energy=None, spins=None, wall_time=0.0, proven_optimal=False, environment_id=env))


def test_report_has_the_scale_sections_only_for_scale_runs(tmp_path):
    db = str(tmp_path / "scale.sqlite")
    _write_scale_store(db)
    out = str(tmp_path / "out")
    written = build_report(db, out, gallery=False)
    readme = open(written["readme"], encoding="utf-8").read()
    assert "## Scale: where the solvers part ways" in readme
    for name in ("time_to_target_best", "time_to_target_1pct"):
        for ext in ("png", "pdf", "csv"):
            assert os.path.isfile(os.path.join(out, "figures", f"{name}.{ext}"))
    with open(os.path.join(out, "tables", "scale_winners.csv"), newline="", encoding="utf-8") as fh:
        winners = list(csv.DictReader(fh))
    assert [(w["size"], w["winner"]) for w in winners] == [("100", "neal"), ("1000", "neal")]
    assert os.path.isfile(os.path.join(out, "tables", "scale_median_gap.md"))
    with open(os.path.join(out, "tables", "scale_best_energy.csv"), newline="", encoding="utf-8") as fh:
        best = {(r["size"], r["solver"]): r for r in csv.DictReader(fh)}
    assert best[("100", "cpsat")]["runs"] == "3" and best[("100", "cpsat")]["declined"] == "3"
    assert float(best[("1000", "spectral")]["best_energy"]) == 5.5
    assert float(best[("100", "neal")]["reached"]) == pytest.approx(2 / 3)
    # The same computation from the store's scored runs.
    results = load_results(db)
    rows = scale.best_energy_rows(scale.scale_runs(results.scored), results.instances)
    assert {(r["size"], r["solver"]): r["runs"] for r in rows} == {
        (s, v): 3 for s in (100, 1000) for v in ("neal", "spectral", "cpsat")}

    plain = str(tmp_path / "plain.sqlite")
    with ResultStore(plain) as store:
        store.record_instance(dict(instance_key="x", label="x", family="soup3d", dim=3, n=4, n_faces=4,
                                   energy_scale=1.0, has_truth=False, source=None, meta={}))
        store.record_run(dict(run_key="r", campaign="default", instance_key="x", instance="x", family="soup3d",
                              dim=3, n=4, kind="solver", solver="neal", solver_name="neal", params={}, seed=0,
                              time_limit=1.0, status="ok", energy=0.0, spins=[1] * 4, wall_time=0.1,
                              proven_optimal=False, trace=[(0.1, 0.0)], info={}))
    written = build_report(plain, str(tmp_path / "plain"), gallery=False)
    assert "## Scale" not in open(written["readme"], encoding="utf-8").read()
    assert not any("time_to_target" in p for p in written["figures"])


def test_difficulty_verdicts_count_solvers_that_ran_and_read_the_certificate():
    def runs_of(key, family, solver, energies, **extra):
        return [_run(instance_key=key, family=family, solver=solver, energy=e, reference_energy=1.0,
                     trace=[(0.5, e)], **extra) for e in energies]

    runs = (runs_of("a", "easy", "neal", [1.0, 1.0]) + runs_of("a", "easy", "tabu", [1.0, 1.0])
            + runs_of("a", "easy", "spectral", [2.0, 2.0])
            + [_run(instance_key="a", family="easy", solver="cpsat", status="skipped", energy=None,
                    message="cpsat declines")] * 2
            + runs_of("b", "hard", "neal", [1.0, 3.0]) + runs_of("b", "hard", "tabu", [2.0, 2.0])
            + runs_of("c", "mixed", "neal", [1.0, 2.0]) + runs_of("c", "mixed", "tabu", [2.0, 1.0])
            + runs_of("c", "mixed", "rank2", [1.0, 1.0]) + runs_of("c", "mixed", "spectral", [3.0, 3.0]))
    for run in runs:  # scoring's fields: E* = 1 everywhere; a bound certifies "a" only
        run["reached"] = run["status"] == "ok" and run["energy"] == 1.0
        run["certified_gap"] = {"a": 0.0, "b": 0.5}.get(run["instance_key"], math.nan) if run["reached"] else math.nan
    rows = scale.difficulty_rows(scale.best_energy_rows(runs, {}), runs)
    by_family = {row["family"]: row for row in rows}
    assert by_family["easy"]["verdict"] == "easy"
    assert by_family["easy"]["always"] == ["neal", "tabu"] and by_family["easy"]["declined"] == ["cpsat"]
    assert by_family["easy"]["ran"] == ["neal", "spectral", "tabu"] and by_family["easy"]["certified_gap"] == 0.0
    assert by_family["hard"]["verdict"] == "hard" and by_family["hard"]["ever"] == ["neal"]
    assert by_family["hard"]["certified_gap"] == 0.5
    # Three of four reach E* in some run, only rank2 in every run: neither easy nor hard.
    assert by_family["mixed"]["verdict"] == "mixed" and by_family["mixed"]["always"] == ["rank2"]
    assert math.isnan(by_family["mixed"]["certified_gap"])
