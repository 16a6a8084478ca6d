"""The real-mesh orientation comparison written out: ``orient_real.{md,csv,png}``.

The data is :func:`qubo_bench.report.orient_cases.case_table` of the store's orienter runs; this
module writes the Markdown tables, the CSV and the figure. ``qubo-bench report`` calls
:func:`orient_sections` for every store; it writes only when the store holds runs of the default
orienter on cases with a patch count.
"""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from qubo_bench.orienter_names import DEFAULT_ORIENTER
from qubo_bench.report.orient_cases import case_table
from qubo_bench.results.orienter_runs import orienter_rows

__all__ = ["write_orient_files", "orient_sections"]


def _markdown(table, orienters) -> str:
    head = ["family", "case", "K", "runs", *orienters, "best baseline", "margin"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for entry in table:
        cells = [entry["family"], entry["case"], str(entry["K"]), str(entry["runs"])]
        for name in orienters:
            value = entry[name]
            text = "—" if math.isnan(value) else f"{value:.3f}"
            if entry.get(f"{name} errors"):
                text += f" ({entry[f'{name} errors']} err)"
            if name == DEFAULT_ORIENTER and entry.get("default wins") is False:
                text = f"**{text}**"
            cells.append(text)
        cells.append(entry.get("best baseline", ""))
        margin = entry.get("margin")
        cells.append("" if margin is None else f"{margin:+.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _times_markdown(table, orienters) -> str:
    head = ["family", "case", "K", *[f"{o} s" for o in orienters]]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for entry in table:
        cells = [entry["family"], entry["case"], str(entry["K"])]
        cells += ["—" if math.isnan(entry[f"{o} s"]) else f"{entry[f'{o} s']:.2f}" for o in orienters]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _figure(table, orienters, path) -> None:
    """Accuracy per case, a panel per family, one marker per orienter; the legend outside the panels."""
    from qubo_bench.report.figures import new_figure, outside_legend

    families = sorted({e["family"] for e in table})
    fig = new_figure(width=13.5, height=3.2 * len(families) + 0.6)
    axes = fig.subplots(len(families), 1, squeeze=False)
    markers = "osD^v<>px"
    for ax, family in zip(axes[:, 0], families):
        cases = [e for e in table if e["family"] == family]
        x = np.arange(len(cases))
        for i, name in enumerate(orienters):
            values = [e[name] for e in cases]
            ax.plot(x + (i - len(orienters) / 2) * 0.06, values, markers[i % len(markers)],
                    label=name, markersize=7 if name == DEFAULT_ORIENTER else 4,
                    color="black" if name == DEFAULT_ORIENTER else None, zorder=3 if name == DEFAULT_ORIENTER else 2)
        ax.set_xticks(x)
        ax.set_xticklabels([f"{e['case'].split('/')[-1]} K={e['K']}" for e in cases], rotation=60, fontsize=7)
        ax.set_ylabel("accuracy" + (" (up to flip)" if family == "open3d" else ""))
        ax.set_title(family)
        shown = [e[name] for e in cases for name in orienters if not math.isnan(e[name])]
        ax.set_ylim(min([0.45, *[v - 0.03 for v in shown]]), 1.02)  # every point in view, a coin toss included
        ax.grid(alpha=0.3)
    outside_legend(fig, list(axes[:, 0]))
    fig.savefig(path, metadata={"Software": None})


def write_orient_files(table, orienters, out_dir) -> list:
    """Write ``orient_real.md``, ``orient_real.csv`` and ``orient_real.png`` into ``out_dir``.

    Parameters
    ----------
    table, orienters
        :func:`~qubo_bench.report.orient_cases.case_table`'s output.
    out_dir : path

    Returns
    -------
    list of str
        The written paths.
    """
    os.makedirs(out_dir, exist_ok=True)
    paths = [os.path.join(out_dir, f"orient_real.{suffix}") for suffix in ("md", "csv", "png")]
    with open(paths[0], "w", encoding="utf-8") as out:
        out.write("Mean area-weighted accuracy over the seeds (open3d: up to a global flip); **bold**: the default "
                  "(`auto`) below the best baseline; margin = auto − best baseline.\n\n")
        out.write(_markdown(table, orienters))
        out.write("\nMean wall time per run (seconds, orienter only, inside a campaign worker):\n\n")
        out.write(_times_markdown(table, orienters))
    columns = ["family", "case", "K", "runs"] + [f"{o}{suffix}" for o in orienters for suffix in ("", " worst", " s")] \
        + ["best baseline", "margin", "default wins"]
    with open(paths[1], "w", newline="", encoding="utf-8") as out:
        writer = csv.DictWriter(out, columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(table)
    _figure(table, orienters, paths[2])
    return paths


def orient_sections(runs, instances, out_dir) -> dict:
    """The orienter comparison of a store, written under ``out_dir``, and its Markdown.

    Written only when the store holds runs of the default orienter on cases with a patch count
    (the real-mesh orientation campaign, ``qubo_bench/campaign/orient_real.toml``).

    Parameters
    ----------
    runs : list of dict
        Run records of the store.
    instances : dict
        ``instance_key -> record``.
    out_dir : path
        The report directory.

    Returns
    -------
    dict
        ``lines`` (Markdown, empty when not written), ``tables`` and ``figures`` (written paths).
    """
    rows = [r for r in orienter_rows(runs, instances) if r["K"] is not None]
    written = {"lines": [], "tables": [], "figures": []}
    if not any(r["orienter"] == DEFAULT_ORIENTER for r in rows):
        return written
    table, orienters = case_table(rows)
    md, csv_path, png = write_orient_files(table, orienters, out_dir)
    written["tables"] += [md, csv_path]
    written["figures"].append(png)
    judged = [e for e in table if "default wins" in e]
    written["lines"] = [
        "## Orienting real meshes: every orienter per case", "",
        f"{len(table)} cases (family, mesh or shape, patch count K); the default orienter (`{DEFAULT_ORIENTER}`) "
        f"matches or beats the best baseline in {sum(e['default wins'] for e in judged)} of {len(judged)}. "
        f"Table: [orient_real.md]({os.path.basename(md)}) ([CSV]({os.path.basename(csv_path)})).", "",
        f"![accuracy per case and orienter]({os.path.basename(png)})", ""]
    return written
