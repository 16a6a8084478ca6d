"""Report generation on a tiny results store written through the store API."""

import csv
import math
import os

import numpy as np
import pytest

from qubo_bench import scoring
from qubo_bench.sandbox.environment import environment_info
from qubo_bench.results.store import ResultStore
from qubo_bench.cli import main
from qubo_bench.report import curves
from qubo_bench.report.build import CURVE_FUNCTIONS, build_report, load_results
from qubo_bench.report.writers import Column, Table, format_value, to_csv, to_latex, to_markdown

SOLVERS = ("exhaustive", "neal", "spectral")


def _write_store(path, seed=0):
    """Two families x three sizes x three solvers x four seeds, with known optima of 1.0."""
    rng = np.random.default_rng(seed)
    with ResultStore(path) as store:
        env = store.record_environment(environment_info())
        for family, dim in (("gaps2d", 2), ("attachments3d", 3)):
            for k in range(3):
                n = 4 * 2 ** k
                key = f"{family}-{k}"
                store.record_instance(dict(
                    instance_key=key, label=key, family=family, dim=dim, n=n, n_faces=10 * n,
                    energy_scale=10.0, has_truth=True, source=None,
                    meta={"family": family, "seed": k, "params": {"size": n},
                          "assembly": {"method": "boundary", "time": 1e-3 * n}}))
                for solver in SOLVERS:
                    for rep in range(4):
                        exact = solver == "exhaustive"
                        hit = exact or rng.random() < (0.7 if solver == "neal" else 0.2)
                        energy = 1.0 if hit else 1.0 + float(rng.uniform(0.05, 2.0))
                        store.record_run(dict(
                            run_key=f"{key}-{solver}-{rep}", campaign="tiny", instance_key=key,
                            instance=key, family=family, dim=dim, n=n, kind="solver", solver=solver,
                            solver_name=solver, params={"reads": 8} if solver == "neal" else {},
                            seed=rep, time_limit=5.0, status="ok", energy=energy, spins=[1] * n,
                            wall_time=float(rng.uniform(1e-3, 1e-2) * n), proven_optimal=exact,
                            lower_bound=1.0 if exact else None, trace=[], info={},
                            accuracy=float(rng.uniform(0.5, 1.0)), accuracy_up_to_flip=1.0,
                            truth_mismatch=family == "attachments3d", environment_id=env))
        # One failed run: it must show up in the statuses and stay out of the statistics.
        store.record_run(dict(run_key="crash", campaign="tiny", instance_key="gaps2d-0", instance="gaps2d-0",
                              family="gaps2d", dim=2, n=4, kind="solver", solver="neal", solver_name="neal",
                              params={"reads": 8}, seed=99, time_limit=5.0, status="error",
                              message="boom", energy=None, spins=None, wall_time=0.1,
                              proven_optimal=False, environment_id=env))


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    db = str(root / "tiny.sqlite")
    _write_store(db)
    out = str(root / "out")
    written = build_report(db, out, gallery=False)
    return db, out, written


def _read_csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_every_file_exists(report):
    _, out, written = report
    assert os.path.isfile(os.path.join(out, "README.md"))
    for name in ("summary", "instances", "solver_instance", "campaign_instances", "campaign_solvers",
                 "environments"):
        for ext in ("md", "tex", "csv"):
            assert os.path.getsize(os.path.join(out, "tables", f"{name}.{ext}")) > 0
    for name in CURVE_FUNCTIONS:
        for ext in ("png", "pdf", "csv"):
            assert os.path.getsize(os.path.join(out, "figures", f"{name}.{ext}")) > 0
    for path in written["tables"] + written["figures"]:
        assert os.path.isfile(path)


def test_summary_csv_matches_scoring(report):
    db, out, _ = report
    with ResultStore(db) as store:
        runs, instances = store.runs(), store.instances()
    scored, optima = scoring.score_runs(runs, instances)
    expected = scoring.summary_table(scored, instances, optima, n_boot=200, seed=0)
    rows = _read_csv(os.path.join(out, "tables", "summary.csv"))
    assert [r["family"] for r in rows] == [e["family"] for e in expected]
    assert [r["solver"] for r in rows] == [e["solver"] for e in expected]
    assert [r["budget"] for r in rows] == [e["budget"] for e in expected] == ["work"] * len(rows)
    for row, exp in zip(rows, expected):
        for key in scoring.SUMMARY_COLUMNS[3:]:
            got = float(row[key]) if row[key] != "" else math.nan
            want = float(exp[key])
            assert (math.isnan(got) and math.isnan(want)) or got == want, (key, got, want)
    # The statistics are the ones the synthetic store was built to have.
    by = {(r["family"], r["solver"]): r for r in rows}
    assert float(by["gaps2d", "exhaustive"]["success_rate"]) == 1.0
    assert float(by["gaps2d", "exhaustive"]["proof_rate"]) == 1.0
    assert float(by["attachments3d", "neal"]["argmin_wrong"]) == 1.0
    assert float(by["gaps2d", "neal"]["argmin_wrong"]) == 0.0
    assert 0.0 < float(by["gaps2d", "spectral"]["success_rate"]) < 1.0


