"""``qubo-bench convert``: one problem from any format the project reads into another.

Reads what ``solve`` reads (energy ``.npz``, OR-Library with ``--index``, MQLib, ``.qubo``, dimod BQM, or
geometry, assembled with the defaults) and writes it with :func:`solvers.formats.write_problem`. The
constant of E(s) is kept where the format holds it (npz, bqm), in a comment the readers give back
(mqlib, qubo), or said on stderr where the file cannot hold it (orlib).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

from qubo_bench.errors import InputError

NAME = "convert"
HELP = "convert a problem between energy .npz, OR-Library, MQLib, .qubo and BQM files (or from geometry)"

#: Output suffixes that name a format; any other suffix needs --format.
SUFFIX_FORMATS = {".npz": "npz", ".bqm": "bqm", ".mqlib": "mqlib", ".qubo": "qubo", ".bqp": "orlib"}

#: Inputs larger than this (and geometry, which is assembled) show what is being done on stderr.
PROGRESS_BYTES = 8 * 2**20

#: How the objective of each text format is written in the constant's message.
_OBJECTIVES = {"orlib": "c - x'Wx", "mqlib": "c - x'Wx", "qubo": "c + sum_{i<=j} P_ij x_i x_j"}


def add_arguments(parser) -> None:
    from solvers.formats import WRITE_FORMATS

    parser.add_argument("input", metavar="IN",
                        help="energy .npz, OR-Library bqp file (with --index), MQLib file, .qubo file, dimod BQM file, "
                        "or geometry (instance .npz, mesh, SVG)")
    parser.add_argument("-o", "--output", required=True, metavar="OUT", help="output file")
    parser.add_argument("--format", default=None, metavar="FORMAT",
                        help=f"{', '.join(WRITE_FORMATS)} (default: from the suffix of OUT: "
                        + ", ".join(f"{s} {f}" for s, f in SUFFIX_FORMATS.items()) + ")")
    parser.add_argument("--index", type=int, default=None, metavar="K",
                        help="instance number (1-based) in an OR-Library file")
    parser.add_argument("--method", default=None, help="geometry only: assembly method (default boundary)")
    parser.add_argument("--eps", type=float, default=None, help="geometry only: relative ε")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")


def output_format(output: str, requested: str | None) -> str:
    """The format to write: ``--format``, else the one OUT's suffix names; a contradiction is refused."""
    from solvers.formats import WRITE_FORMATS

    if requested is not None and requested not in WRITE_FORMATS:
        raise InputError(f"unknown --format {requested!r}; choose one of {', '.join(WRITE_FORMATS)}")
    suffix = os.path.splitext(output)[1].lower()
    implied = SUFFIX_FORMATS.get(suffix)
    if requested is not None and implied is not None and implied != requested:
        raise InputError(f"{output}: the suffix {suffix} says {implied}, but --format says {requested}; "
                         "make them agree")
    if requested is None and implied is None:
        raise InputError(f"{output}: cannot tell the format from the suffix {suffix or '(none)'}; give --format "
                         f"({', '.join(WRITE_FORMATS)})")
    return requested or implied


def main(args) -> int:
    from qubo_bench.paths import check_output
    from qubo_bench.problem_files import load_problem, problem_format
    from solvers import formats

    kind = output_format(args.output, args.format)
    check_output(args.output, [args.input], what="-o")
    source = problem_format(args.input)
    large = os.path.getsize(args.input) > PROGRESS_BYTES or source == "geometry"
    say = (lambda text: None) if args.quiet or not large else (lambda text: print(text, file=sys.stderr, flush=True))
    start = time.perf_counter()
    say(f"reading {args.input} ({source}) ...")
    problem = load_problem(args.input, index=args.index, method=args.method, eps=args.eps)
    read_seconds = time.perf_counter() - start
    say(f"writing {args.output} ({kind}, n = {problem.n}) ...")
    directory = os.path.dirname(os.path.abspath(args.output))
    handle, partial = tempfile.mkstemp(prefix=".convert-", suffix=os.path.splitext(args.output)[1], dir=directory)
    os.close(handle)
    try:  # written beside OUT and renamed: OUT is never left half-written
        constant = formats.write_problem(partial, problem, kind, comment=f"qubo-bench convert {args.input}")
        os.replace(partial, args.output)
    except BaseException:
        os.unlink(partial)
        raise
    write_seconds = time.perf_counter() - start - read_seconds
    where = formats.KEEPS_CONSTANT[kind]
    if constant is not None and constant != 0.0:  # E(s) = c ± objective: say where c went
        relation = f"E(s) = {_OBJECTIVES[kind].replace('c', repr(constant), 1)} with s = 2x - 1"
        if where == "nowhere":
            print(f"{args.output}: the {kind} format cannot hold the constant: {relation}", file=sys.stderr)
        else:
            print(f"{args.output}: the {kind} objective has no constant: {relation} (kept in a comment that "
                  "qubo-bench reads back)", file=sys.stderr)
    if not args.quiet:
        size = os.path.getsize(args.output)
        how = "assembled with the defaults" if source == "geometry" else "read"
        print(f"{args.output}: {kind}, n = {problem.n}, {problem.nnz} stored entries of Q, {size} bytes; "
              f"{how} in {read_seconds:.3g} s, written in {write_seconds:.3g} s")
    return 0
