"""``qubo-bench new-solver NAME``: write a solver plugin package from the template (it passes the kit)."""

from __future__ import annotations

NAME = "new-solver"
HELP = "write a solver plugin package (entry point, a working _solve, a kit test, a README) to start from"


def add_arguments(parser) -> None:
    parser.add_argument("name", metavar="NAME", help="the solver's name, e.g. my-annealer (lower case, dashes)")
    parser.add_argument("-o", "--output", metavar="DIR", default=None,
                        help="directory to create (default: ./NAME); it must not exist")


def main(args) -> int:
    from qubo_bench.solver_template import write_solver_template

    directory = args.output or args.name
    written = write_solver_template(args.name, directory)
    for path in written:
        print(path)
    print(f"next: cd {directory} && pip install -e . && python -m pytest", flush=True)
    return 0
