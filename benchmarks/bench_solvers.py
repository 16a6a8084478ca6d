"""Solver benchmarks and validation (issue 4): run ``python benchmarks/bench_solvers.py [SECTION ...]``.

Sections (all by default):

- ``exhaustive``: against ``dimod.ExactSolver`` on the same problems at n = 16, 20, 22 (one run
  each for ExactSolver, median of several for ours), then the largest n solved within 60 s.
- ``cpsat``: time to prove optimality on bqp50.1–10 (checked against the best-known values) and
  on dense random Ising problems of n = 30, 40, 50.
- ``neal``: success probability per read and TTS99 on bqp50 and bqp100 (reaching the best-known
  value counts as success).
- ``overhead``: harness over a bare ``solver.solve`` call, n = 1000 dense.
- ``wrappers``: each dimod-backed solver (neal, tabu, steepest-descent) through the harness
  against its raw sampler's ``sample`` on the same, prebuilt BQM with the same parameters;
  interleaved runs, median of 5, on bqp250.1 and a dense Gaussian n = 1000 (issue 10 §7).
- ``scale``: every built-in solver on dense Gaussian problems of n = 1 000, 3 000, 10 000 and
  20 000 (or the energy files of ``--scale-files``, e.g. assembled soup3d tori) under a time
  limit: wall time, status or skip reason, energy, time per sweep / read / matrix-vector pass,
  time to within 1 % of the best energy any solver found and to that energy (issue 13 §3).
- ``files``: energy-file write and read times, the old compressed writer against the current
  one, n = 4 000 and 12 000 dense and a sparsified copy (issue 13 §2).
- ``references`` (issue 12): gurobi vs cpsat time to proof on bqp50/bqp100 and dense geometric
  n = 30…80; rank2 vs tabu vs neal time to the best-known value on bqp100/bqp250 (median of 5 seeds).
- ``certificates`` (issue 12): the SDP lower bound against the best spins per family and size,
  certified optima on gaps3d/cracks3d with thousands of patches, roof-duality fixings.

OR-Library data is read from ``--orlib`` (default ``../shared/data/orlib-bqp``, maximisation
convention; see its README). Every solver is warmed up before timing. The machine load
(``os.getloadavg``) is printed with each section because other jobs may share the cores.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))  # timing, also when imported by path

from qubo_bench.scoring import time_to_solution  # noqa: E402
from solvers.testing import random_problem  # noqa: E402
from solvers.cpsat import CPSATSolver  # noqa: E402
from solvers.exhaustive import ExhaustiveSolver  # noqa: E402
from solvers.formats import problem_to_bqm, read_orlib  # noqa: E402
from solvers.harness import checked_solve  # noqa: E402
from solvers.neal import NealSolver  # noqa: E402
from solvers.spectral import SpectralSolver  # noqa: E402
from timing import median_time  # noqa: E402

RESULTS: dict = {}


def load() -> str:
    one, five, _ = os.getloadavg()
    return f"load average {one:.2f} (1 min), {five:.2f} (5 min) on {os.cpu_count()} cores"


def header(title: str) -> None:
    print(f"\n== {title} ({load()})", flush=True)


def median_seconds(fn, repeats: int) -> float:
    return median_time(fn, repeats)[0]


def best_known(orlib: Path) -> dict:
    with open(orlib / "bqp_best_known_orlib_max.csv") as stream:
        return {row["instance"]: float(row["best_known_max"]) for row in csv.DictReader(stream)}


# --------------------------------------------------------------------------- exhaustive


def bench_exhaustive(args) -> None:
    import dimod

    header("exhaustive vs dimod.ExactSolver (dense Gaussian couplings with fields; no symmetry shortcut)")
    solver = ExhaustiveSolver()
    solver.warm_up()
    rows = []
    for n in (16, 20, 22):
        problem = random_problem(n, seed=n)
        bqm = problem_to_bqm(problem)
        start = time.perf_counter()
        sampleset = dimod.ExactSolver().sample(bqm)
        exact_time = time.perf_counter() - start
        exact_energy = float(sampleset.record.energy.min())
        del sampleset
        ours = median_seconds(lambda: solver.solve(problem, seed=0), repeats=5)
        energy = solver.solve(problem, seed=0).energy
        assert abs(energy - exact_energy) <= 1e-9 * max(1.0, abs(exact_energy)), (energy, exact_energy)
        rows.append({"n": n, "exact_solver_s": exact_time, "exhaustive_s": ours, "speedup": exact_time / ours})
        print(f"n = {n:2d}: dimod.ExactSolver {exact_time:8.3f} s (one run), exhaustive {ours:8.4f} s "
              f"(median of 5)  speedup {exact_time / ours:7.1f}x  same minimum {energy:.6f}", flush=True)
    RESULTS["exhaustive_vs_exact"] = rows

    header(f"exhaustive: largest n within {args.exhaustive_budget:.0f} s (h = 0: one spin fixed by symmetry)")
    largest, rows = None, []
    for n in range(args.exhaustive_start, 41):
        problem = random_problem(n, seed=1000 + n, linear=False)
        result = ExhaustiveSolver(max_n=40).solve(problem, time_limit=args.exhaustive_budget, seed=0)
        done = result.status == "ok"
        steps = 2 ** (n - 1)
        rate = steps * result.info["blocks_done"] / result.info["blocks"] / result.wall_time
        rows.append({"n": n, "wall_time": result.wall_time, "status": result.status, "assignments_per_s": rate})
        print(f"n = {n}: {result.wall_time:7.2f} s  {result.status:7s}  {rate / 1e6:7.0f} M assignments/s "
              f"degeneracy {result.info['degeneracy']}", flush=True)
        if not done:
            break
        largest = n
        if result.wall_time * 2.2 > args.exhaustive_budget * 1.5:  # the next n would certainly not fit
            break
    print(f"largest n solved within {args.exhaustive_budget:.0f} s: {largest}")
    RESULTS["exhaustive_largest_n"] = {"largest_n": largest, "runs": rows}


# --------------------------------------------------------------------------- cpsat


def bench_cpsat(args) -> None:
    known = best_known(args.orlib)
    for workers in args.cpsat_workers:
        header(f"cpsat: time to prove optimality, num_workers = {workers}")
        solver = CPSATSolver(num_workers=workers)
        solver.warm_up()
        rows = []
        for family in args.cpsat_families:
            for index in range(1, 11):
                problem = read_orlib(args.orlib / f"{family}.txt", index=index)
                result = checked_solve(solver, problem, time_limit=args.cpsat_limit, seed=0)
                target = -known[problem.name]
                ok = result.proven_optimal and result.energy == target
                rows.append({"instance": problem.name, "wall_time": result.wall_time, "proven": result.proven_optimal,
                             "energy": result.energy, "best_known_min": target, "valid": ok})
                print(f"{problem.name:10s} {result.wall_time:8.2f} s  proven {result.proven_optimal!s:5s}  "
                      f"energy {result.energy:9.1f}  best known {target:9.1f}  {'PASS' if ok else 'FAIL'}", flush=True)
            times = [r["wall_time"] for r in rows if r["instance"].startswith(family + ".")]
            valid = sum(r["valid"] for r in rows if r["instance"].startswith(family + "."))
            print(f"{family}: {valid}/10 proven at the best-known optimum; "
                  f"median {statistics.median(times):.2f} s, max {max(times):.2f} s")
        dense = []
        for n in (30, 40, 50):
            problem = random_problem(n, seed=2000 + n, linear=False)
            result = checked_solve(solver, problem, time_limit=args.cpsat_limit, seed=0)
            dense.append({"n": n, "wall_time": result.wall_time, "proven": result.proven_optimal,
                          "gap": result.gap, "rounding_error_bound": result.info.get("rounding_error_bound")})
            print(f"dense Gaussian n = {n}: {result.wall_time:8.2f} s  status {result.status}  proven "
                  f"{result.proven_optimal}  gap {result.gap}  (rounding bound δ = "
                  f"{result.info.get('rounding_error_bound'):.2e})", flush=True)
        RESULTS[f"cpsat_workers_{workers}"] = {"bqp50": rows, "dense": dense}


# --------------------------------------------------------------------------- neal


def bench_neal(args) -> None:
    known = best_known(args.orlib)
    solver = NealSolver(num_reads=args.neal_reads, num_sweeps=args.neal_sweeps)
    solver.warm_up()
    checked_solve(solver, read_orlib(args.orlib / "bqp50.txt", index=1), seed=0)  # warm neal itself
    for family in ("bqp50", "bqp100"):
        header(f"neal on {family}: num_reads = {args.neal_reads}, num_sweeps = {args.neal_sweeps}")
        rows = []
        for index in range(1, 11):
            problem = read_orlib(args.orlib / f"{family}.txt", index=index)
            result = checked_solve(solver, problem, seed=index)
            energies = np.array(result.info["read_energies"])
            target = -known[problem.name]
            p = float(np.mean(energies <= target + 1e-9))
            per_read = result.wall_time / len(energies)
            tts = time_to_solution(per_read, p)
            rows.append({"instance": problem.name, "p_success": p, "time_per_read": per_read, "tts99": tts,
                         "reached": bool(energies.min() <= target + 1e-9)})
            print(f"{problem.name:11s} p = {p:6.3f}  {per_read * 1e3:7.3f} ms/read  TTS99 = {tts * 1e3:9.3f} ms  "
                  f"{'reached' if rows[-1]['reached'] else 'NOT reached'}", flush=True)
        print(f"{family}: reached on {sum(r['reached'] for r in rows)}/10; median p = "
              f"{statistics.median(r['p_success'] for r in rows):.3f}, median TTS99 = "
              f"{statistics.median(r['tts99'] for r in rows) * 1e3:.3f} ms")
        RESULTS[f"neal_{family}"] = rows


# --------------------------------------------------------------------------- harness overhead


class _CachedSolver:
    """Returns a precomputed result at once: isolates what the harness itself costs."""

    name = "cached"

    def __init__(self, result):
        self.result = result

    def solve(self, problem, *, time_limit=None, seed=None):
        return self.result


def bench_overhead(args) -> None:
    header("harness overhead, n = 1000 dense")
    problem = random_problem(1000, seed=3)
    rows = []
    for solver in (SpectralSolver(), NealSolver(num_reads=4, num_sweeps=100)):
        solver.warm_up()
        cached = _CachedSolver(solver.solve(problem, seed=0))
        # The harness's own work (checks, energy recomputation, result copy), measured alone.
        # Noise from other jobs only adds time, so the minimum over many runs is the estimate.
        costs = []
        for _ in range(201):
            start = time.perf_counter()
            checked_solve(cached, problem, seed=0)
            costs.append(time.perf_counter() - start)
        cost, cost_median = min(costs), statistics.median(costs)
        bare, wrapped = [], []
        for _ in range(args.overhead_repeats):  # interleaved, so load changes hit both alike
            bare.append(median_seconds(lambda: solver.solve(problem, seed=0), 1))
            wrapped.append(median_seconds(lambda: checked_solve(solver, problem, seed=0), 1))
        b, w = statistics.median(bare), statistics.median(wrapped)
        rows.append({"solver": solver.label, "bare_s": b, "harness_s": w, "harness_cost_s": cost,
                     "harness_cost_median_s": cost_median, "overhead": cost / b, "overhead_end_to_end": w / b - 1.0})
        print(f"{solver.label:34s} bare {b:8.4f} s  via harness {w:8.4f} s (end to end {100 * (w / b - 1):+6.2f} %, "
              f"noisy)  harness's own work {cost * 1e3:.2f} ms (min of 201; median {cost_median * 1e3:.2f} ms) = "
              f"{100 * cost / b:.2f} % ({100 * cost_median / b:.2f} % by the median) of the bare call", flush=True)
    RESULTS["harness_overhead"] = rows


# --------------------------------------------------------------------------- dimod wrappers vs raw samplers


def _wrapper_cases(n: int):
    """(label, solver, raw sampler, raw keywords) with the same parameters on both sides."""
    from dwave.samplers import SimulatedAnnealingSampler, SteepestDescentSolver as RawSteepest, TabuSampler

    from solvers.steepest_descent import SteepestDescentSolver
    from solvers.tabu import TabuSolver

    reads = 100 if n <= 250 else 10
    neal_solver = NealSolver(num_reads=reads, num_sweeps=1000)
    tabu_solver = TabuSolver(num_reads=2, num_restarts=10**6, timeout=500)
    steepest = SteepestDescentSolver(num_reads=100)
    tabu_kwargs = {"num_reads": 2, "num_restarts": 10**6, "timeout": 500}
    return [
        ("neal", neal_solver, SimulatedAnnealingSampler(), {"num_reads": reads, "num_sweeps": 1000}),
        ("tabu", tabu_solver, TabuSampler(), tabu_kwargs),
        ("tabu, raw on the binary BQM", tabu_solver, TabuSampler(), {**tabu_kwargs, "binary": True}),
        ("steepest-descent", steepest, RawSteepest(), {"num_reads": 100, "large_sparse_opt": False}),
    ]


def bench_wrappers(args) -> None:
    from solvers.neal import default_beta_range

    problems = [("dense Gaussian n = 1000", random_problem(1000, seed=5, linear=False))]
    bqp250 = args.orlib / "bqp250.txt"
    if bqp250.exists():
        problems.insert(0, ("bqp250.1", read_orlib(bqp250, index=1)))
    rows = []
    for title, problem in problems:
        header(f"dimod-backed solvers through the harness vs their raw samplers, {title}")
        import dimod

        bqm = problem_to_bqm(problem)
        binary_bqm = bqm.change_vartype(dimod.BINARY, inplace=False)
        beta_range = default_beta_range(problem)  # given to raw neal too: its own default loops in Python
        for label, solver, sampler, kwargs in _wrapper_cases(problem.n):
            if label == "neal":
                kwargs = {**kwargs, "beta_range": beta_range}
            model = bqm
            if kwargs.get("binary"):  # TabuSampler converts a spin model in Python; ours passes it binary
                kwargs = {k: v for k, v in kwargs.items() if k != "binary"}
                model = binary_bqm
            solver.warm_up()
            checked_solve(solver, problem, seed=0, time_limit=args.wrapper_limit)
            raw, wrapped = [], []
            for repeat in range(args.wrapper_repeats):  # interleaved, so load changes hit both alike
                raw.append(median_seconds(lambda: sampler.sample(model, seed=repeat, **kwargs), 1))
                wrapped.append(median_seconds(lambda: checked_solve(solver, problem, seed=repeat, time_limit=args.wrapper_limit), 1))
            r, w = statistics.median(raw), statistics.median(wrapped)
            rows.append({"problem": title, "solver": label, "raw_s": r, "harness_s": w, "overhead": w / r - 1.0,
                         "raw_all": raw, "harness_all": wrapped, "load": load()})
            print(f"{label:28s} raw {r:8.3f} s  via harness (time limit {args.wrapper_limit:g} s) {w:8.3f} s  "
                  f"overhead {100 * (w / r - 1):+6.2f} %  (median of {args.wrapper_repeats}; raw "
                  f"{min(raw):.3f}-{max(raw):.3f}, harness {min(wrapped):.3f}-{max(wrapped):.3f})", flush=True)
    RESULTS["wrappers"] = rows


# --------------------------------------------------------------------------- every solver at scale


def dense_gaussian(n: int, seed: int):
    """A dense symmetric N(0, 1) Ising problem with h = 0, built row block by row block (one n² array)."""
    from solvers.memory import require_memory
    from solvers.problem import IsingProblem

    require_memory(2 * 8.0 * n * n, f"a dense Gaussian problem of {n} spins and its validated copy")
    rng = np.random.default_rng(seed)
    Q = rng.standard_normal((n, n))
    block = 1024
    for a in range(0, n, block):  # Q ← (Q + Qᵀ)/√2, symmetric with unit variance off the diagonal
        for b in range(a, n, block):
            mean = (Q[a : a + block, b : b + block] + Q[b : b + block, a : a + block].T) * 0.5**0.5
            Q[a : a + block, b : b + block] = mean
            Q[b : b + block, a : a + block] = mean.T
    return IsingProblem(Q, name=f"gaussian-n{n}-seed{seed}")


def _scale_solvers():
    from solvers.steepest_descent import SteepestDescentSolver
    from solvers.tabu import TabuSolver

    from solvers.rank2 import Rank2Solver

    return [ExhaustiveSolver(), SpectralSolver(), SpectralSolver(polish=True), NealSolver(num_reads=100),
            TabuSolver(), SteepestDescentSolver(), CPSATSolver(), Rank2Solver()]


def _scale_problems(args):
    """(label, problem factory) per size: energy files given by --scale-files (e.g. assembled
    soup3d tori), else dense Gaussian problems of --scale-sizes."""
    if args.scale_files:
        from qubo_bench.problems import load_problem

        return [(str(path), lambda path=path: load_problem(path)) for path in args.scale_files]
    return [(f"dense Gaussian n = {n}", lambda n=n: dense_gaussian(n, seed=n)) for n in args.scale_sizes]


def _per_unit(solver, result) -> str:
    """Time per sweep (neal), per read (tabu, steepest descent), per matrix-vector pass (spectral)."""
    info = result.info
    if result.status == "skipped":
        return info["reason"]
    if "error" in info:
        return info["error"]
    build = info.get("timing", {}).get("bqm_seconds", 0.0)
    if isinstance(solver, NealSolver) and info.get("reads_done"):
        sweeps = info["reads_done"] * info["num_sweeps"]
        return (f"{info['reads_done']} reads of {info['num_sweeps']} sweeps, "
                f"{1e3 * (result.wall_time - build) / sweeps:.3f} ms/sweep (setup included), BQM {build:.2f} s")
    if info.get("reads_done"):
        return f"{info['reads_done']} reads, {(result.wall_time - build) / info['reads_done']:.3f} s/read, BQM {build:.2f} s"
    if "eigensolver" in info:
        return (f"eigensolver {info['eigensolver']}, {info.get('matvecs', 0)} matvecs (slowest "
                f"{1e3 * info.get('slowest_matvec_seconds', 0.0):.1f} ms), {info['roundings']} roundings, "
                f"polish flips {info.get('polish_flips', 0)}")
    if "restarts_done" in info:
        return f"{info['restarts_done']} restarts"
    if "cp_sat_status" in info:
        return f"CP-SAT {info['cp_sat_status']}, {len(result.trace)} incumbents"
    return ""


def _trace_time_to_target(result, target: float, tolerance: float, scale: float = 1.0) -> float:
    """First trace time within ``tolerance`` × max(|target|, scale, 1) of ``target`` (the final
    energy at the wall time when the trace misses it); NaN if never. Geometric optima are ≈ 0,
    so the tolerance is relative to the energy scale there."""
    goal = target + tolerance * max(1.0, abs(target), scale)
    hits = [t for t, energy in result.trace if energy <= goal]
    if hits:
        return float(min(hits))
    return float(result.wall_time) if result.energy <= goal else math.nan


def bench_scale(args) -> None:
    import gc

    rows = []
    for title, make in _scale_problems(args):
        header(f"every built-in solver, {title}, time limit {args.scale_limit:g} s")
        try:
            problem = make()
        except ValueError as exc:  # InsufficientMemory
            print(f"{title}: {exc}")
            continue
        n = problem.n
        results = []
        for solver in _scale_solvers():
            solver.warm_up()
            result = checked_solve(solver, problem, time_limit=args.scale_limit, seed=0)
            results.append((solver, result))
            print(f"  {solver.label:22s} {result.status:8s} {result.wall_time:8.2f} s  E = {result.energy:14.6g}  "
                  f"{_per_unit(solver, result)}", flush=True)
            gc.collect()
        energies = [r.energy for _, r in results if r.status in ("ok", "timeout")]
        target = min(energies) if energies else math.nan
        for solver, result in results:
            done = result.status in ("ok", "timeout")
            ttt = _trace_time_to_target(result, target, 0.01, problem.energy_scale) if done else math.nan
            best = _trace_time_to_target(result, target, 1e-9, problem.energy_scale) if done else math.nan
            rows.append({"problem": title, "n": n, "solver": solver.label, "status": result.status,
                         "wall_time": result.wall_time, "energy": result.energy, "time_to_1pct": ttt,
                         "time_to_best": best, "per_unit": _per_unit(solver, result), "reason": result.info.get("reason"),
                         "reads_done": result.info.get("reads_done"),
                         "bqm_seconds": result.info.get("timing", {}).get("bqm_seconds"), "load": load()})
        print(f"  best energy {target:.6g}; time to within 1 % (of max(|E*|, energy scale)): " + ", ".join(
            f"{r['solver']} {r['time_to_1pct']:.2f} s" for r in rows if r["problem"] == title and math.isfinite(r["time_to_1pct"])))
        del problem, results
        gc.collect()
    RESULTS["scale"] = rows


# --------------------------------------------------------------------------- energy files


def bench_files(args) -> None:
    import tempfile

    from solvers.formats import read_energy_npz, write_energy_npz
    from solvers.problem import sparsify

    rows = []
    with tempfile.TemporaryDirectory(dir=args.tmp) as directory:
        for n in args.file_sizes:
            header(f"energy file write / read, dense n = {n}")
            problem = dense_gaussian(n, seed=n)
            path = Path(directory) / f"e{n}.npz"
            old = Path(directory) / f"old{n}.npz"

            def old_write():
                with open(old, "wb") as stream:
                    np.savez_compressed(stream, Q=problem.Q, h=problem.h, offset=np.float64(problem.offset))

            cases = [("old writer (savez_compressed)", old_write, old), ("write_energy_npz", lambda: write_energy_npz(path, problem), path)]
            for label, write, target in cases:
                repeats = args.old_file_repeats if target == old else args.file_repeats
                w = median_seconds(write, repeats)
                r = median_seconds(lambda: read_energy_npz(target), repeats)
                size = target.stat().st_size
                rows.append({"n": n, "writer": label, "write_s": w, "read_s": r, "bytes": size, "load": load()})
                print(f"  {label:30s} write {w:7.2f} s  read {r:7.2f} s  {size / 1e6:8.1f} MB "
                      f"(median of {repeats})", flush=True)
            old.unlink()
            threshold = float(np.quantile(np.abs(problem.Q[:200]), 0.9))
            sparse = sparsify(problem, threshold)
            sparse_path = Path(directory) / f"s{n}.npz"
            w = median_seconds(lambda: write_energy_npz(sparse_path, sparse), args.file_repeats)
            r = median_seconds(lambda: read_energy_npz(sparse_path), args.file_repeats)
            size = sparse_path.stat().st_size
            rows.append({"n": n, "writer": "sparse (top 10 %)", "write_s": w, "read_s": r, "bytes": size,
                         "dropped_mass": sparse.dropped_mass, "load": load()})
            print(f"  {'sparse, |Q_ij| >= 90th pct':30s} write {w:7.2f} s  read {r:7.2f} s  {size / 1e6:8.1f} MB  "
                  f"dropped mass {sparse.dropped_mass:.3g} (energy scale {problem.energy_scale:.3g})", flush=True)
            del problem, sparse
    RESULTS["files"] = rows


SECTIONS = {"exhaustive": bench_exhaustive, "cpsat": bench_cpsat, "neal": bench_neal, "overhead": bench_overhead,
            "wrappers": bench_wrappers, "scale": bench_scale, "files": bench_files}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sections", nargs="*", metavar="SECTION", help=f"any of {', '.join(SECTIONS)} (default: all)")
    parser.add_argument("--orlib", type=Path, default=ROOT.parent / "shared" / "data" / "orlib-bqp")
    parser.add_argument("--exhaustive-budget", type=float, default=60.0)
    parser.add_argument("--exhaustive-start", type=int, default=30)
    parser.add_argument("--cpsat-limit", type=float, default=120.0)
    parser.add_argument("--cpsat-workers", type=int, nargs="+", default=[1])
    parser.add_argument("--cpsat-families", nargs="+", default=["bqp50", "bqp100"])
    parser.add_argument("--neal-reads", type=int, default=1000)
    parser.add_argument("--neal-sweeps", type=int, default=1000)
    parser.add_argument("--overhead-repeats", type=int, default=7)
    parser.add_argument("--wrapper-repeats", type=int, default=5)
    parser.add_argument("--wrapper-limit", type=float, default=60.0)
    parser.add_argument("--scale-sizes", type=int, nargs="+", default=[1000, 3000, 10000, 20000])
    parser.add_argument("--scale-limit", type=float, default=60.0)
    parser.add_argument("--scale-files", type=Path, nargs="*", default=[],
                        help="scale: energy files to use instead of dense Gaussian problems (e.g. assembled soup3d tori)")
    parser.add_argument("--file-sizes", type=int, nargs="+", default=[4000, 12000])
    parser.add_argument("--file-repeats", type=int, default=3)
    parser.add_argument("--old-file-repeats", type=int, default=3, help="repeats of the slow old writer")
    parser.add_argument("--tmp", default=None, help="directory for the energy-file section's temporary files")
    parser.add_argument("--json", type=Path, default=None, help="also write the numbers to this file")
    add_reference_arguments(parser)
    args = parser.parse_args(argv)
    unknown = [name for name in args.sections if name not in SECTIONS]
    if unknown:
        parser.error(f"unknown section {unknown[0]!r}; choose from {', '.join(SECTIONS)}")
    print(f"qubo-bench solver benchmarks; {load()}")
    for name in args.sections or list(SECTIONS):
        SECTIONS[name](args)
    if args.json:
        args.json.write_text(json.dumps(RESULTS, indent=1, default=lambda v: None if isinstance(v, float) and math.isnan(v) else str(v)))
    return 0


# --------------------------------------------------------------------------- references (issue 12)
# Sections ``references`` (gurobi vs cpsat: time to proof; rank2 vs tabu vs neal: time to the
# best-known value, median of 5 seeds) and ``certificates`` (the SDP bound per family and size,
# certified optima at thousands of spins, roof-duality fixings per family).

#: Published best-known values of bqp250.1–10 (maximisation; Beasley 1998, as listed by
#: rliang/qubo-benchmark-instances metadata.json).
BQP250_BEST_KNOWN = (45607, 44810, 49037, 41274, 47961, 41014, 46757, 35726, 48916, 40442)


def add_reference_arguments(parser) -> None:
    parser.add_argument("--references-limit", type=float, default=30.0,
                        help="references: seconds per exact run (gurobi, cpsat)")
    parser.add_argument("--references-budget", type=float, default=5.0,
                        help="references: seconds per heuristic and seed to reach the best-known value")
    parser.add_argument("--references-seeds", type=int, default=5)
    parser.add_argument("--certificates-large", type=int, nargs="*", default=[1000, 2000],
                        help="certificates: patch counts of the large gaps3d/cracks3d instances")


def _orlib_best(args) -> dict:
    known = best_known(args.orlib)
    known.update({f"bqp250.{k}": float(v) for k, v in enumerate(BQP250_BEST_KNOWN, 1)})
    return known


def _geometric(n: int, seed: int = 0):
    """A dense geometric instance with n patches (gaps3d on a sphere; every pair interacts)."""
    from qubo_bench.energy_model import assemble_instance
    from qubo_bench.generators import generate

    faces = 1280 if n <= 100 else 5120
    return assemble_instance(generate("gaps3d", seed=seed, faces=faces, patches=n)).problem


def _time_to_target(solver, problem, target, budget, seed) -> float:
    """Total wall time of repeated runs (seeds seed·1000 + k) until one reaches ``target``; inf if none in budget."""
    spent, k = 0.0, 0
    tol = 1e-9 * max(1.0, abs(target))
    while spent < budget:
        result = checked_solve(solver, problem, seed=seed * 1000 + k, time_limit=max(budget - spent, 1e-3))
        spent += result.wall_time
        k += 1
        for t, energy in result.trace:
            if energy <= target + tol:
                return spent - result.wall_time + t
        if result.energy <= target + tol:
            return spent
    return math.inf


def bench_references(args) -> None:
    from solvers.tabu import TabuSolver
    from solvers.rank2 import Rank2Solver

    known = _orlib_best(args)
    exact = {"cpsat": CPSATSolver()}
    try:
        from solvers.gurobi import GurobiSolver

        exact["gurobi"] = GurobiSolver()
    except ImportError as exc:
        print(f"gurobi unavailable: {exc}")
    for solver in exact.values():
        solver.warm_up()
    header(f"references: time to proof, limit {args.references_limit:g} s, 1 thread")
    proofs = []
    cases = [(f"bqp{f}.{k}", lambda f=f, k=k: read_orlib(args.orlib / f"bqp{f}.txt", index=k), -known[f"bqp{f}.{k}"])
             for f in (50, 100) for k in range(1, 11)]
    cases += [(f"gaps3d n={n}", lambda n=n: _geometric(n), None) for n in (30, 40, 50, 60, 70, 80)]
    for label, make, target in cases:
        problem = make()
        row = {"instance": label, "n": problem.n}
        for name, solver in exact.items():
            result = checked_solve(solver, problem, time_limit=args.references_limit, seed=0)
            ok = target is None or (not result.proven_optimal) or abs(result.energy - target) < 1e-6
            row[name] = result.wall_time if result.proven_optimal else math.inf
            row[f"{name}_valid"] = ok
        proofs.append(row)
        print(f"{label:14s} n={problem.n:3d}  " + "  ".join(
            f"{name} {row[name]:7.2f} s{'' if row[name + '_valid'] else ' WRONG'}" for name in exact), flush=True)
    for family in ("bqp50", "bqp100", "gaps3d"):
        rows = [r for r in proofs if r["instance"].startswith(family)]
        print(f"{family}: " + "; ".join(
            f"{name} proves {sum(math.isfinite(r[name]) for r in rows)}/{len(rows)}, median "
            f"{statistics.median(r[name] for r in rows):.2f} s" for name in exact))
    RESULTS["references_proof"] = proofs

    heuristics = {"rank2": Rank2Solver(restarts=1), "tabu": TabuSolver(), "neal": NealSolver(num_reads=10)}
    for solver in heuristics.values():
        solver.warm_up()
    header(f"references: time to the best-known value, median of {args.references_seeds} seeds, "
           f"budget {args.references_budget:g} s")
    reach = []
    for family in ("bqp100", "bqp250"):
        for k in range(1, 11):
            problem = read_orlib(args.orlib / f"{family}.txt", index=k)
            target = -known[f"{family}.{k}"]
            row = {"instance": problem.name}
            for name, solver in heuristics.items():
                times = [_time_to_target(solver, problem, target, args.references_budget, seed)
                         for seed in range(args.references_seeds)]
                row[name] = statistics.median(times)
                row[f"{name}_reached"] = sum(math.isfinite(t) for t in times)
            reach.append(row)
            print(f"{problem.name:11s} " + "  ".join(
                f"{name} {row[name]:7.3f} s ({row[name + '_reached']}/{args.references_seeds})" for name in heuristics),
                flush=True)
        rows = [r for r in reach if r["instance"].startswith(family + ".")]
        print(f"{family}: median over instances of the median time to best-known: " + ", ".join(
            f"{name} {statistics.median(r[name] for r in rows):.3f} s" for name in heuristics))
    RESULTS["references_reach"] = reach


CERTIFICATE_FAMILIES = {
    "gaps3d": lambda n: dict(faces=1280 if n <= 64 else 5120, patches=n),
    "cracks3d": lambda n: dict(faces=1280 if n <= 64 else 5120, patches=n),
    "attachments3d": lambda n: dict(faces=2000, patches=max(2, n - 8), open_parts=6, closed_parts=2),
    "nonmanifold3d": lambda n: dict(walls=max(1, n // 8), fins=n // 8, resolution=4),
    "gaps2d": lambda n: dict(segments=max(64, 2 * n), pieces=n),
    "torso2d": lambda n: dict(pieces=n, segments=max(96, 2 * n)),
    "random2d": lambda n: dict(shapes=max(1, n // 4), pieces=4, segments=48),
}


def _certify(problem, seed=0) -> dict:
    """Best spins (spectral+polish, rank2), then the bound from those spins; the SDP if they fail."""
    from qubo_bench.scoring.certificates import certified_gap
    from solvers.bounds import lower_bound
    from solvers.rank2 import Rank2Solver
    from solvers.roof_duality import roof_duality

    start = time.perf_counter()
    candidates = [checked_solve(SpectralSolver(num_vectors=3, polish=True), problem, seed=seed)]
    if problem.n <= 3000:
        candidates.append(checked_solve(Rank2Solver(restarts=3), problem, seed=seed, time_limit=60.0))
    best = min(candidates, key=lambda r: r.energy)
    solve_time = time.perf_counter() - start
    bound = lower_bound(problem, spins=best.spins, max_sweeps=0)
    gap = certified_gap(best.energy, bound.lower_bound, problem.energy_scale)
    if not gap.certified_optimal and problem.n <= 1000:
        sdp = lower_bound(problem, spins=best.spins, seed=seed)
        if sdp.lower_bound > bound.lower_bound:
            bound = sdp
            gap = certified_gap(best.energy, bound.lower_bound, problem.energy_scale)
    roof = roof_duality(problem) if problem.n <= 3000 else None
    return {"n": problem.n, "energy": best.energy, "solver": best.solver, "lower_bound": bound.lower_bound,
            "source": bound.source, "certificate": bound.certificate, "relative_gap": gap.relative,
            "certified": gap.certified_optimal, "solve_time": solve_time, "bound_time": bound.wall_time,
            "roof_fixed": None if roof is None else roof.n_fixed,
            "roof_fraction": None if roof is None else roof.fraction_fixed}


def bench_certificates(args) -> None:
    from qubo_bench.energy_model import assemble_instance
    from qubo_bench.generators import generate

    header("certificates: SDP bound against the best spins, per family and size (seeds 0, 1)")
    rows = []
    for family, params in CERTIFICATE_FAMILIES.items():
        for n in (16, 64, 256):
            for seed in (0, 1):
                try:
                    problem = assemble_instance(generate(family, seed=seed, **params(n))).problem
                except Exception as exc:  # a family that cannot make this size
                    print(f"{family} n~{n} seed {seed}: {type(exc).__name__}: {exc}")
                    continue
                row = {"family": family, "seed": seed, **_certify(problem, seed)}
                rows.append(row)
                print(f"{family:14s} n={row['n']:5d} seed {seed}  gap {row['relative_gap']:9.2e}  "
                      f"certified {row['certified']!s:5s} ({row['source']})  roof fixed {row['roof_fixed']}/{row['n']}  "
                      f"bound {row['bound_time']:.2f} s", flush=True)
    header("certificates: large gaps3d / cracks3d instances")
    for family in ("gaps3d", "cracks3d"):
        for patches in args.certificates_large:
            t0 = time.perf_counter()
            problem = assemble_instance(generate(family, seed=0, faces=20480, patches=patches)).problem
            assembly = time.perf_counter() - t0
            row = {"family": family, "seed": 0, "assembly_time": assembly, **_certify(problem)}
            rows.append(row)
            print(f"{family:14s} n={row['n']:5d}  gap {row['relative_gap']:9.2e}  certified {row['certified']!s:5s} "
                  f"({row['source']}, {row['certificate']})  solve {row['solve_time']:.1f} s  bound "
                  f"{row['bound_time']:.1f} s  assembly {assembly:.1f} s  roof fixed {row['roof_fixed']}", flush=True)
    RESULTS["certificates"] = rows


SECTIONS.update(references=bench_references, certificates=bench_certificates)


if __name__ == "__main__":
    sys.exit(main())
