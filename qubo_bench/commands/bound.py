"""``qubo-bench bound``: a certified lower bound on the minimum energy of a problem (SDP + eigenvalue).

With ``--solver``, the solver runs first; its spins are tried as the source of the multipliers
and its energy is compared with the bound (certified gap, "certified optimal").
"""

from __future__ import annotations

import json

from qubo_bench.commands._options import seconds, solver_seed
from qubo_bench.errors import InputError

NAME = "bound"
HELP = "certified lower bound on the minimum energy (SDP relaxation, Cholesky certificate); any PROBLEM solve takes"


def add_arguments(parser) -> None:
    parser.add_argument("problem", metavar="PROBLEM",
                        help="energy .npz, OR-Library bqp file (with --index), MQLib file, dimod BQM file, or geometry")
    parser.add_argument("--index", type=int, default=None, metavar="K",
                        help="instance number (1-based) in an OR-Library file")
    parser.add_argument("--method", default=None, help="geometry only: assembly method (default boundary)")
    parser.add_argument("--eps", type=float, default=None, help="geometry only: relative ε")
    parser.add_argument("--solver", default=None, metavar="NAME",
                        help="run this solver first and use its spins as a candidate certificate")
    parser.add_argument("--param", action="append", default=[], metavar="K=V", help="parameter of --solver, repeatable")
    parser.add_argument("--time-limit", type=seconds, default=None, metavar="T",
                        help="seconds for --solver, and for the bound itself (past it: the best certificate so far)")
    parser.add_argument("--rank", type=int, default=None, help="Burer–Monteiro rank (default ⌈√(2m)⌉)")
    parser.add_argument("--max-sweeps", type=int, default=2000, help="mixing-method sweeps at most (0: spins only)")
    parser.add_argument("--dense-limit", type=int, default=None, metavar="M",
                        help="largest size certified by dense Cholesky (default 5000); Lanczos above")
    parser.add_argument("--seed", type=solver_seed, default=0, metavar="S", help="random seed (factor start, Lanczos, solver)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def main(args) -> int:
    from qubo_bench.scoring.certificates import certified_gap
    from qubo_bench.commands._options import parse_params
    from qubo_bench.problem_files import load_problem
    from solvers.bounds import DENSE_LIMIT, BoundFailed, lower_bound

    if args.max_sweeps < 0:
        raise InputError(f"--max-sweeps must be ≥ 0, got {args.max_sweeps}")
    if args.max_sweeps == 0 and args.solver is None:
        raise InputError("--max-sweeps 0 needs --solver (the multipliers then come from its spins)")
    if args.param and args.solver is None:
        raise InputError("--param applies to --solver")
    problem = load_problem(args.problem, index=args.index, method=args.method, eps=args.eps)
    spins = None
    payload = {"problem": problem.name, "problem_hash": problem.content_hash()}
    if args.solver is not None:
        from solvers.harness import checked_solve as run_solver
        from solvers.registry import make_solver

        solver = make_solver(args.solver, **parse_params(args.param))
        # The harness decides a skip (SolverSkipped, one line) and checks every claim.
        result = run_solver(solver, problem, time_limit=args.time_limit, seed=args.seed, catch_errors=False)
        if result.status == "failed":
            raise InputError(f"solver {args.solver!r} failed: {result.info['error']}")
        spins = result.spins
        payload.update(solver=result.solver, energy=result.energy, solver_wall_time=result.wall_time)
    from qubo_bench.progress import status_line

    try:
        with status_line(not args.json) as progress:
            bound = lower_bound(problem, spins=spins, rank=args.rank, max_sweeps=args.max_sweeps,
                                dense_limit=DENSE_LIMIT if args.dense_limit is None else args.dense_limit,
                                seed=args.seed, time_limit=args.time_limit, progress=progress)
    except BoundFailed as exc:
        raise InputError(f"{args.problem}: {exc}") from None
    payload.update(bound.to_dict())
    if spins is not None:
        gap = certified_gap(payload["energy"], bound.lower_bound, problem.energy_scale)
        payload.update(gap=gap.absolute, relative_gap=gap.relative, certified_optimal=gap.certified_optimal)
    if args.json:
        print(json.dumps(payload))
        return 0
    lines = [f"problem       {problem.name or '?'} (n = {problem.n})",
             f"lower bound   {bound.lower_bound!r}",
             f"certificate   {bound.certificate} ({'rigorous' if bound.rigorous else 'not rigorous'}), "
             f"multipliers from {bound.source}"]
    if spins is not None:
        lines.append(f"{payload['solver']:<13} {payload['energy']!r} (gap {payload['gap']:.6g}, "
                     f"relative {payload['relative_gap']:.3g})")
        if payload["certified_optimal"]:
            lines.append("optimal       certified")
    if bound.info.get("stopped_by") == "time_limit":
        lines.append(f"time limit    reached: SDP stopped after {bound.info['sweeps']} of at most {args.max_sweeps} "
                     f"sweeps (a time budget: the bound depends on the machine's speed)")
    lines.append(f"wall time     {bound.wall_time:.3f} s")
    print("\n".join(lines))
    return 0
