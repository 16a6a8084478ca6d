"""``qubo-bench reproduce -o DIR [--quick]``: the seed paper's experiments, by brute force."""

from __future__ import annotations


NAME = "reproduce"
HELP = "re-run the seed paper's experiments (2D/3D good and failure cases) by exhaustive search"


def add_arguments(parser) -> None:
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--quick", action="store_true",
                        help="reduced setting: one case of each kind, coarser, 2 seeds in the sweep")
    parser.add_argument("--seeds", type=int, default=None, metavar="K",
                        help="seeds 0..K-1 per sweep point (default 12, or 2 with --quick)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines")


def main(args) -> int:
    from qubo_bench.errors import InputError
    from qubo_bench.reproduce import run_reproduce

    from qubo_bench.paths import check_output

    if args.seeds is not None and args.seeds < 1:
        raise InputError(f"--seeds must be at least 1, got {args.seeds}")
    check_output(args.output, [], what="-o", directory=True)
    from qubo_bench.paths import make_output_directory
    from qubo_bench.progress import status_line

    make_output_directory(args.output, what="-o")
    seeds = None if args.seeds is None else range(args.seeds)
    with status_line(not args.quiet) as progress:
        out = run_reproduce(args.output, quick=args.quick, seeds=seeds, progress=progress)
    held = sum(r.verdict == "holds" for r in out["results"])
    print(f"the paper's claim holds on {held} of {len(out['results'])} cases; "
          f"wrote {len(out['paths'])} files; start at {out['readme']}")
    return 0