def test_per_pair_csv_matches_scoring(report):
    db, out, _ = report
    results = load_results(db)
    rows = _read_csv(os.path.join(out, "tables", "solver_instance.csv"))
    assert len(rows) == len(results.pairs) == 2 * 3 * len(SOLVERS)
    for row, exp in zip(rows, results.pairs):
        assert row["solver"] == exp["solver"]
        assert float(row["tts99"]) == exp["tts99"]  # repr() round-trips, "inf" included
        assert float(row["success_probability"]) == exp["success_probability"]
    crashed = [r for r in rows if r["instance"] == "gaps2d-0" and r["solver"] == "neal"][0]
    assert crashed["errors"] == "1" and crashed["runs"] == "5"


def test_latex_and_markdown_tables_parse(report):
    _, out, _ = report
    rows = _read_csv(os.path.join(out, "tables", "summary.csv"))
    tex = open(os.path.join(out, "tables", "summary.tex"), encoding="utf-8").read()
    assert tex.count("\\toprule") == tex.count("\\midrule") == tex.count("\\bottomrule") == 1
    body = tex.split("\\midrule\n")[1].split("\\bottomrule")[0].strip().splitlines()
    assert len(body) == len(rows)
    assert all(line.endswith("\\\\") and line.count(" & ") == len(scoring.SUMMARY_COLUMNS) - 1 for line in body)
    md = open(os.path.join(out, "tables", "summary.md"), encoding="utf-8").read().splitlines()
    table_lines = [l for l in md if l.startswith("|")]
    assert len(table_lines) == len(rows) + 2
    assert all(l.count("|") == len(scoring.SUMMARY_COLUMNS) + 1 for l in table_lines)


def test_readme_has_tables_figures_and_campaign(report):
    _, out, _ = report
    text = open(os.path.join(out, "README.md"), encoding="utf-8").read()
    for needle in ("## Summary", "### Per family and solver", "## Figures", "## What the campaign was",
                   "figures/tts_vs_n.png", "Environments", "error: 1", "gaps2d", "attachments3d"):
        assert needle in text, needle
    for name in CURVE_FUNCTIONS:
        assert f"figures/{name}.png" in text


def test_curve_csv_matches_curve(report):
    db, out, _ = report
    results = load_results(db)
    curve = curves.tts_vs_n(results.pairs)
    rows = _read_csv(os.path.join(out, "figures", "tts_vs_n.csv"))
    assert len(rows) == sum(len(s.x) for s in curve.series)
    # Three sizes (n = 4, 8, 16: nominal 5, 10, 20), each the median of one instance per family: the
    # median of two TTS99 values.
    exhaustive = [r for r in rows if r["label"] == "exhaustive"]
    assert [float(r["x"]) for r in exhaustive] == [5.0, 10.0, 20.0]
    for r in exhaustive:
        values = [p["tts99"] for p in results.pairs
                  if p["solver"] == "exhaustive" and scoring.nominal_size(p["n"]) == float(r["x"])]
        assert float(r["y"]) == pytest.approx(np.median(values))


def test_performance_profile_by_hand():
    pairs = [
        {"instance_key": "a", "solver": "A", "tts99": 1.0},
        {"instance_key": "a", "solver": "B", "tts99": 2.0},
        {"instance_key": "b", "solver": "A", "tts99": 4.0},
        {"instance_key": "b", "solver": "B", "tts99": 1.0},
        {"instance_key": "c", "solver": "A", "tts99": 3.0},
        {"instance_key": "c", "solver": "B", "tts99": math.inf},
        {"instance_key": "d", "solver": "A", "tts99": math.inf},  # nobody solved d: left out
        {"instance_key": "d", "solver": "B", "tts99": math.inf},
    ]
    curve = curves.performance_profile(pairs)
    series = {s.label: s for s in curve.series}
    a, b = series["A"], series["B"]
    def rho(s, tau):
        return s.y[np.searchsorted(s.x, tau, side="right") - 1]
    assert rho(a, 1.0) == pytest.approx(2 / 3) and rho(b, 1.0) == pytest.approx(1 / 3)
    assert rho(a, 3.9) == pytest.approx(2 / 3) and rho(a, 4.0) == pytest.approx(1.0)
    assert rho(b, 2.0) == pytest.approx(2 / 3) and rho(b, 100.0) == pytest.approx(2 / 3)


