"""The scale report's sections: draws the time-to-target curves and writes the tables and Markdown.

:func:`scale_sections` is called by :func:`qubo_bench.report.build.build_report`; it returns no
lines when the store holds no runs of a scale campaign. The numbers come from
:mod:`qubo_bench.report.scale`.
"""

from __future__ import annotations

import os

from matplotlib.ticker import NullFormatter

from qubo_bench.report import scale
from qubo_bench.report.curves_data import Curve
from qubo_bench.report.figures import draw_panels, write_panels
from qubo_bench.report.writers import Column, Table, to_markdown, write_table
from qubo_bench.scoring.certificates import CERTIFIED_RTOL
from qubo_bench.scoring.sizes import nominal_size
from qubo_bench.values import text_cell

__all__ = ["scale_sections", "draw_time_to_target", "plot_time_to_target", "best_energy_table", "winner_table", "gap_table"]


def plot_time_to_target(ax, curve: Curve, styles: dict) -> None:
    """Step curves on a log time axis starting at the curve's first x (not at 1 like profiles)."""
    for s in curve.series:
        color, _ = styles[s.label]
        ax.step(s.x, s.y, where="post", color=color, label=s.label, lw=1.8)
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())  # a panel spanning less than a decade labels its minor ticks
    ax.set_ylim(*(curve.ylim or (-0.02, 1.02)))


def draw_time_to_target(curves, title: str):
    """The time-to-target curves of one target, a panel per size, one legend outside."""
    return draw_panels(curves, title, plot=plot_time_to_target)


def best_energy_table(rows) -> Table:
    return Table(
        name="scale_best_energy",
        title="Best energy per solver, instance and size (scale campaign)",
        columns=[Column("size", "size"), Column("family", "family"), Column("n", "n"), Column("solver", "solver"),
                 Column("runs", "runs"), Column("declined", "declined"), Column("failed", "failed"),
                 Column("best_energy", "best E", ".6g"), Column("reference_energy", "E*", ".6g"),
                 Column("best_gap", "best gap", ".2e"), Column("median_gap", "median gap", ".2e"),
                 Column("reached", "share at E*", ".0%"), Column("median_time_to_best", "median time to E* [s]")],
        rows=rows,
        notes=["E*: best energy any solver found on the instance (or a proven optimum). gap: (E − E*)/|E*|, "
               "or (E − E*)/energy scale when E* = 0. declined: the solver's own skip() (its reason is in the "
               "store); failed: errors and hard timeouts. Time to E* from the anytime traces, median over "
               "the runs that reached it."],
    )


def winner_table(rows) -> Table:
    return Table(
        name="scale_winners",
        title="Which solver wins at each size and family (scale campaign)",
        columns=[Column("size", "size"), Column("family", "family"), Column("n", "n"), Column("winner", "winner"),
                 Column("reached", "its share at E*", ".0%"),
                 Column("median_time_to_best", "its median time to E* [s]"),
                 Column("runner_up", "runner-up"), Column("also_reaching", "others reaching E*")],
        rows=rows,
        notes=["Winner: the largest share of runs reaching E*, then the lowest median time to E* (traces), "
               "then the lowest median gap."],
    )


def gap_table(solvers, rows) -> Table:
    return Table(
        name="scale_median_gap",
        title="Median gap to E* per solver, size and family (scale campaign)",
        columns=[Column("size", "size"), Column("family", "family"), Column("n", "n"),
                 Column("reference_energy", "E*", ".6g")] + [Column(s, s, ".1e") for s in solvers],
        rows=rows,
        notes=["Median over the solver's seeds of (E − E*)/|E*| (/energy scale when E* = 0); 0 = every median "
               "run at E*; — : declined or failed in every run."],
    )


