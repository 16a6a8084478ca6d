"""``qubo-bench report``: every table, figure and gallery of a results store, and the README tying them.

:func:`load_results` reads the store and scores it once with :mod:`qubo_bench.scoring`;
:func:`build_report` hands that to the table, curve and gallery functions and writes the files.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from qubo_bench import scoring
from qubo_bench.results.scored import ScoredResults, read_scored
from qubo_bench.report import certificate_tables, curves, overview, tables
from qubo_bench.report.figures import write_curve, write_panels
from qubo_bench.report.writers import short_labels, to_markdown, write_table
from qubo_bench.values import is_missing

__all__ = ["Results", "load_results", "build_report", "CURVE_FUNCTIONS"]


@dataclass
class Results(ScoredResults):
    """A results store, read and scored (:class:`qubo_bench.results.scored.ScoredResults`), with the
    :func:`scoring.solver_instance_table` rows as ``pairs``, and ``by_size``: whether some solver's
    budget follows n (:func:`scoring.budget_varies_with_size`), so tables and figures show the size."""

    pairs: list = None
    by_size: bool = False


def load_results(db, *, references=None, n_boot=200, seed=0) -> Results:
    """Read the store at ``db`` and score it (:func:`qubo_bench.results.scored.read_scored`).

    Parameters
    ----------
    db : path
        A results SQLite file written by ``qubo-bench run``.
    references : collection of str, optional
        Solvers whose runs count for the reference optimum (all when None; proofs always count).
    n_boot, seed : int
        Bootstrap resamples and seed for the TTS99 intervals.
    """
    read = read_scored(db, references=references, require_runs=True)
    pairs = scoring.solver_instance_table(read.scored, n_boot=n_boot, seed=seed)
    return Results(read.runs, read.instances, read.environments, read.scored, read.optima, pairs,
                   scoring.budget_varies_with_size(read.runs))


def assembly_rows(results: Results) -> list:
    """One row per instance with the assembly time the campaign stored (its one method).

    The campaign records the assembly it did in each instance's ``meta["assembly"]`` (method,
    dimension, and the wall time of patch extraction plus assembly).
    """
    rows = []
    for record in results.instances.values():
        assembly = (record.get("meta") or {}).get("assembly")
        if isinstance(assembly, dict) and assembly.get("time") is not None:
            rows.append({"method": assembly.get("method", "?"), "dim": record.get("dim"), "n": record.get("n"),
                         "assembly_time": assembly["time"]})
    return rows


def _performance_profile(results: Results):
    """One profile over all instances, or one panel per size where the budgets follow n."""
    if results.by_size:
        return curves.performance_profiles_by_size(results.pairs)
    return curves.performance_profile(results.pairs)


#: The figures of a report: name -> function of :class:`Results` returning a Curve, or a list of
#: Curves drawn as the panels of one figure.
CURVE_FUNCTIONS = {
    "performance_profile": _performance_profile,
    "tts_vs_n": lambda r: curves.tts_vs_n(r.pairs),
    "gap_vs_n": lambda r: curves.gap_vs_n(r.pairs),
    "success_vs_n": lambda r: curves.success_vs_n(r.pairs),
    "gap_distribution": lambda r: curves.gap_distribution(r.scored),
    "accuracy_vs_gap": lambda r: curves.accuracy_vs_gap(r.scored),
    "assembly_time_vs_n": lambda r: curves.assembly_time_vs_n(assembly_rows(r)),
}
#: Titles of the figures drawn as panels.
PANEL_TITLES = {"performance_profile": "Performance profiles (TTS99), one per size"}


def _summary_lines(results: Results, summary_rows) -> list:
    """Plain-language findings computed from the summary rows."""
    statuses = {}
    for run in results.runs:
        statuses[run["status"]] = statuses.get(run["status"], 0) + 1
    families = sorted({r["family"] for r in summary_rows if r["family"] is not None})
    solvers = sorted({r["solver"] for r in summary_rows})
    proven = sum(ref.proven for ref in results.optima.values())
    lines = [
        f"- {len(results.instances)} instances in {len(families)} {'family' if len(families) == 1 else 'families'}, "
        f"{len(solvers)} solvers or orienters, {len(results.runs)} runs ({', '.join(f'{k}: {v}' for k, v in sorted(statuses.items()))}).",
        f"- Reference optimum proven on {proven} of {len(results.optima)} instances (the rest: best "
        "energy found by any run).",
    ]
    kinds = {run["solver"]: run.get("kind", "solver") for run in results.runs}
    shown = short_labels(kinds)
    by_solver = {}
    for row in summary_rows:
        if not is_missing(row.get("success_rate")):
            by_solver.setdefault(row["solver"], []).append(row["success_rate"])
    for kind, what in (("solver", "QUBO solvers"), ("orienter", "orienters (their output scored on the energy)")):
        ranked = sorted(((s, v) for s, v in by_solver.items() if kinds.get(s, "solver") == kind),
                        key=lambda kv: -sum(kv[1]) / len(kv[1]))
        if ranked:
            lines.append(f"- Mean over families of the share of runs reaching E*, {what}: " + ", ".join(
                f"{shown[s]} {sum(v) / len(v):.2f}" for s, v in ranked) + ".")
    best = {}
    for row in summary_rows:
        accuracy = row.get("accuracy")
        if not is_missing(accuracy):
            if row["family"] not in best or accuracy > best[row["family"]][1]:
                best[row["family"]] = (row["solver"], accuracy)
    if best:
        lines.append("- Highest mean ground-truth accuracy per family: " + "; ".join(
            f"{family} {shown[solver]} ({accuracy:.3f})" for family, (solver, accuracy) in sorted(best.items()))
            + ".")
    finished = [run for run in results.runs if run.get("finished_at")]
    if finished:
        first_start = min(run["finished_at"] - (run.get("wall_time") or 0.0) for run in finished)
        span = max(run["finished_at"] for run in finished) - first_start
        assembly = sum(row["assembly_time"] for row in assembly_rows(results))
        lines.append(f"- Time on the machine that ran it: {span / 60:.1f} min from the first run's start to the last "
                     f"run's end (wall clock, all workers), after {assembly / 60:.1f} min of assembling the "
                     f"{len(results.instances)} instances (the sum of their recorded assembly times).")
    return lines


def _figure_section(figures) -> list:
    """``figures``: (name, title, note) of every figure drawn."""
    lines = ["## Figures", ""]
    for name, title, note in figures:
        lines += [f"**{title}.** {note}", "", f"![{name}](figures/{name}.png)", "",
                  f"[PDF](figures/{name}.pdf) · [data](figures/{name}.csv)", ""]
    return lines


def _draw_figures(results: Results, figure_dir) -> tuple:
    """Draw every figure of :data:`CURVE_FUNCTIONS`; returns (written paths, [(name, title, note)])."""
    paths, drawn = [], []
    for name, compute in CURVE_FUNCTIONS.items():
        curve = compute(results)
        if isinstance(curve, list):
            title = PANEL_TITLES.get(name, name)
            if not curve:
                continue
            paths += write_panels(curve, name, title, figure_dir)
            drawn.append((name, title, curve[0].note))
        else:
            paths += write_curve(curve, figure_dir)
            drawn.append((curve.name, curve.title, curve.note))
    return paths, drawn


def _beside(table_lines: list, figure: str) -> list:
    """A Markdown table with a figure beside it (an HTML table of two cells; GitHub renders the
    Markdown inside the first)."""
    return (["<table><tr><td valign=\"top\">", ""] + table_lines
            + ["", f"</td><td valign=\"top\"><img src=\"{figure}\" width=\"420\" alt=\"key figure\"></td>"
                   "</tr></table>", ""])


def _overview_lines(results: Results, key_figure: str, shown: dict) -> tuple:
    """The overview section (Markdown lines) and its long-form table.

    Over the QUBO solvers' runs; a store of orienter runs only (the real-mesh orientation campaign)
    gets the orienter comparison's overview instead (:func:`_orienter_overview_lines`).
    """
    cells = overview.winner_cells(overview.cell_rows(results.scored))
    if not cells:
        orienter = _orienter_overview_lines(results)
        if orienter is not None:
            return orienter
    table = overview.overview_table(cells)
    instance_rows = scoring.instance_table(results.scored, results.instances, results.optima)
    lines = ["## Overview", "",
             "Who wins each family at each size, ranked by the share of runs that reach E*, then the median "
             "time to E* (wall clock), then the median gap; the margin is to the runner-up, in the first of "
             "these where the two differ ([all numbers](tables/overview.csv)).", ""]
    if cells:
        lines += _beside(overview.overview_pivot_lines(cells, shown=shown), f"figures/{key_figure}.png")
    lines += ["- " + overview.argmin_line(instance_rows), ""]
    return lines, table


def _orienter_overview_lines(results: Results):
    """The overview of the orienter comparison, or None when the store has none to compare."""
    from qubo_bench.orienter_names import DEFAULT_ORIENTER, ENERGY_ORIENTERS
    from qubo_bench.report.orient_cases import case_table
    from qubo_bench.results.orienter_runs import orienter_rows

    rows = [r for r in orienter_rows(results.runs, results.instances) if r["K"] is not None]
    if not rows:
        return None
    _, orienters = case_table(rows)
    cells = overview.orienter_cells(rows, orienters)
    lines = ["## Overview", "",
             "The most accurate orienter of each family at each patch count K (mean area-weighted accuracy over "
             "the meshes and seeds; open3d up to a global flip), and its margin to the runner-up "
             f"([all numbers](tables/orient_overview.csv)). The default is `{DEFAULT_ORIENTER}`.", ""]
    lines += _beside(overview.overview_pivot_lines(cells, size_header="K ="), "orient_real.png")
    lines += ["- " + overview.energy_argmin_line(results.runs, ENERGY_ORIENTERS[0]), ""]
    return lines, overview.orienter_overview_table(cells)


def build_report(db, out_dir, *, references=None, n_boot=200, seed=0, gallery=True,
                 gallery_size=3, progress=None) -> dict:
    """Write the report of the store ``db`` into ``out_dir``.

    Parameters
    ----------
    db : path
    out_dir : path
    references : collection of str, optional
        Solvers whose runs count for the reference optimum.
    n_boot, seed : int
        Bootstrap resamples and seed of the TTS99 intervals.
    gallery : bool
        Draw the 2D and 3D picture galleries (needs the instances' generators or files).
    gallery_size : int
        Instances per gallery.
    progress : callable, optional
        Called with one line of text per step.

    Returns
    -------
    dict
        ``"tables"``, ``"figures"``, ``"galleries"``: lists of written paths; ``"readme"``.
    """
    say = progress or (lambda text: None)
    results = load_results(db, references=references, n_boot=n_boot, seed=seed)
    say(f"read {len(results.runs)} runs on {len(results.instances)} instances")
    os.makedirs(out_dir, exist_ok=True)
    table_dir = os.path.join(out_dir, "tables")
    figure_dir = os.path.join(out_dir, "figures")

    summary = tables.summary(results.scored, results.instances, results.optima, n_boot=n_boot, seed=seed,
                             by_size=results.by_size)
    campaign = [tables.campaign_instances(results.instances), tables.campaign_solvers(results.runs),
                tables.environments(results.environments)]
    detail = [tables.per_instance(results.scored, results.instances, results.optima),
              tables.per_solver_instance(results.pairs)]
    extra = [t for t in (tables.accuracy_by_method(results.runs, results.instances),
                         tables.orienter_acceptance(results.runs, results.instances),
                         tables.run_problems(results.runs), tables.failure_messages(results.runs)) if t.rows]
    extra += certificate_tables.report_tables(results)
    extra += [t for t in (tables.field_metrics(results.pairs, results.optima, results.instances),
                          tables.reference_sources(results.instances, results.optima)) if t.rows]
    written = {"tables": [], "figures": [], "galleries": []}
    for table in [summary, *extra, *detail, *campaign]:
        written["tables"].extend(write_table(table, table_dir).values())

    figure_paths, figures_drawn = _draw_figures(results, figure_dir)
    written["figures"].extend(figure_paths)
    # The key figure beside the overview: the gap against n where budgets follow n, else the profile.
    key_figure = "gap_vs_n" if results.by_size else "performance_profile"
    shown = short_labels({run["solver"]: None for run in results.runs})
    overview_lines, overview_table = _overview_lines(results, key_figure, shown)
    written["tables"].extend(write_table(overview_table, table_dir).values())

    gallery_lines = []
    if gallery:
        from qubo_bench.report.report_gallery import report_galleries

        for entry in report_galleries(results, os.path.join(out_dir, "gallery"), per_gallery=gallery_size):
            written["galleries"].extend(entry["paths"])
            png = os.path.relpath(entry["paths"][0], out_dir)
            gallery_lines += [f"### {entry['title']}", "", entry["caption"], "", f"![{entry['title']}]({png})", ""]

    lines = ["# qubo-bench report", "", f"Results store: `{os.path.basename(db)}`. Regenerate with "
             f"`qubo-bench report --db {db} -o {out_dir}`.",
             ""]
    lines += overview_lines
    lines += ["## Summary", ""]
    lines += _summary_lines(results, summary.rows)
    lines += ["", "### Per family" + (", size" if results.by_size else "") + " and solver", "", to_markdown(summary),
              "Also as [CSV](tables/summary.csv) and [LaTeX](tables/summary.tex) (booktabs); per instance "
              "in [instances.csv](tables/instances.csv), per instance and solver in "
              "[solver_instance.csv](tables/solver_instance.csv).", ""]
    for table in extra:
        lines += [f"### {table.title}", "", to_markdown(table),
                  f"[CSV](tables/{table.name}.csv) · [LaTeX](tables/{table.name}.tex)", ""]
    lines += _figure_section(figures_drawn)
    from qubo_bench.report.scale_section import scale_sections

    scale_part = scale_sections(results.scored, results.instances, out_dir)
    written["figures"] += scale_part["figures"]
    written["tables"] += scale_part["tables"]
    lines += scale_part["lines"]
    from qubo_bench.report.orient_section import orient_sections

    orient_part = orient_sections(results.runs, results.instances, out_dir)
    written["figures"] += orient_part["figures"]
    written["tables"] += orient_part["tables"]
    lines += orient_part["lines"]
    if gallery_lines:
        lines += ["## Galleries", ""] + gallery_lines
    lines += ["## What the campaign was", ""] + tables.campaign_setup(results.runs, results.instances) + [""]
    for table in campaign:
        lines += [f"### {table.title}", "", to_markdown(table)]
    readme = os.path.join(out_dir, "README.md")
    with open(readme, "w", encoding="utf-8") as fh:
        fh.write("\n".join(lines).rstrip() + "\n")
    written["readme"] = readme
    return written

