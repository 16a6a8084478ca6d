"""Benchmark of the campaign runner: overhead per run, speed-up with 2 workers, default campaign.

Usage::

    python benchmarks/bench_runner.py            # overhead and speed-up (about a minute)
    python benchmarks/bench_runner.py --default  # also time `qubo-bench run` on the default campaign

- **Overhead per run**: a trivial solver (returns at once) on tiny random Ising problems, one
  worker; (session wall time − instance preparation − Σ solver wall time) / runs, after the
  worker has started (the start-up and warm-up are reported separately).
- **Speed-up**: the same CPU-bound runs (neal on random dense problems) with 1 and 2 workers,
  and how busy the workers were (Σ solver time / (workers × session)): a runner property that
  holds even when other jobs on the machine eat the speed-up.
- **Default campaign**: wall time of ``qubo-bench run`` with the embedded campaign, fresh store.

The machine may be shared: numbers are wall-clock and include whatever else runs.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from solvers.base import Solver, SolverOutput


class TrivialSolver(Solver):
    """All spins +1, at once: what remains of a run's time is the runner's overhead."""

    name = "trivial"

    def __init__(self):
        pass

    def _solve(self, problem, *, seed, deadline):
        return SolverOutput(np.ones(problem.n, np.int8))


OVERHEAD_CAMPAIGN = """
[campaign]
name = "overhead"
time_limit = 5

[[instances]]
family = "random_ising"
grid = {{ n = [4, 8, 16, 32] }}
seeds = [0, 1, 2, 3, 4]

[[solvers]]
name = "bench_runner:TrivialSolver"
repetitions = {repetitions}
"""

SPEEDUP_CAMPAIGN = """
[campaign]
name = "speedup"
time_limit = 30

[[instances]]
family = "random_ising"
grid = { n = [128, 192] }
seeds = [0, 1, 2, 3]

[[solvers]]
name = "neal"
params = { num_reads = 20, num_sweeps = 2000 }
repetitions = 2
"""


def _run(text: str, workers: int, db: str):
    from qubo_bench.campaign.executors import LocalExecutor
    from qubo_bench.campaign.runner import run_campaign
    from qubo_bench.campaign.toml_schema import parse_campaign
    from qubo_bench.results.store import ResultStore

    campaign = parse_campaign(text, path=campaign_name(text))
    with ResultStore(db) as store:
        outcome = run_campaign(campaign, store, LocalExecutor(workers), progress=False)
        runs = store.runs()
    return outcome, runs


def campaign_name(text: str) -> str:
    return text.split('name = "', 1)[1].split('"', 1)[0] + ".toml"


def measure_overhead(tmp: str, repetitions: int = 10) -> dict:
    """Per-run overhead of the runner with a trivial solver (one worker)."""
    # A first, one-run session measures the worker's start-up and warm-up on its own.
    first, _ = _run(OVERHEAD_CAMPAIGN.format(repetitions=1).replace("seeds = [0, 1, 2, 3, 4]", "seeds = [0]")
                    .replace("n = [4, 8, 16, 32]", "n = [4]"), 1, os.path.join(tmp, "startup.sqlite"))
    outcome, runs = _run(OVERHEAD_CAMPAIGN.format(repetitions=repetitions), 1, os.path.join(tmp, "overhead.sqlite"))
    solver_time = sum(r["wall_time"] for r in runs)
    session = outcome.elapsed - outcome.prepare_time
    return {
        "runs": outcome.ran,
        "startup_s": first.elapsed - first.prepare_time,
        "session_s": session,
        "solver_s": solver_time,
        "overhead_per_run_ms": 1e3 * (session - solver_time - (first.elapsed - first.prepare_time)) / outcome.ran,
        "overhead_per_run_incl_startup_ms": 1e3 * (session - solver_time) / outcome.ran,
    }


def measure_speedup(tmp: str, trials: int = 3) -> dict:
    """Wall time of the same CPU-bound runs with 1 and 2 workers, alternating, ``trials`` times each."""
    one_times, two_times, same = [], [], True
    busy = {1: [], 2: []}
    for trial in range(trials):
        timings = {}
        energies = {}
        for workers in (1, 2):
            outcome, runs = _run(SPEEDUP_CAMPAIGN, workers, os.path.join(tmp, f"speedup{workers}-{trial}.sqlite"))
            timings[workers] = outcome.elapsed - outcome.prepare_time
            energies[workers] = {r["run_key"]: r["energy"] for r in runs}
            # Share of the session each worker spent inside a solver: the runner keeps the
            # workers busy if this is near 1, whatever the machine's load does to the speed-up.
            busy[workers].append(sum(r["wall_time"] for r in runs) / (workers * timings[workers]))
        one_times.append(timings[1])
        two_times.append(timings[2])
        same = same and energies[1] == energies[2]
    one, two = float(np.median(one_times)), float(np.median(two_times))
    return {"runs": outcome.ran, "one_worker_s": one, "two_workers_s": two, "speedup": one / two,
            "trials": list(zip(one_times, two_times)), "identical_energies": same,
            "busy_one": float(np.median(busy[1])), "busy_two": float(np.median(busy[2]))}


def measure_default(tmp: str) -> dict:
    """Wall time of `qubo-bench run` on the default campaign with a fresh store."""
    db = os.path.join(tmp, "default.sqlite")
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "qubo_bench", "run", "--db", db, "--quiet"],
                          capture_output=True, text=True, cwd=tmp)
    elapsed = time.perf_counter() - start
    return {"wall_s": elapsed, "exit": proc.returncode, "summary": proc.stderr.strip().splitlines()[-1:]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--default", action="store_true", help="also time the default campaign")
    args = parser.parse_args(argv)
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        overhead = measure_overhead(tmp)
        print(f"overhead: {overhead['runs']} trivial runs, worker start-up + warm-up {overhead['startup_s']:.2f} s, "
              f"then {overhead['overhead_per_run_ms']:.1f} ms per run "
              f"({overhead['overhead_per_run_incl_startup_ms']:.1f} ms including the start-up)")
        speedup = measure_speedup(tmp)
        trials = ", ".join(f"{a:.2f}/{b:.2f}" for a, b in speedup["trials"])
        print(f"speed-up: {speedup['runs']} neal runs, medians of 3 alternating trials: 1 worker "
              f"{speedup['one_worker_s']:.2f} s, 2 workers {speedup['two_workers_s']:.2f} s -> x{speedup['speedup']:.2f} "
              f"(trials, 1/2 workers: {trials}; identical energies: {speedup['identical_energies']}); "
              f"workers busy in solvers {100 * speedup['busy_one']:.0f}% (1) and {100 * speedup['busy_two']:.0f}% (2) "
              f"of the session")
        if args.default:
            result = measure_default(tmp)
            print(f"default campaign: {result['wall_s']:.1f} s wall (exit {result['exit']}); {' '.join(result['summary'])}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
