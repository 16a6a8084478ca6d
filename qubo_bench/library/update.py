"""Improving a library's best-knowns from a results store, with provenance, never against a proof.

A store's runs match a library instance by content: their instance key is either the key a
campaign that generates the instance gets (``instance_key`` in the manifest) or the key of a
campaign that reads the library's energy file (``problem_key``). For every matching run with
spins, the energy is recomputed from the instance's Q (the stored energy is not used), and its
truth accuracy from the instance's truth. A run replaces the best-known solution only when its
recomputed energy is lower by more than the tolerance (``scoring.metrics.reference_tolerance``),
and never when the best-known is proven or certified optimal (a lower energy there means the
store or the proof is wrong: it is reported, not taken). Certified lower bounds stored with the
runs raise the manifest's bound (never lower it). The store is read through
:func:`qubo_bench.results.scored.read_scored`, read-only.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field

from qubo_bench.errors import InputError

__all__ = ["UpdateSummary", "update_library"]


@dataclass
class UpdateSummary:
    """What an update changed: instance names with a better solution, a higher bound, a new status,
    and the warnings (runs that contradict a proof, spins of the wrong length)."""

    matched: int = 0
    improved: list = field(default_factory=list)
    bounds: list = field(default_factory=list)
    status: list = field(default_factory=list)
    warnings: list = field(default_factory=list)

    def text(self) -> str:
        lines = [f"{self.matched} library instances have runs or bounds in the store; "
                 f"{len(self.improved)} better solutions, {len(self.bounds)} higher bounds, "
                 f"{len(self.status)} newly proven or certified"]
        lines += [f"  better: {name}" for name in self.improved]
        lines += [f"  bound: {name}" for name in self.bounds]
        lines += [f"  optimal: {name}" for name in self.status]
        return "\n".join(lines)


def _time_to_energy(trace, energy: float, tol: float):
    """First time in an anytime trace [(t, E), ...] at which E ≤ ``energy`` + ``tol`` (None if never)."""
    for point in trace or ():
        try:
            t, e = float(point[0]), float(point[1])
        except (TypeError, ValueError, IndexError):
            continue
        if math.isfinite(e) and e <= energy + tol:
            return t
    return None


def _candidates(runs, keys) -> list:
    from qubo_bench.scoring.metrics import SOLUTION_STATUSES

    return sorted((r for r in runs if r.get("instance_key") in keys and r.get("status") in SOLUTION_STATUSES
                   and r.get("spins")), key=lambda r: r["run_key"])


def _update_record(record: dict, runs: list, bound_rows: list, truth, store_name: str, summary: UpdateSummary) -> None:
    from qubo_bench.results.store import decode_spins, encode_spins
    from qubo_bench.library.best_known import argmin_differs, optimality_of, solution_scores
    from qubo_bench.scoring.certificates import certified_gap
    from qubo_bench.scoring.metrics import reference_tolerance

    scale = float(record["energy_scale"])
    n = int(record["n"])
    scored = []
    for run in runs:
        spins = decode_spins(run["spins"])
        if len(spins) != n:
            summary.warnings.append(f"{record['name']}: run {run['run_key'][:12]} has {len(spins)} spins, "
                                    f"the instance {n}; ignored")
            continue
        scored.append((solution_scores(truth, spins), run, spins))
    current = record.get("best_energy")
    current = math.inf if current is None else float(current)
    locked = record.get("optimality") in ("proven optimal", "certified optimal")
    if scored:
        scores, run, spins = min(scored, key=lambda item: (item[0]["energy"], float(item[1].get("wall_time") or 0.0),
                                                         item[1]["run_key"]))
        tol = reference_tolerance(min(current, scores["energy"]), scale)
        if scores["energy"] < current - tol:
            if locked:
                summary.warnings.append(
                    f"{record['name']}: run {run['run_key'][:12]} ({run.get('solver')}) has E = {scores['energy']!r}, "
                    f"below the {record['optimality']} E = {current!r}; the proven value is kept")
            else:
                record.update(best_energy=scores["energy"], best_solver=run.get("solver"),
                              best_source=f"store {store_name}", best_run=run["run_key"],
                              best_campaign=run.get("campaign"), best_wall_time=run.get("wall_time"),
                              best_time_to_target=_time_to_energy(run.get("trace"), scores["energy"], tol),
                              best_accuracy=scores["accuracy"])
                record["best_spins"] = encode_spins(spins)
                summary.improved.append(record["name"])
    for row in bound_rows:
        bound = row.get("lower_bound")
        old = record.get("lower_bound")
        if bound is not None and math.isfinite(bound) and (old is None or bound > old):
            record.update(lower_bound=float(bound), bound_source=f"store {store_name}: {row.get('bound_certificate')}")
            summary.bounds.append(record["name"])
    best = record.get("best_energy")
    if best is None:
        return
    tol = reference_tolerance(best, scale)
    if not locked:
        proofs = [s["energy"] for s, r, _ in scored if r.get("proven_optimal") and abs(s["energy"] - best) <= tol]
        record["optimality"] = optimality_of(best, scale, proven_energies=proofs, lower_bound=record.get("lower_bound"))
        if record["optimality"] != "neither":
            summary.status.append(record["name"])
    if record.get("lower_bound") is not None:
        record["certified_gap"] = certified_gap(best, record["lower_bound"], scale).relative
    mismatch = None
    if record.get("best_spins"):
        mismatch = solution_scores(truth, decode_spins(record["best_spins"]))["truth_mismatch"]
    record["argmin_differs_from_truth"] = argmin_differs(best, record["optimality"], record.get("truth_energy"),
                                                         scale, mismatch)


def update_library(directory, db) -> UpdateSummary:
    """Take better best-known solutions and bounds from the results store ``db`` into the library at ``directory``.

    The manifest (JSON and CSV) is rewritten only when something changed. Each energy file used is
    checked against its SHA-256 first.

    Raises
    ------
    InputError
        No manifest, an unreadable store, or an energy file that does not match its hash.
    """
    from qubo_bench.library.best_known import load_instance_truth
    from qubo_bench.library.manifest import file_sha256, read_manifest, write_manifest
    from qubo_bench.results.scored import read_scored

    directory = os.fspath(directory)
    manifest = read_manifest(directory)
    read = read_scored(db)
    store_name = os.path.basename(os.fspath(db))
    summary = UpdateSummary()
    for record in manifest["instances"]:
        keys = {record.get("instance_key"), record.get("problem_key")} - {None}
        runs = _candidates(read.runs, keys)
        bound_rows = [read.instances[k] for k in sorted(keys) if k in read.instances
                      and read.instances[k].get("lower_bound") is not None]
        if not runs and not bound_rows:
            continue
        summary.matched += 1
        entry = record["files"]["npz"]
        path = os.path.join(directory, entry["file"])
        if not os.path.isfile(path) or file_sha256(path) != entry["sha256"]:
            raise InputError(f"{path}: missing or not the file of the manifest (run qubo-bench library verify)")
        _update_record(record, runs, bound_rows, load_instance_truth(path), store_name, summary)
    for line in summary.warnings:
        warnings.warn(line, stacklevel=2)
    if summary.improved or summary.bounds or summary.status:
        write_manifest(directory, manifest)
    return summary
