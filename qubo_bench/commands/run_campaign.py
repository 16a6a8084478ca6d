"""``qubo-bench run [CAMPAIGN.toml]``: run a benchmark campaign and print its summary table."""

from __future__ import annotations

import sys

NAME = "run"
HELP = "run a benchmark campaign (the embedded default without a file) and print the summary"


def add_arguments(parser) -> None:
    parser.add_argument("campaign", nargs="?", default=None,
                        help="campaign TOML file (default: the embedded default campaign)")
    parser.add_argument("--campaign", dest="shipped", metavar="NAME", default=None,
                        help="a campaign shipped with qubo-bench (qubo_bench/campaign/NAME.toml), by name: "
                             "default, scale, scale-small, ...")
    parser.add_argument("--db", default="results.sqlite",
                        help="SQLite results store; runs already in it are skipped (default: results.sqlite)")
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: the number of CPUs available)")
    parser.add_argument("--executor", choices=("local", "dask"), default="local",
                        help="local process pool (default) or a Dask distributed cluster")
    parser.add_argument("--scheduler", default=None, help="Dask scheduler address, with --executor dask")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no summary table")
    parser.add_argument("--bounds", type=int, nargs="?", const=5000, default=None, metavar="MAX_N",
                        help="also store a certified lower bound per instance with n ≤ MAX_N (default 5000) "
                             "and score certified gaps")
    parser.add_argument("--setup-limit", type=float, default=None, metavar="S",
                        help="seconds a worker may take to start and warm a solver up; past it the run is a "
                        "timeout (default: the campaign's setup_limit, else 300)")
    parser.add_argument("--dry-run", action="store_true",
                        help="validate the campaign, build (without assembling) every instance and check --db, "
                        "without running anything")


def _campaign_inputs(campaign) -> list:
    """Every file the campaign reads: the campaign file and its meshes, problems and base meshes."""
    paths = [campaign.path] if campaign.path and campaign.path != "default.toml" else []
    for spec in campaign.instances:
        options = spec.options
        paths.append(options.get("path") or options.get("params", {}).get("mesh"))
    return [p for p in paths if isinstance(p, str)]