def _wins_by_size(winners) -> list:
    """One line per size: how many families each solver wins."""
    lines = []
    for size in sorted({row["size"] for row in winners}):
        counts = {}
        for row in winners:
            if row["size"] == size:
                counts[row["winner"]] = counts.get(row["winner"], 0) + 1
        text = ", ".join(f"{solver} {k}" for solver, k in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
        lines.append(f"- n ≈ {size}: families won — {text}.")
    return lines


def _difficulty_lines(rows) -> list:
    """One Markdown line per family: its verdict at each size, who reached E*, and E*'s certificate."""
    by_family = {}
    for row in rows:
        by_family.setdefault(row["family"], []).append(row)
    lines = []
    for family, family_rows in by_family.items():
        parts = []
        for row in family_rows:
            who = ", ".join(row["always"]) or ", ".join(row["ever"]) or "no solver"
            how = "every run of" if row["always"] else "some runs of" if row["ever"] else ""
            text = f"n = {row['n']}: **{row['verdict']}** (E* in {how} {who}; {len(row['ran'])} solvers ran"
            if row["declined"]:
                text += f", declined or failed: {', '.join(row['declined'])}"
            gap = row["certified_gap"]
            if gap == gap:  # a stored bound
                text += ("; E* certified optimal" if gap <= CERTIFIED_RTOL
                         else f"; certified gap of E* {text_cell(gap)}, relative")
            parts.append(text + ")")
        lines.append(f"- {family}: " + "; ".join(parts) + ".")
    return lines


def scale_sections(scored_runs, instances, out_dir, *, prefix: str = scale.SCALE_CAMPAIGN_PREFIX) -> dict:
    """Write the scale figures and tables under ``out_dir`` and return their Markdown.

    Parameters
    ----------
    scored_runs : list of dict
        :func:`qubo_bench.scoring.score_runs` output for the whole store.
    instances : dict
        ``instance_key -> record``.
    out_dir : path
        The report directory (figures go to ``figures/``, tables to ``tables/``).

    Returns
    -------
    dict
        ``lines`` (Markdown, empty without scale runs), ``figures`` and ``tables`` (written paths).
    """
    runs = scale.scale_runs(scored_runs, prefix)
    written = {"lines": [], "figures": [], "tables": []}
    if not runs:
        return written
    figure_dir, table_dir = os.path.join(out_dir, "figures"), os.path.join(out_dir, "tables")
    best = scale.best_energy_rows(runs, instances)
    winners = scale.winner_rows(best)
    lines = ["## Scale: where the solvers part ways", "",
             f"{len(runs)} solver runs of the scale campaign ({len({r['instance_key'] for r in runs})} instances); "
             "every solver had the same time limit at each size (see the campaign table below).", ""]
    lines += _wins_by_size(winners) + [""]
    lines += ["### Where the instances are easy and where they are hard", "",
              "Easy: at least half of the solvers that returned a solution (and at least two) reached E* in "
              "every run; hard: at most one solver reached E* in any run; mixed: in between. The certificate "
              "is the stored lower bound (`run --bounds`); without one, E* is only the best energy found.", ""]
    lines += _difficulty_lines(scale.difficulty_rows(best, runs)) + [""]
    sizes = sorted({nominal_size(int(r["n"])) for r in runs})
    for target in scale.TARGETS:
        curves = [scale.time_to_target_curve(runs, size, target) for size in sizes]
        name, title = f"time_to_target_{scale.target_name(target)}", scale.target_title(target)
        written["figures"].extend(write_panels(curves, name, title, figure_dir, plot=plot_time_to_target))
        lines += [f"**{title}.** {curves[0].note}", "", f"![{name}](figures/{name}.png)", "",
                  f"[PDF](figures/{name}.pdf) · [data](figures/{name}.csv)", ""]
    for table in (winner_table(winners), gap_table(*scale.gap_pivot_rows(best)), best_energy_table(best)):
        written["tables"].extend(write_table(table, table_dir).values())
        lines += [f"### {table.title}", "", to_markdown(table),
                  f"[CSV](tables/{table.name}.csv) · [LaTeX](tables/{table.name}.tex)", ""]
    written["lines"] = lines
    return written

