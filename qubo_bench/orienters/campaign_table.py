"""The real-mesh orientation campaign's table and figure (issue 14 §4): every orienter per case.

A case is (family, base mesh or open shape, patch count K), aggregated over the generator seeds.
Closed meshes are scored as output (the global sign counts); ``open3d`` surfaces, which have no
inside, up to a global flip. Computing (:func:`case_table`) is kept apart from writing and drawing
(:func:`write_report`). ``python -m qubo_bench.orienters.campaign_table DB OUT_DIR`` writes
``OUT_DIR/orient_real.{md,csv}`` and ``OUT_DIR/orient_real.png``.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sqlite3

import numpy as np

__all__ = ["BASELINES", "DEFAULT", "load_runs", "case_table", "write_report"]

#: The orienters that are not energies: the ones the default must match or beat.
BASELINES = ("trimesh", "igl", "rays")
#: The label of the default orienter (``qubo-bench orient`` without options).
DEFAULT = "auto"


def load_runs(db_path) -> list:
    """Orienter runs of a campaign store joined with their instance's generator parameters.

    Returns
    -------
    rows : list of dict
        ``family``, ``case`` (mesh or shape), ``K``, ``seed`` (of the instance), ``orienter``,
        ``status``, ``score`` (accuracy; up to a global flip for ``open3d``), ``wall_time``, ``n``.
    """
    with sqlite3.connect(os.fspath(db_path)) as db:
        instances = {key: json.loads(meta or "{}") for key, meta in db.execute("SELECT instance_key, meta FROM instances")}
        runs = db.execute("SELECT instance_key, family, solver, status, accuracy, accuracy_up_to_flip, wall_time, n "
                          "FROM runs WHERE kind = 'orienter'").fetchall()
    rows = []
    for key, family, solver, status, accuracy, up_to_flip, wall_time, n in runs:
        meta = instances.get(key, {})
        params = meta.get("params", {})
        score = up_to_flip if family == "open3d" else accuracy
        rows.append({
            "family": family, "case": _case_name(params), "K": params.get("patches"),
            "seed": meta.get("seed"), "orienter": solver, "status": status,
            "score": math.nan if score is None else float(score),
            "wall_time": math.nan if wall_time is None else float(wall_time), "n": n,
        })
    return rows


def _case_name(params: dict) -> str:
    """The base mesh or shape, with the subdivision's face factor (``pymeshlab/bunny ×16``)."""
    name = params.get("mesh") or params.get("shape") or ""
    levels = int(params.get("subdivide") or 0)
    return f"{name} ×{4 ** levels}" if levels else name


def case_table(rows) -> tuple[list, list]:
    """Mean and worst score per case and orienter, the best baseline and the default's margin.

    Returns
    -------
    table : list of dict
        One per case: ``family``, ``case``, ``K``, ``runs`` (seeds), per orienter ``<name>``
        (mean score) and ``<name> worst`` and ``<name> s`` (mean seconds), ``best baseline``,
        ``margin`` (default's mean − best baseline's mean) and ``default wins`` (margin ≥ −1e-9).
    orienters : list of str
        Orienter labels in the order first met, the default first.
    """
    orienters = []
    for row in rows:
        if row["orienter"] not in orienters:
            orienters.append(row["orienter"])
    if DEFAULT in orienters:
        orienters.remove(DEFAULT)
        orienters.insert(0, DEFAULT)
    groups: dict[tuple, dict] = {}
    for row in rows:
        groups.setdefault((row["family"], row["case"], row["K"]), {}).setdefault(row["orienter"], []).append(row)
    table = []
    for (family, case, K), by_orienter in sorted(groups.items(), key=lambda item: (item[0][0], item[0][1], item[0][2] or 0)):
        entry = {"family": family, "case": case, "K": K,
                 "runs": max(len(v) for v in by_orienter.values())}
        for name in orienters:
            got = by_orienter.get(name, [])
            scores = np.array([r["score"] if r["status"] == "ok" else 0.0 for r in got], dtype=float)
            times = np.array([r["wall_time"] for r in got if r["status"] == "ok"], dtype=float)
            entry[name] = float(np.nanmean(scores)) if len(scores) else math.nan
            entry[f"{name} worst"] = float(np.nanmin(scores)) if len(scores) else math.nan
            entry[f"{name} s"] = float(np.nanmean(times)) if len(times) else math.nan
            entry[f"{name} errors"] = sum(r["status"] != "ok" for r in got)
        baselines = [b for b in BASELINES if b in orienters and not math.isnan(entry[b])]
        if baselines and DEFAULT in orienters:
            best = max(baselines, key=lambda b: entry[b])
            entry["best baseline"] = best
            entry["margin"] = entry[DEFAULT] - entry[best]
            entry["default wins"] = bool(entry["margin"] >= -1e-9)
        table.append(entry)
    return table, orienters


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
            if name == DEFAULT and entry.get("default wins") is False:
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
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = sorted({e["family"] for e in table})
    fig, axes = plt.subplots(len(families), 1, figsize=(12, 3.2 * len(families)), squeeze=False)
    markers = "osD^v<>px"
    for ax, family in zip(axes[:, 0], families):
        cases = [e for e in table if e["family"] == family]
        x = np.arange(len(cases))
        for i, name in enumerate(orienters):
            values = [e[name] for e in cases]
            ax.plot(x + (i - len(orienters) / 2) * 0.06, values, markers[i % len(markers)],
                    label=name, markersize=7 if name == DEFAULT else 4,
                    color="black" if name == DEFAULT else None, zorder=3 if name == DEFAULT else 2)
        ax.set_xticks(x)
        ax.set_xticklabels([f"{e['case'].split('/')[-1]} K={e['K']}" for e in cases], rotation=60, fontsize=7)
        ax.set_ylabel("accuracy" + (" (up to flip)" if family == "open3d" else ""))
        ax.set_title(family)
        ax.set_ylim(0.45, 1.02)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(ncol=len(orienters), fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_report(db_path, out_dir) -> list:
    """Write ``orient_real.md``, ``orient_real.csv`` and ``orient_real.png`` into ``out_dir``.

    Returns
    -------
    table : list of dict
        :func:`case_table`'s rows.
    """
    rows = load_runs(db_path)
    table, orienters = case_table(rows)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "orient_real.md"), "w", encoding="utf-8") as out:
        out.write("Mean area-weighted accuracy over the seeds (open3d: up to a global flip); **bold**: the default "
                  "(`auto`) below the best baseline; margin = auto − best baseline.\n\n")
        out.write(_markdown(table, orienters))
        out.write("\nMean wall time per run (seconds, orienter only, inside a campaign worker):\n\n")
        out.write(_times_markdown(table, orienters))
    columns = ["family", "case", "K", "runs"] + [f"{o}{suffix}" for o in orienters for suffix in ("", " worst", " s")] \
        + ["best baseline", "margin", "default wins"]
    with open(os.path.join(out_dir, "orient_real.csv"), "w", newline="", encoding="utf-8") as out:
        writer = csv.DictWriter(out, columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(table)
    _figure(table, orienters, os.path.join(out_dir, "orient_real.png"))
    return table


def main(argv=None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="Table and figure of the real-mesh orientation campaign.")
    parser.add_argument("db", help="campaign results (qubo-bench run qubo_bench/campaign/orient_real.toml --db DB)")
    parser.add_argument("out_dir")
    args = parser.parse_args(argv)
    table = write_report(args.db, args.out_dir)
    wins = [e for e in table if "default wins" in e]
    print(f"{len(table)} cases; the default matches or beats the best baseline in "
          f"{sum(e['default wins'] for e in wins)} of {len(wins)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
