"""``qubo-bench report --db F -o DIR``: tables, figures and galleries of a results store (reads, runs nothing)."""

from __future__ import annotations

from qubo_bench.commands._options import solver_seed

NAME = "report"
HELP = "write the tables (Markdown, CSV, LaTeX), figures (PNG, PDF) and galleries of a results store"


def add_arguments(parser) -> None:
    parser.add_argument("--db", required=True, help="results database written by `qubo-bench run`")
    parser.add_argument("-o", "--output", required=True, metavar="DIR", help="report directory")
    parser.add_argument("--reference", action="append", metavar="SOLVER",
                        help="solver whose runs count for the reference optimum (repeatable; default all)")
    parser.add_argument("--bootstrap", type=int, default=200, metavar="B",
                        help="bootstrap resamples for the TTS99 intervals (default 200)")
    parser.add_argument("--seed", type=solver_seed, default=0, help="seed of the bootstrap (default 0)")
    parser.add_argument("--no-gallery", action="store_true", help="skip the picture galleries")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    parser.add_argument("--gallery-size", type=int, default=3, metavar="K",
                        help="instances per gallery (default 3)")


def main(args) -> int:
    from qubo_bench.results.store import ResultStore
    from qubo_bench.errors import InputError
    from qubo_bench.paths import check_output

    for flag, value, least in (("--bootstrap", args.bootstrap, 1), ("--gallery-size", args.gallery_size, 1)):
        if value < least:
            raise InputError(f"{flag} must be at least {least}, got {value}")
    check_output(args.output, [args.db], what="-o", directory=True)
    # Read-only, and refused unchanged unless it is a results store of this schema.
    with ResultStore(args.db, readonly=True) as store:
        names = {name for r in store.runs() for name in (r["solver"], r["solver_name"])}
    for ref in args.reference or ():
        if ref not in names:
            shown = ", ".join(sorted(n for n in names if n)) or "none"
            raise InputError(f"--reference {ref!r} is not a solver of {args.db} (solvers: {shown})")

    from qubo_bench.report.build import build_report

    from qubo_bench.paths import make_output_directory
    from qubo_bench.progress import status_line

    make_output_directory(args.output, what="-o")  # before any work: /proc/rep fails here, alone
    with status_line(not args.quiet) as progress:
        written = build_report(args.db, args.output, references=args.reference, n_boot=args.bootstrap,
                               seed=args.seed, gallery=not args.no_gallery, gallery_size=args.gallery_size,
                               progress=progress)
    n_files = len(written["tables"]) + len(written["figures"]) + len(written["galleries"]) + 1
    print(f"wrote {n_files} files to {args.output}; start at {written['readme']}")
    return 0
