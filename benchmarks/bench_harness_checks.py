"""What the harness's checks cost outside a solver's timed run: `checked_result` on a sampler's output.

A sampler returns its best spins, a trace and the spins of each of its reads; the harness recomputes
the energy of the spins and of every read (one pass over a dense Q for all m reads: memory-bound,
so the cost hardly depends on m) and validates the trace.
Prints, per n and number of reads m, the median seconds of `checked_result` and of one
`problem.energies` call on all m reads (what a solver pays itself), and the log-log slope in n.

    python benchmarks/bench_harness_checks.py [--sizes 500 1000 2000 4000] [--reads 100] [--distinct 10]
"""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from timing import median_time  # noqa: E402

from solvers.harness import checked_result  # noqa: E402
from solvers.random_problems import random_ising_problem  # noqa: E402
from solvers.result import Result  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[500, 1000, 2000, 4000])
    parser.add_argument("--reads", type=int, default=100)
    parser.add_argument("--distinct", type=int, default=10, help="distinct states among the reads")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    rows = []
    for n in args.sizes:
        print(f"n = {n}: {8 * n * n / 1e6:.0f} MB for Q", file=sys.stderr)
        problem = random_ising_problem(n, seed=0)
        rng = np.random.default_rng(0)
        states = (2 * rng.integers(0, 2, size=(args.distinct, n)) - 1).astype(np.int8)
        reads = states[rng.integers(0, args.distinct, size=args.reads)]
        energies = problem.energies(reads)
        best = int(np.argmin(energies))
        claimed = Result(reads[best], energies[best], 1.0, trace=[(0.5, float(energies[best]))],
                         info={"read_energies": energies.tolist()}, read_spins=reads)
        check, verdict = median_time(lambda: checked_result(problem, claimed, wall_time=1.0, name="bench"),
                                     args.repeats)
        assert verdict.status == "ok" and verdict.info["reads_verified"]
        own, _ = median_time(lambda: problem.energies(reads), args.repeats)
        rows.append((n, check, own))
        print(f"n {n:6d}  reads {args.reads}  distinct {args.distinct}  checked_result {check:.4f} s  "
              f"energies of all reads {own:.4f} s", flush=True)
    if len(rows) > 1:
        slope = (math.log(rows[-1][1]) - math.log(rows[0][1])) / (math.log(rows[-1][0]) - math.log(rows[0][0]))
        print(f"log-log slope of checked_result in n: {slope:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