def main(args) -> int:
    import math

    from qubo_bench import scoring
    from qubo_bench.campaign.executors import DaskExecutor, LocalExecutor, available_cpus
    from qubo_bench.campaign.prepared import check_instance
    from qubo_bench.campaign.runner import run_campaign
    from qubo_bench.sandbox.limits import DEFAULT_SETUP_LIMIT
    from qubo_bench.campaign.toml_schema import load_campaign
    from qubo_bench.campaign.shipped import shipped_campaign_path
    from qubo_bench.results.scored import read_scored
    from qubo_bench.results.store import ResultStore
    from qubo_bench.results.sql_schema import inspect_store
    from qubo_bench.errors import InputError
    from qubo_bench.paths import check_output

    if not args.db.strip():
        raise InputError("--db needs a file name, got an empty one (SQLite would keep the runs in memory and lose them)")
    if args.shipped is not None:
        if args.campaign is not None:
            raise InputError("give a campaign file or --campaign NAME, not both")
        args.campaign = shipped_campaign_path(args.shipped)
    if args.bounds is not None and args.bounds < 1:
        raise InputError(f"--bounds takes the largest n to bound (≥ 1), got {args.bounds}")
    campaign = load_campaign(args.campaign)
    if args.setup_limit is not None and not (math.isfinite(args.setup_limit) and args.setup_limit > 0):
        raise InputError(f"--setup-limit must be a positive number of seconds, got {args.setup_limit!r}")
    setup_limit = args.setup_limit or campaign.setup_limit or DEFAULT_SETUP_LIMIT
    if args.executor == "dask":
        if args.workers is not None:
            raise InputError("--workers applies to the local executor; the Dask cluster sets its own workers")
        executor = DaskExecutor(args.scheduler, setup_limit=setup_limit)
    else:
        if args.scheduler is not None:
            raise InputError("--scheduler needs --executor dask")
        executor = LocalExecutor(args.workers if args.workers is not None else available_cpus(),
                                 setup_limit=setup_limit)
    check_output(args.db, _campaign_inputs(campaign), what="--db")
    state = inspect_store(args.db)  # refuses foreign files and other schemas, changing nothing
    if args.dry_run:
        for spec in campaign.instances:
            check_instance(spec)
        runs = sum(len(s.seeds) for s in campaign.solvers) * len(campaign.instances)
        where = {"missing": "would be created", "empty": "is empty and would be initialised",
                 "store": "is a results store"}[state]
        print(f"{campaign.path}: campaign {campaign.name!r} is valid: {len(campaign.instances)} instances, "
              f"{len(campaign.solvers)} solver configurations, {runs} runs at most (before skip rules); every "
              f"instance builds; {args.db} {where}")
        return 0
    if args.executor == "dask":
        executor.connect()  # an unreachable scheduler fails now, before the store exists
    store = ResultStore(args.db)
    try:
        outcome = run_campaign(campaign, store, executor, progress=not args.quiet, bounds_max_n=args.bounds)
        # This campaign's runs, under this campaign's labels.
        read = read_scored(store, references=campaign.references, labels=outcome.run_keys)
    except BaseException:
        store.discard_if_unused()  # a failure before the first run leaves no empty store, -wal or -shm
        raise
    store.close()
    _warn_run_problems(read.scored)
    statuses = ", ".join(f"{k} {v}" for k, v in sorted(outcome.statuses.items())) or "none"
    others = f", {outcome.by_others} being run by another runner on {args.db}" if outcome.by_others else ""
    line = (f"campaign {campaign.name!r}: {outcome.total} runs ({outcome.already_done} already in {args.db}"
            f"{others}, {outcome.ran} run now by this process: {statuses}) in {outcome.elapsed:.1f} s"
            + (f"; {outcome.not_applicable_text}, not stored" if outcome.not_applicable else ""))
    if args.quiet:
        print(line, file=sys.stderr)
        return 0
    scored, optima, instances = read.scored, read.optima, read.instances
    print(scoring.format_table(scoring.summary_table(scored, instances, optima), scoring.SUMMARY_COLUMNS))
    proven = sum(ref.proven for ref in optima.values())
    verdicts = [r["argmin_differs_from_truth"] for r in scoring.instance_table(scored, instances, optima)
                if r["argmin_differs_from_truth"] is not None]
    print(f"reference optimum proven on {proven} of {len(optima)} instances; argmin E differs from the "
          f"truth by more than a global flip on {sum(verdicts)} of {len(verdicts)} instances with ground truth")
    bounded = [k for k, v in instances.items() if v.get("lower_bound") is not None]
    if bounded:
        from qubo_bench.scoring.certificates import certified_gap

        certified = sum(certified_gap(optima[k].energy, instances[k]["lower_bound"],
                                      instances[k].get("energy_scale")).certified_optimal for k in bounded if k in optima)
        print(f"certified optimal by the lower bound on {certified} of {len(bounded)} instances with a bound")
    print(line)
    return 0


def _warn_run_problems(runs) -> None:
    """One warning line per distinct failure message and per solver with overruns (this campaign's runs)."""
    import warnings

    from qubo_bench import scoring
    from solvers.harness import HarnessWarning

    for row in scoring.failure_message_table(runs):
        warnings.warn(f"{row['solver']}: {row['count']} {row['status']} run{'s' if row['count'] > 1 else ''}: "
                      f"{row['message']}", HarnessWarning)
    for row in scoring.run_problem_table(runs):
        if row["overruns"]:
            warnings.warn(f"{row['solver']}: {row['overruns']} of {row['runs']} runs over their time limit by more "
                          "than 10 % + 1 s", HarnessWarning)