def test_sizes_are_binned_by_nominal_size_then_geometrically_beyond_the_limit():
    centers, which = curves.n_bins(range(1, 200))
    assert list(centers) == [1, 2, 3, 5, 10, 20, 30, 50, 100, 200]
    assert which[1.0] == 0 and which[7.0] == 3 and which[199.0] == len(centers) - 1
    centers, which = curves.n_bins(range(1, 10**5))
    assert len(centers) <= curves.MAX_SIZE_POINTS
    assert np.all(np.diff(centers) > 0)
    assert which[1.0] == 0 and which[99999.0] == len(centers) - 1


def test_writers_format_and_escape():
    table = Table("t", "50% of a_b", [Column("name", "name", ""), Column("x", "x [s]", ".2f"),
                                      Column("ok", "ok", "")],
                  rows=[{"name": "a_b", "x": 1.0 / 3, "ok": True}, {"name": "c|d", "x": math.inf, "ok": None}])
    assert format_value(math.nan) == "—" and format_value(math.inf) == "∞" and format_value(3, "d") == "3"
    tex = to_latex(table)
    assert "a\\_b" in tex and "50\\%" in tex and "$\\infty$" in tex and "0.33" in tex
    md = to_markdown(table)
    assert "c\\|d" in md and "| ---: |" in md.replace("| --- | ", "| ", 1)
    lines = to_csv(table).splitlines()
    assert lines[0] == "name,x,ok" and lines[1] == f"a_b,{1.0 / 3!r},1" and lines[2] == "c|d,inf,"


def test_cli_report_and_bad_database(report, tmp_path, capsys):
    db, _, _ = report
    assert main(["report", "--db", db, "-o", str(tmp_path / "cli"), "--no-gallery"]) == 0
    assert os.path.isfile(tmp_path / "cli" / "README.md")
    assert main(["report", "--db", str(tmp_path / "missing.sqlite"), "-o", str(tmp_path / "x")]) == 2
    assert "no such results database" in capsys.readouterr().err
    assert main(["report", "--db", db, "-o", str(tmp_path / "z"), "--bootstrap", "0"]) == 2
    assert "--bootstrap must be at least 1" in capsys.readouterr().err
    bad = tmp_path / "bad.sqlite"
    bad.write_text("not a database")
    assert main(["report", "--db", str(bad), "-o", str(tmp_path / "y")]) == 2


def test_accuracy_by_method_matches_the_runs(report):
    db, out, _ = report
    rows = {(r["family"], r["orienter"]): r for r in _read_csv(os.path.join(out, "tables", "accuracy_by_method.csv"))}
    with ResultStore(db) as store:
        runs = store.runs()
    neal = [r["accuracy"] for r in runs if r["family"] == "gaps2d" and r["solver"] == "neal" and r["status"] == "ok"]
    row = rows["gaps2d", "neal"]
    assert float(row["mean"]) == pytest.approx(np.mean(neal)) and float(row["worst"]) == pytest.approx(min(neal))
    assert row["runs"] == str(len(neal) + 1) and row["errors"] == "1"  # the crashed run


def test_short_labels_keep_what_tells_configurations_apart():
    from qubo_bench.report.writers import short_labels

    shown = short_labels(["neal[num_reads=20]", "neal[num_reads=20,num_sweeps=100]", "exhaustive[num_threads=1]"])
    assert shown == {"neal[num_reads=20]": "neal", "neal[num_reads=20,num_sweeps=100]": "neal[num_sweeps=100]",
                     "exhaustive[num_threads=1]": "exhaustive"}
    assert short_labels(["a[x=1,y=2]", "a[x=1,y=3]"]) == {"a[x=1,y=2]": "a[y=2]", "a[x=1,y=3]": "a[y=3]"}


def test_gap_distribution_is_the_empirical_distribution():
    runs = [{"solver": "A", "gap": g} for g in (0.0, 0.1, 0.0, 2.0)] + [{"solver": "A", "gap": math.nan}]
    runs += [{"solver": "B", "gap": 0.0}, {"solver": "B", "gap": 0.0}]
    a, b = curves.gap_distribution(runs).series
    assert list(a.x) == [0.0, 0.1, 2.0] and list(a.y) == [0.5, 0.75, 1.0]
    assert list(b.x) == [0.0, 2.0] and list(b.y) == [1.0, 1.0]  # drawn out to the largest gap
