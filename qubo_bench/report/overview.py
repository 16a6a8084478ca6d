"""The overview at the top of a report: who wins per family and size, by how much, and where argmin E
is not the truth.

Data only (rows and Markdown lines); :func:`qubo_bench.report.build.build_report` places them with
the report's key figure beside the table.

- Cells are (family, nominal size) (:func:`~qubo_bench.scoring.sizes.nominal_size`), over the QUBO
  solvers' runs (orienters have no energy to minimise).
- The **main metric** ranks the solvers of a cell: the share of their runs that reach E* (within the
  scoring tolerance), then the median time to E* over the runs that reached it (read from the
  anytime traces, :func:`qubo_bench.scoring.traces.time_to_target`; wall-clock seconds), then the
  median gap. The same ranking as the scale section's winners (:func:`qubo_bench.report.scale.solver_rank`).
- The **margin** is the first of these in which the winner and the runner-up differ: percentage
  points of runs at E*, a speed ratio to E*, or the two median gaps.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from qubo_bench.report.scale import solver_rank
from qubo_bench.report.writers import Column, Table
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.scoring.traces import time_to_target
from qubo_bench.values import is_missing, text_cell

__all__ = ["cell_rows", "winner_cells", "margin_text", "overview_table", "overview_pivot_lines", "argmin_line",
           "orienter_cells", "orienter_overview_table", "energy_argmin_line"]

#: Speed ratios below this are called a tie on time (timer resolution, load noise).
TIME_TIE_RATIO = 1.05


def _median(values) -> float:
    values = [float(v) for v in values if not is_missing(v)]
    return float(np.median(values)) if values else math.nan


def cell_rows(scored_runs) -> list:
    """One row per (family, nominal size, solver): the numbers the ranking uses.

    Returns
    -------
    list of dict
        ``family``, ``size``, ``solver``, ``runs``, ``instances``, ``reached`` (share of runs at
        E*), ``median_time_to_best`` (seconds, over the runs that reached E*; inf when none did),
        ``median_gap`` (over the runs with a solution).
    """
    groups = defaultdict(list)
    for run in scored_runs:
        if run.get("kind", "solver") != "solver" or run.get("n") is None:
            continue
        groups[(run.get("family"), nominal_size(int(run["n"])), run["solver"])].append(run)
    rows = []
    for (family, size, solver), runs in groups.items():
        times = [t for t in (time_to_target(r, 0.0) for r in runs) if math.isfinite(t)]
        rows.append({
            "family": family, "size": size, "solver": solver, "runs": len(runs),
            "instances": len({r["instance_key"] for r in runs}),
            "reached": sum(bool(r.get("reached")) for r in runs) / len(runs),
            "median_time_to_best": float(np.median(times)) if times else math.inf,
            "median_gap": _median(r.get("gap") for r in runs if r.get("status") in ("ok", "timeout")),
        })
    return rows


def margin_text(winner: dict, runner_up: dict | None) -> str:
    """How far ahead the winner is, in the first ranking key where the two differ."""
    if runner_up is None:
        return "no other solver"
    if winner["reached"] > runner_up["reached"]:
        return f"+{100 * (winner['reached'] - runner_up['reached']):.0f} pp of runs at E*"
    w_time, r_time = winner["median_time_to_best"], runner_up["median_time_to_best"]
    if winner["reached"] > 0 and math.isfinite(w_time):
        if not math.isfinite(r_time):
            return "only it reaches E*"
        if w_time > 0 and r_time / w_time >= TIME_TIE_RATIO:
            return f"×{r_time / w_time:.3g} faster to E*"
        if w_time == 0 < r_time:
            return f"E* at once, runner-up after {text_cell(r_time)} s"
        return "tied on share and time"
    w_gap, r_gap = winner["median_gap"], runner_up["median_gap"]
    return f"median gap {text_cell(w_gap, '.2g')} vs {text_cell(r_gap, '.2g')}"


def winner_cells(rows) -> list:
    """Per (family, size): the winner, its numbers, the runner-up and the margin (:func:`margin_text`).

    Parameters
    ----------
    rows : list of dict
        :func:`cell_rows` output.

    Returns
    -------
    list of dict
        ``family``, ``size``, ``instances``, ``winner``, ``reached``, ``median_time_to_best``,
        ``median_gap``, ``runner_up``, ``runner_up_reached``, ``runner_up_time``, ``margin``,
        sorted by family then size.
    """
    groups = defaultdict(list)
    for row in rows:
        groups[(row["family"], row["size"])].append(row)
    out = []
    for (family, size), members in sorted(groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1])):
        ranked = sorted(members, key=solver_rank)
        winner, runner = ranked[0], (ranked[1] if len(ranked) > 1 else None)
        if not any(r["reached"] > 0 or not math.isnan(r["median_gap"]) for r in members):
            # No solver returned a solution here (declines, hard timeouts): nobody wins.
            out.append({"family": family, "size": size, "instances": max(r["instances"] for r in members),
                        "winner": None, "reached": 0.0, "median_time_to_best": math.inf, "median_gap": math.nan,
                        "runner_up": None, "runner_up_reached": math.nan, "runner_up_time": math.nan,
                        "margin": "no solver returned a solution"})
            continue
        out.append({
            "family": family, "size": size, "instances": max(r["instances"] for r in members),
            "winner": winner["solver"], "reached": winner["reached"],
            "median_time_to_best": winner["median_time_to_best"], "median_gap": winner["median_gap"],
            "runner_up": runner["solver"] if runner else None,
            "runner_up_reached": runner["reached"] if runner else math.nan,
            "runner_up_time": runner["median_time_to_best"] if runner else math.nan,
            "margin": margin_text(winner, runner),
        })
    return out


def overview_table(cells) -> Table:
    """The winners in long form, with every number (written as ``tables/overview.csv``)."""
    return Table(
        name="overview",
        title="Winner per family and size, and its margin to the runner-up",
        columns=[Column("family", "family"), Column("size", "n ≈"), Column("instances", "instances"),
                 Column("winner", "winner"), Column("reached", "its share at E*", ".0%"),
                 Column("median_time_to_best", "its median time to E* [s]", ".3g", clock=True),
                 Column("runner_up", "runner-up"), Column("runner_up_reached", "runner-up's share at E*", ".0%"),
                 Column("runner_up_time", "runner-up's median time to E* [s]", ".3g", clock=True),
                 Column("margin", "margin")],
        rows=cells,
        notes=["Ranking: share of runs reaching E*, then median time to E* (anytime traces, wall-clock "
               "seconds: depends on the machine and its load), then median gap."],
    )


def _cell_text(cell, shown) -> str:
    if cell["winner"] is None:
        return f"— ({cell['margin']})"
    runner = shown.get(cell["runner_up"], cell["runner_up"])
    return f"**{shown.get(cell['winner'], cell['winner'])}** ({cell['margin']}" + (f", over {runner})" if runner else ")")


def orienter_cells(rows, orienters) -> list:
    """The orienter comparison's winners: per (family, K), the orienter with the highest mean accuracy.

    Parameters
    ----------
    rows : list of dict
        :func:`qubo_bench.results.orienter_runs.orienter_rows` (``family``, ``K``, ``orienter``,
        ``status``, ``score``: accuracy, up to a global flip on open surfaces); a failed run scores 0,
        as in the case table.
    orienters : list of str
        The orienters compared.

    Returns
    -------
    list of dict
        ``family``, ``size`` (K), ``instances``, ``winner``, ``accuracy``, ``runner_up``,
        ``runner_up_accuracy``, ``margin`` (text: accuracy points over the runner-up).
    """
    groups = defaultdict(lambda: defaultdict(list))
    instances = defaultdict(set)
    for row in rows:
        if row.get("K") is None or row["orienter"] not in orienters:
            continue
        groups[(row["family"], row["K"])][row["orienter"]].append(row["score"] if row["status"] == "ok" else 0.0)
        instances[(row["family"], row["K"])].add((row.get("case"), row.get("seed")))
    out = []
    for (family, k), by_orienter in sorted(groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1])):
        means = sorted(((float(np.nanmean(v)), name) for name, v in by_orienter.items()), key=lambda m: (-m[0], m[1]))
        (best, winner), runner = means[0], (means[1] if len(means) > 1 else None)
        margin = "no other orienter" if runner is None else (
            "tie" if best - runner[0] < 5e-4 else f"+{best - runner[0]:.3f} accuracy")
        out.append({"family": family, "size": k, "instances": len(instances[(family, k)]), "winner": winner,
                    "accuracy": best, "runner_up": runner[1] if runner else None,
                    "runner_up_accuracy": runner[0] if runner else math.nan, "margin": margin})
    return out


def orienter_overview_table(cells) -> Table:
    """The orienter winners in long form (``orient_overview.csv``)."""
    return Table(
        name="orient_overview",
        title="Most accurate orienter per family and patch count, and its margin to the runner-up",
        columns=[Column("family", "family"), Column("size", "K"), Column("instances", "instances"),
                 Column("winner", "winner"), Column("accuracy", "its mean accuracy", ".3f"),
                 Column("runner_up", "runner-up"), Column("runner_up_accuracy", "runner-up's accuracy", ".3f"),
                 Column("margin", "margin")],
        rows=cells,
        notes=["Mean area-weighted accuracy over the cases (meshes) and seeds of the cell; open3d up to a "
               "global flip; a failed run counts 0. Ties (< 0.0005) go to the name."],
    )


def energy_argmin_line(runs, energy_orienter: str) -> str:
    """Where the plain energy orienter's minimum misorients faces: argmin E against the truth.

    The energy orienter minimises E exactly on small cases (``info["proven_optimal"]``) and by
    restarts on large ones; a proven minimum that differs from the truth (beyond a global flip)
    shows that argmin E is not the truth there, a best-found one only that the minimum found is not.
    """
    proven, found = defaultdict(lambda: [0, 0]), defaultdict(lambda: [0, 0])
    for run in runs:
        if run.get("solver") != energy_orienter or run.get("status") != "ok" or run.get("truth_mismatch") is None:
            continue
        info = run.get("info") if isinstance(run.get("info"), dict) else {}
        counts = (proven if info.get("proven_optimal") else found)[run.get("family")]
        counts[0] += bool(run["truth_mismatch"])
        counts[1] += 1
    if not proven and not found:
        return f"No run of `{energy_orienter}` with a ground truth: where argmin E is not the truth is not known here."

    def listed(table):
        return ", ".join(f"{family} ({bad} of {total} runs)" for family, (bad, total) in sorted(table.items()) if bad)

    parts = []
    if listed(proven):
        parts.append(f"**argmin E is not the truth** (a proven minimum of `{energy_orienter}` misorients faces beyond a "
                     f"global flip) on {listed(proven)}")
    elif proven:
        parts.append(f"every proven minimum of `{energy_orienter}` is the truth up to a global flip")
    if listed(found):
        parts.append(f"its best-found (not proven) minimum misorients on {listed(found)}: there argmin E may be "
                     "the truth and the search short of it, or not")
    return "; ".join(parts) + "."


def overview_pivot_lines(cells, *, shown=None, size_header: str = "n ≈") -> list:
    """Markdown: a row per family, a column per size, each cell ``**winner** (margin, over runner-up)``.

    When fewer than half of the family × size cells hold instances (families generated at sizes of
    their own), a row per occupied cell instead: ``family | n ≈ | winner (margin, over runner-up)``.

    Parameters
    ----------
    cells : list of dict
        :func:`winner_cells` output.
    shown : dict, optional
        Solver label -> the label shown (:func:`qubo_bench.report.writers.short_labels`).
    """
    shown = shown or {}
    sizes = sorted({c["size"] for c in cells})
    families = sorted({c["family"] for c in cells}, key=str)
    by_cell = {(c["family"], c["size"]): c for c in cells}
    if 2 * len(cells) < len(sizes) * len(families):
        lines = [f"| family | {size_header} | winner (margin, over runner-up) |", "| --- | ---: | --- |"]
        for cell in cells:
            lines.append(f"| {cell['family']} | {cell['size']} | {_cell_text(cell, shown)} |")
        return lines
    lines = ["| family | " + " | ".join(f"{size_header} {s}" for s in sizes) + " |",
             "| --- | " + " | ".join("---" for _ in sizes) + " |"]
    for family in families:
        cells_text = []
        for size in sizes:
            cell = by_cell.get((family, size))
            if cell is None:
                cells_text.append("·")
                continue
            cells_text.append(_cell_text(cell, shown))
        lines.append(f"| {family} | " + " | ".join(cells_text) + " |")
    return lines


def argmin_line(instance_rows) -> str:
    """One line: the families on whose instances argmin E differs from the truth (beyond a global flip).

    Parameters
    ----------
    instance_rows : list of dict
        :func:`qubo_bench.scoring.instance_table` rows (``family``, ``argmin_differs_from_truth``).
    """
    by_family = defaultdict(list)
    for row in instance_rows:
        if row.get("argmin_differs_from_truth") is not None:
            by_family[row["family"]].append(bool(row["argmin_differs_from_truth"]))
    if not by_family:
        return "No instance has a ground truth: whether argmin E is the truth is not known here."
    wrong = [f"{family} ({sum(flags)} of {len(flags)})" for family, flags in sorted(by_family.items()) if any(flags)]
    right = [family for family, flags in sorted(by_family.items()) if not any(flags)]
    parts = []
    if wrong:
        parts.append("**argmin E is not the truth** (beyond a global flip) on instances of " + ", ".join(wrong)
                     + ": there even the optimum misorients faces, which no solver can fix (MATH.md §8–§9)")
    if right:
        parts.append("argmin E is the truth on every instance of " + ", ".join(right))
    return "; ".join(parts) + "."
