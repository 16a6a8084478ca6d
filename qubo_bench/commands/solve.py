"""``qubo-bench solve``: run one solver on one problem and print the result (text or JSON)."""

from __future__ import annotations

import json

from qubo_bench.commands._options import parse_params, positive_seconds, solver_seed
from qubo_bench.errors import InputError

NAME = "solve"
HELP = "solve an Ising problem (energy file, OR-Library, MQLib, BQM or geometry) with one solver"

#: Spins are printed in text mode up to this many variables.
_MAX_SPINS_SHOWN = 200


def add_arguments(parser) -> None:
    parser.add_argument("problem", metavar="PROBLEM",
                        help="energy .npz, OR-Library bqp file (with --index), MQLib file, dimod BQM file, or geometry")
    parser.add_argument("--solver", required=True, metavar="NAME",
                        help="solver name (see 'qubo-bench solvers') or plugin class module:Class")
    parser.add_argument("--param", action="append", default=[], metavar="K=V",
                        help="solver parameter, repeatable (numbers, true/false, none, a,b for pairs)")
    parser.add_argument("--time-limit", type=float, default=None, metavar="T", help="seconds")
    parser.add_argument("--budget", choices=("work", "time"), default=None,
                        help="time: a heuristic searches until --time-limit (more restarts, more reads), and "
                        "reaching it is status ok; work: the run ends on the solver's work budget, the same "
                        "for a seed under any load (default: time with --time-limit for solvers that have a "
                        "time budget, else work)")
    parser.add_argument("--hard-limit", type=float, default=None, metavar="H",
                        help="wall-clock seconds after which the solver's process is killed "
                        "(default 2T + 30 with --time-limit T, else 600)")
    parser.add_argument("--setup-limit", type=float, default=None, metavar="S",
                        help="seconds the solver's process may take to start (default 300)")
    parser.add_argument("--seed", type=solver_seed, default=None, metavar="S", help="random seed in [0, 2**32)")
    parser.add_argument("--index", type=int, default=None, metavar="K",
                        help="instance number (1-based) in an OR-Library file")
    parser.add_argument("--method", default=None, help="geometry only: assembly method (default boundary)")
    parser.add_argument("--eps", type=float, default=None, help="geometry only: relative ε")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")


def _text(problem, result) -> str:
    lines = [f"problem     {problem.name or '?'} (n = {problem.n})", f"solver      {result.solver}",
             f"status      {result.status}", f"energy      {result.energy!r}"]
    if result.proven_optimal:
        lines.append("optimal     proven")
    if result.lower_bound is not None:
        lines.append(f"lower bound {result.lower_bound!r} (gap to the bound {result.bound_gap:.6g})")
    lines.append(f"wall time   {result.wall_time:.4f} s")
    budget = result.info.get("budget", "work")
    lines.append("budget      " + ("time (searched until the time limit)" if budget == "time"
                                   else "work (ends on the solver's work budget)"))
    if "degeneracy" in result.info and result.info["degeneracy"] is not None:
        lines.append(f"degeneracy  {result.info['degeneracy']}")
    if result.spins.size <= _MAX_SPINS_SHOWN:
        lines.append("spins       " + "".join("+" if s > 0 else "-" for s in result.spins.tolist()))
    return "\n".join(lines)


def main(args) -> int:
    import warnings

    from qubo_bench.sandbox.factory import build_component
    from qubo_bench.sandbox.limits import DEFAULT_SETUP_LIMIT
    from qubo_bench.sandbox.limits import hard_limit as hard_limit_of
    from qubo_bench.sandbox.one_off import solve_in_sandbox
    from qubo_bench.problem_files import load_problem
    from solvers.harness import HarnessWarning, overrun_slack

    params = parse_params(args.param)
    time_limit = positive_seconds("--time-limit", args.time_limit)
    hard_limit = positive_seconds("--hard-limit", args.hard_limit) or hard_limit_of(time_limit)
    setup_limit = positive_seconds("--setup-limit", args.setup_limit) or DEFAULT_SETUP_LIMIT
    if time_limit is not None and hard_limit < time_limit:
        raise InputError(f"--hard-limit {hard_limit:g} is below --time-limit {time_limit:g}")
    solver = build_component("solver", args.solver, params)  # unknown names, bad parameters: fail here, before any work
    budget = args.budget
    if budget is None:
        budget = "time" if time_limit is not None and getattr(solver, "supports_time_budget", False) else "work"
    if budget == "time" and time_limit is None:
        raise InputError("--budget time needs --time-limit")
    if budget == "time" and not getattr(solver, "supports_time_budget", False):
        raise InputError(f"solver {args.solver!r} has no time budget (it ends on its work budget); use --budget work")
    problem = load_problem(args.problem, index=args.index, method=args.method, eps=args.eps)
    # The solver runs in a worker process: a hang is killed at the hard limit, a crash cannot
    # take this process with it. The harness there decides a skip and checks every claim.
    outcome = solve_in_sandbox(problem, args.solver, params, seed=args.seed, time_limit=time_limit, budget=budget,
                               hard_limit=hard_limit, setup_limit=setup_limit)
    result = outcome.get("result")
    if result is None:
        what = "timed out" if outcome["status"] == "timeout" else "failed"
        raise InputError(f"solver {args.solver!r} {what}: {outcome.get('message') or outcome['status']}")
    if result.status == "skipped":
        raise InputError(f"solver {args.solver!r} cannot solve this problem: {result.info.get('reason')}")
    if result.status in ("error", "failed"):
        raise InputError(f"solver {args.solver!r} {result.status}: {result.info.get('error', 'unknown error')}")
    if result.info.get("overrun_seconds") is not None:
        warnings.warn(f"solver {args.solver!r} ran {result.wall_time:.3g} s with --time-limit {time_limit:g} "
                      f"(more than the allowed slack of {overrun_slack(time_limit):.3g} s over it)", HarnessWarning)
    for key in ("trace_dropped", "read_energies_dropped"):
        if key in result.info:
            warnings.warn(f"solver {args.solver!r}: {result.info[key]}", HarnessWarning)
    if args.json:
        payload = {"problem": problem.name, "problem_hash": problem.content_hash(), **result.to_dict()}
        print(json.dumps(payload))
    else:
        print(_text(problem, result))
    return 0
