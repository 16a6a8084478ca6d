"""``qubo-bench export``: write geometry for viewing, or campaign results as CSV/JSON (--db)."""

from __future__ import annotations

import os

from qubo_bench.errors import InputError

NAME = "export"
HELP = "write a mesh/SVG for viewing (INPUT -o OUT.obj|ply|off|stl|svg) or campaign results (--db DB)"

RESULT_FORMATS = ("csv", "json")


def add_arguments(parser) -> None:
    parser.add_argument("input", metavar="INPUT", nargs="?", help="instance .npz, mesh or SVG to write as geometry")
    parser.add_argument("--db", metavar="DB", help="campaign results database to export instead of geometry")
    parser.add_argument(
        "-o", "--output", metavar="OUT", help="output file; geometry format by suffix; results go to stdout if omitted"
    )
    parser.add_argument("--apply-truth", action="store_true", help="geometry: put faces in their true orientation first")
    parser.add_argument("--weld", type=float, default=None, help="geometry: merge vertices closer than this × bbox diagonal")
    parser.add_argument("--format", default=None, metavar="FORMAT", help="--db: csv (default) or json")
    parser.add_argument("--table", default="runs", choices=("runs", "field"),
                        help="--db: one row per run (default), or the field's metrics per family and solver "
                             "(first-equal, first-strict, mean deviation, mean rank)")


def main(args) -> int:
    if (args.input is None) == (args.db is None):
        raise InputError("export needs exactly one of INPUT (geometry) or --db DB (results)")
    if args.db is not None:
        return _export_results(args)
    return _export_geometry(args)


def _export_results(args) -> int:
    if args.apply_truth or args.weld is not None:
        raise InputError("--apply-truth and --weld apply to geometry, not to --db")
    if not os.path.isfile(args.db):
        raise InputError(f"{args.db}: no such file")
    if args.output is not None:
        from qubo_bench.paths import check_output

        check_output(args.output, [args.db], what="-o")
    fmt = args.format
    if fmt is not None and fmt not in RESULT_FORMATS:
        raise InputError(f"unknown --format {fmt!r}; choose one of {', '.join(RESULT_FORMATS)}")
    if args.output is not None:
        from qubo_bench.paths import output_format

        fmt = output_format(args.output, fmt, {f: f for f in RESULT_FORMATS})
    fmt = fmt or "csv"  # to stdout
    from qubo_bench.results.export import export_results

    export_results(args.db, fmt, args.output, table=args.table)
    return 0


def _export_geometry(args) -> int:
    from qubo_bench.geometry_io import load_geometry, write_geometry

    if args.format is not None:
        raise InputError("--format applies to --db; geometry's format comes from the -o suffix")
    if args.output is None:
        raise InputError("export INPUT needs -o OUT.{obj,ply,off,stl,svg}")
    from qubo_bench.paths import check_output

    check_output(args.output, [args.input], what="-o")
    instance = load_geometry(args.input, weld=args.weld)
    flipped = None
    if args.apply_truth:
        if instance.truth_flipped is None:
            raise InputError(f"{args.input}: --apply-truth needs an instance with ground truth (truth_flipped)")
        flipped = instance.truth_flipped
    write_geometry(instance, args.output, faces_flipped=flipped)
    print(f"{args.output}: {instance.n_faces} faces" + (", in their true orientation" if flipped is not None else ""))
    return 0
