"""A solver is its label at every size: tables, profiles and size curves group by it; legends and
titles never cover the data."""

import csv
import os

import numpy as np
import pytest
from matplotlib.figure import Figure

from qubo_bench.sandbox.environment import environment_info
from qubo_bench.results.store import ResultStore
from qubo_bench.report import curves, overview, tables
from qubo_bench.report.build import CURVE_FUNCTIONS, build_report, load_results
from qubo_bench.report.curves_data import Curve, Series
from qubo_bench.report.figures import draw_curve, draw_panels, legend_overlaps
from qubo_bench.scoring import budget_varies_with_size

FAMILIES = ("gaps3d", "soup3d")
#: Target size -> the n of each family's instance (generated near the target, as the scale campaign's).
SIZES = {100: (96, 104), 1000: (939, 1010), 3000: (2980, 3002)}
SOLVERS = ("neal", "rank2", "spectral")


def _energy(solver, size, seed):
    """rank2 always at E* = 1; neal at E* below 3000; spectral 2 % above it."""
    if solver == "rank2" or (solver == "neal" and size < 3000 and seed < 2):
        return 1.0
    return 1.02 if solver == "spectral" else 1.05


def _write(path):
    with ResultStore(path) as store:
        env = store.record_environment(environment_info())
        for size, ns in SIZES.items():
            for family, n in zip(FAMILIES, ns):
                key = f"{family}-{size}"
                store.record_instance(dict(instance_key=key, label=key, family=family, dim=3, n=n, n_faces=n,
                                           energy_scale=100.0, has_truth=True, source=None, meta={}))
                for solver in SOLVERS:
                    for seed in range(3):
                        energy = _energy(solver, size, seed)
                        limit = min(max(2e-3 * n, 2.0), 20.0)  # the budget follows n; the label does not
                        store.record_run(dict(
                            run_key=f"{key}-{solver}-{seed}", campaign="scale", instance_key=key, instance=key,
                            family=family, dim=3, n=n, kind="solver", solver=solver, solver_name=solver,
                            params={"sweeps": max(30, 300000 // n)} if solver == "neal" else {}, seed=seed,
                            time_limit=limit, status="ok", energy=energy, spins=[1] * n, wall_time=limit,
                            proven_optimal=False, trace=[(0.01 * (1 + SOLVERS.index(solver)), energy)], info={},
                            accuracy=1.0, accuracy_up_to_flip=1.0, truth_mismatch=family == "soup3d",
                            environment_id=env))


@pytest.fixture(scope="module")
def scale_like(tmp_path_factory):
    root = tmp_path_factory.mktemp("grouping")
    db = str(root / "scale.sqlite")
    _write(db)
    out = str(root / "out")
    return db, out, build_report(db, out, gallery=False, n_boot=20), load_results(db, n_boot=20)


def _csv(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_budget_that_follows_n_puts_the_size_in_a_column(scale_like):
    _, out, _, results = scale_like
    assert results.by_size and budget_varies_with_size(results.runs)
    rows = _csv(os.path.join(out, "tables", "summary.csv"))
    # One row per family, size and solver, never a solver per size.
    keys = [(r["family"], r["size"], r["solver"]) for r in rows]
    assert len(keys) == len(set(keys)) == len(FAMILIES) * len(SIZES) * len(SOLVERS)
    assert {r["solver"] for r in rows} == set(SOLVERS) and {r["size"] for r in rows} == {"100", "1000", "3000"}
    by = {(r["family"], r["size"], r["solver"]): r for r in rows}
    assert float(by["gaps3d", "1000", "neal"]["success_rate"]) == pytest.approx(2 / 3)
    assert float(by["gaps3d", "3000", "neal"]["success_rate"]) == 0.0
    # The campaign table says the budget each size got, in one row per solver.
    solvers = {r["solver"]: r for r in _csv(os.path.join(out, "tables", "campaign_solvers.csv"))}
    assert set(solvers) == set(SOLVERS)
    assert "n ≈ 100: sweeps=3125, 2 s" in solvers["neal"]["params"] and "n ≈ 3000: sweeps=100" in solvers["neal"]["params"]


def test_a_fixed_budget_keeps_one_row_per_family_and_solver(tmp_path):
    db = str(tmp_path / "fixed.sqlite")
    _write(db)
    import sqlite3

    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE runs SET time_limit = 5.0, params = '{}'")
    results = load_results(db, n_boot=20)
    assert not results.by_size
    table = tables.summary(results.scored, results.instances, results.optima, n_boot=20, by_size=results.by_size)
    assert "size" not in table.rows[0] and len(table.rows) == len(FAMILIES) * len(SOLVERS)
    assert isinstance(CURVE_FUNCTIONS["performance_profile"](results), Curve)  # one profile, not panels


def test_profile_per_size_and_one_connected_line_per_solver(scale_like):
    _, out, _, results = scale_like
    panels = curves.performance_profiles_by_size(results.pairs)
    assert [p.title.split(" ")[2] for p in panels] == ["100", "1000", "3000"]
    for panel in panels:
        assert sorted(s.label for s in panel.series) == sorted(SOLVERS)
        assert panel.title.endswith("(2 of 2 instances)")  # over the two instances of that size only
    gap = curves.gap_vs_n(results.pairs)
    assert sorted(s.label for s in gap.series) == sorted(SOLVERS)
    for series in gap.series:  # one point per target size: n = 96 and 104 are both "100"
        assert list(series.x) == [100.0, 1000.0, 3000.0] and np.all(np.isfinite(series.y))
    spectral = next(s for s in gap.series if s.label == "spectral")
    assert spectral.y == pytest.approx([0.02, 0.02, 0.02])
    tts = curves.tts_vs_n(results.pairs)
    assert sorted(s.label for s in tts.series) == sorted(SOLVERS)
    rows = _csv(os.path.join(out, "figures", "performance_profile.csv"))
    assert {r["label"].split(": ")[1] for r in rows} == set(SOLVERS)


def test_overview_names_the_winner_per_family_and_size_with_its_margin(scale_like):
    _, out, written, results = scale_like
    cells = overview.winner_cells(overview.cell_rows(results.scored))
    assert len(cells) == len(FAMILIES) * len(SIZES)
    by = {(c["family"], c["size"]): c for c in cells}
    # rank2 and neal both reach E* at 1000 on 3 and 2 of 3 runs: +33 pp.
    assert by["gaps3d", 1000]["winner"] == "rank2" and by["gaps3d", 1000]["runner_up"] == "neal"
    assert by["gaps3d", 1000]["margin"] == "+33 pp of runs at E*"
    # At 3000 only rank2 reaches E*; the runner-up is spectral, which is closer (gap 0.02 < 0.05).
    assert by["soup3d", 3000]["runner_up"] == "spectral" and by["soup3d", 3000]["margin"] == "+100 pp of runs at E*"
    readme = open(written["readme"], encoding="utf-8").read()
    top = readme.split("## Summary")[0]
    assert "## Overview" in top and "| family | n ≈ 100 | n ≈ 1000 | n ≈ 3000 |" in top
    assert "figures/gap_vs_n.png" in top  # the key figure beside the table
    assert "argmin E is not the truth** (beyond a global flip) on instances of soup3d (3 of 3)" in top
    assert "argmin E is the truth on every instance of gaps3d" in top
    assert os.path.isfile(os.path.join(out, "tables", "overview.csv"))


def test_margin_texts():
    def row(reached, time, gap, solver="a"):
        return {"reached": reached, "median_time_to_best": time, "median_gap": gap, "solver": solver}

    assert overview.margin_text(row(1.0, 0.1, 0.0), row(1.0, 0.5, 0.0)) == "×5 faster to E*"
    assert overview.margin_text(row(1.0, 0.1, 0.0), row(1.0, 0.102, 0.0)) == "tied on share and time"
    assert overview.margin_text(row(0.0, float("inf"), 1e-3), row(0.0, float("inf"), 5e-3)) == \
        "median gap 0.001 vs 0.005"
    assert overview.margin_text(row(1.0, 0.1, 0.0), None) == "no other solver"
    failed = [{"family": "f", "size": 100, "solver": name, "runs": 3, "instances": 1, "reached": 0.0,
               "median_time_to_best": float("inf"), "median_gap": float("nan")} for name in ("a", "b")]
    (cell,) = overview.winner_cells(failed)
    assert cell["winner"] is None and cell["margin"] == "no solver returned a solution"


def _crowded_curve(kind, k=9):
    """Series that fill the whole axes, the upper right corner included (where a legend would go)."""
    x = np.geomspace(1, 100, 30)
    series = [Series(f"solver-{i}[budget=long-label-{i}]", x, np.linspace(0.0, 1.0, 30) ** (0.2 + i / 4))
              for i in range(k)]
    return Curve(name="crowded", title="A title that must stay visible", xlabel="x", ylabel="y", series=series,
                 kind=kind, xscale="log", note="A note under the axes.")


def _check_layout(fig: Figure):
    assert legend_overlaps(fig) == []
    renderer = fig.canvas.get_renderer()
    figure_box = fig.bbox
    for text in [ax.title for ax in fig.axes if ax.axison] + ([fig._suptitle] if fig._suptitle else []):
        box = text.get_window_extent(renderer)
        assert box.x0 >= figure_box.x0 - 1 and box.x1 <= figure_box.x1 + 1 and box.y1 <= figure_box.y1 + 1


@pytest.mark.parametrize("kind", ["line", "step", "scatter"])
def test_legends_never_cover_the_axes(kind):
    fig = draw_curve(_crowded_curve(kind))
    _check_layout(fig)
    assert fig.legends and not any(ax.get_legend() for ax in fig.axes)


def test_long_labels_go_under_the_axes_whole():
    curve = _crowded_curve("line", 3)
    for series in curve.series:
        series.label = "gaps2d (gap width in units of the mean edge length)"[: 40 + len(curve.series)] + series.label
    fig = draw_curve(curve)
    _check_layout(fig)
    legend_box = fig.legends[0].get_window_extent(fig.canvas.get_renderer())
    assert legend_box.y1 <= fig.axes[0].get_window_extent(fig.canvas.get_renderer()).y0


def test_panel_legend_is_outside_every_panel():
    fig = draw_panels([_crowded_curve("step"), _crowded_curve("line", 4), _crowded_curve("step", 6)], "Panels")
    _check_layout(fig)
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == 9


def test_an_axes_legend_inside_the_data_area_is_caught():
    """The check itself: a legend placed on the axes is reported."""
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1], label="a")
    ax.legend(loc="upper left")
    assert legend_overlaps(fig) == [(ax.get_legend(), ax)]


def test_every_report_figure_keeps_its_legend_off_the_data(scale_like):
    _, _, _, results = scale_like
    for name, compute in CURVE_FUNCTIONS.items():
        curve = compute(results)
        fig = draw_panels(curve, name) if isinstance(curve, list) else draw_curve(curve)
        _check_layout(fig)


def test_orienter_overview_picks_the_most_accurate_and_says_where_argmin_e_misses():
    rows = [{"family": "gaps3d", "K": 10, "case": c, "seed": 0, "orienter": o, "status": "ok", "score": s}
            for c in ("cow", "bone") for o, s in (("auto", 1.0), ("rays", 0.99), ("trimesh", 0.5))]
    rows += [{"family": "gaps3d", "K": 50, "case": "cow", "seed": 0, "orienter": "auto", "status": "error",
              "score": float("nan")},
             {"family": "gaps3d", "K": 50, "case": "cow", "seed": 0, "orienter": "rays", "status": "ok", "score": 0.9}]
    cells = overview.orienter_cells(rows, ["auto", "rays", "trimesh"])
    assert [(c["size"], c["winner"], c["runner_up"], c["margin"]) for c in cells] == [
        (10, "auto", "rays", "+0.010 accuracy"), (50, "rays", "auto", "+0.900 accuracy")]  # a failure scores 0
    assert cells[0]["instances"] == 2
    runs = [{"solver": "dirichlet", "status": "ok", "family": "open3d", "truth_mismatch": True,
             "info": {"proven_optimal": True}},
            {"solver": "dirichlet", "status": "ok", "family": "open3d", "truth_mismatch": False,
             "info": {"proven_optimal": True}},
            {"solver": "dirichlet", "status": "ok", "family": "gaps3d", "truth_mismatch": True,
             "info": {"proven_optimal": False}},
            {"solver": "rays", "status": "ok", "family": "gaps3d", "truth_mismatch": True, "info": {}}]
    line = overview.energy_argmin_line(runs, "dirichlet")
    assert "**argmin E is not the truth**" in line and "on open3d (1 of 2 runs)" in line
    assert "best-found (not proven) minimum misorients on gaps3d (1 of 1 runs)" in line
