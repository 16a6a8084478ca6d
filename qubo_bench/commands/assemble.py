"""``qubo-bench assemble``: turn a mesh or an instance into its energy file (Q, Λ, patches)."""

from __future__ import annotations

import sys

from qubo_bench.errors import InputError

NAME = "assemble"
HELP = "assemble the Dirichlet energy E(s) = sᵀQs of a mesh, polyline file or instance"

FORMATS = ("npz", "bqm", "orlib", "mqlib")
#: The format each output suffix names (OR-Library files are bqpN.txt too: say --format orlib).
SUFFIX_FORMATS = {"npz": "npz", "bqm": "bqm", "bqp": "orlib", "orlib": "orlib", "mqlib": "mqlib"}


def add_arguments(parser) -> None:
    import assembly

    parser.add_argument("input", metavar="INPUT", help="instance .npz, mesh (OBJ, OFF, PLY, STL, ...) or SVG polylines")
    parser.add_argument("-o", "--output", required=True, metavar="OUT", help="output file")
    parser.add_argument("--method", default="boundary", metavar="METHOD",
                        help="boundary (default; with ε) or quadrature (the paper's facet pairs, no ε)")
    parser.add_argument("--eps", type=float, default=assembly.DEFAULT_EPS_REL,
                        help=f"softening length ε relative to the bounding-box diagonal (default {assembly.DEFAULT_EPS_REL:g})")
    parser.add_argument("--order", type=int, default=None,
                        help=f"boundary: Gauss points per sub-interval, {assembly.BOUNDARY_ORDER_RANGE[0]}-"
                        f"{assembly.BOUNDARY_ORDER_RANGE[1]} (default {assembly.DEFAULT_BOUNDARY_ORDER}); quadrature: rule "
                        f"degree, {assembly.QUADRATURE_ORDER_RANGE[0]}-{assembly.QUADRATURE_ORDER_RANGE[1]} "
                        f"(default {assembly.DEFAULT_QUADRATURE_ORDER})")
    parser.add_argument("--far-tol", type=float, default=assembly.DEFAULT_FAR_TOL,
                        help="boundary (3D): error bound of far patch pairs (multipole or tensor rule) relative to "
                        f"their entry scale (default {assembly.DEFAULT_FAR_TOL:g})")
    parser.add_argument("--format", default=None, metavar="FORMAT",
                        help="npz (energy file), bqm (dimod, spin), orlib or mqlib (QUBO text); default: the one OUT's "
                        "suffix names (.npz, .bqm, .bqp or .orlib, .mqlib)")
    parser.add_argument("--weld", type=float, default=None,
                        help="merge vertices closer than this times the bounding-box diagonal before assembling")
    parser.add_argument("--strict", action="store_true",
                        help="never reverse faces to build patches (only already-consistent neighbours join)")
    parser.add_argument("--sparse-threshold", type=float, default=None, metavar="T",
                        help="npz/bqm: drop off-diagonal |Q_ij| < T and store the sparse Q with the bound "
                        "sum of dropped |Q_ij| on the energy error of every assignment")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")


def main(args) -> int:
    from qubo_bench.energy_model import assemble_instance, energy_file_arrays
    from qubo_bench.geometry_io import load_geometry
    from qubo_bench.paths import check_output, output_format
    from solvers import formats

    if args.format is not None and args.format not in FORMATS:
        raise InputError(f"unknown --format {args.format!r}; choose one of {', '.join(FORMATS)}")
    check_output(args.output, [args.input], what="-o")
    args.format = output_format(args.output, args.format, SUFFIX_FORMATS)
    threshold = args.sparse_threshold
    if threshold is not None:
        if not (threshold >= 0.0 and threshold < float("inf")):
            raise InputError(f"--sparse-threshold must be a finite number ≥ 0, got {threshold!r}")
        if args.format not in ("npz", "bqm"):
            raise InputError(f"--sparse-threshold needs --format npz or bqm; {args.format} stores a dense QUBO")
    instance = load_geometry(args.input, weld=args.weld)
    model = assemble_instance(instance, method=args.method, eps=args.eps, order=args.order, strict=args.strict,
                              far_tol=args.far_tol)
    problem = model.problem
    constant = None  # the QUBO text formats cannot store it: E(s) = constant − xᵀWx
    arrays = energy_file_arrays(model)
    if threshold is not None:
        import scipy.sparse

        from solvers.problem import sparsify

        problem = sparsify(problem, threshold)
        arrays["Lambda"] = scipy.sparse.csr_matrix(arrays["Lambda"])
    if args.format == "npz":
        formats.write_energy_npz(args.output, problem, **arrays)
    elif args.format == "bqm":
        formats.write_bqm(args.output, problem)
    elif args.format == "orlib":
        constant = formats.write_orlib(args.output, [problem])[0]
    else:
        constant = formats.write_mqlib(args.output, problem, comment=f"qubo-bench assemble {args.input} --method {model.method}")
    if not args.quiet:
        if constant is not None:
            print(f"{args.output}: maximise x'Wx over x in {{0,1}}^n; E(s) = {constant!r} - x'Wx with s = 2x - 1")
        if threshold is not None:
            print(f"{args.output}: sparse Q, {problem.nnz} of {problem.n ** 2} entries kept (|Q_ij| >= {threshold:g}); "
                  f"every energy within {problem.dropped_mass:.6g} of the dense one")
        eps = f"eps={model.eps_rel:g} (abs {model.eps_abs:.3g})" if model.method == "boundary" else "no eps"
        print(
            f"{args.output}: n={problem.n} patches from {instance.n_faces} faces, method={model.method}, {eps}, "
            f"{model.info['n_pairs']} pairs in {model.timings['assembly']:.3f} s",
            file=sys.stdout,
        )
    return 0
