"""``qubo-bench library build|verify|update``: the versioned instance library (docs/library.md)."""

from __future__ import annotations

import sys

from qubo_bench.errors import InputError

NAME = "library"
HELP = "build a versioned instance library (files + manifest), verify its hashes, update its best-knowns"


def add_arguments(parser) -> None:
    actions = parser.add_subparsers(dest="action", metavar="ACTION")
    build = actions.add_parser("build", help="write a library's instances and manifest into a directory")
    build.add_argument("spec", nargs="?", default="qb-lib-1", metavar="SPEC",
                       help="a shipped library name (default qb-lib-1) or a library TOML file")
    build.add_argument("-o", "--output", required=True, metavar="DIR", help="directory to write into")
    build.add_argument("--max-n", type=int, default=None, metavar="N",
                       help="build only the instances whose size tier is at most N spins")
    build.add_argument("--formats", default="", metavar="LIST",
                       help="extra formats besides npz and mqlib, comma-separated: orlib, bqm, qubo")
    build.add_argument("--list", action="store_true",
                       help="print the instances and their estimated file sizes, build nothing")
    build.add_argument("--fresh", action="store_true",
                       help="rebuild every instance (by default the files an earlier build of the same spec "
                            "wrote into DIR are kept and only hashed, so an interrupted build resumes)")
    build.add_argument("--quiet", action="store_true", help="no progress lines")
    verify = actions.add_parser("verify", help="check every file of a built library against its manifest")
    verify.add_argument("directory", metavar="DIR")
    update = actions.add_parser("update", help="take better best-known solutions (and bounds) from a results store")
    update.add_argument("directory", metavar="DIR")
    update.add_argument("--db", required=True, metavar="STORE", help="a results SQLite file (read only)")
    update.add_argument("--quiet", action="store_true", help="print nothing but errors and warnings")


def main(args) -> int:
    if args.action is None:
        raise InputError("library needs an action: build, verify or update (see 'qubo-bench library --help')")
    return {"build": _build, "verify": _verify, "update": _update}[args.action](args)


def _build(args) -> int:
    from qubo_bench.library.build import FORMATS, build_library, dense_file_bytes
    from qubo_bench.library.spec import load_library_spec

    spec = load_library_spec(args.spec)
    if args.max_n is not None and args.max_n < 1:
        raise InputError(f"--max-n must be a positive number of spins, got {args.max_n}")
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise InputError(f"unknown --formats entry {unknown[0]!r}; choose from {', '.join(FORMATS)}")
    formats = ["npz", "mqlib", *[f for f in formats if f not in ("npz", "mqlib")]]
    selected = spec.selected(args.max_n)
    sizes = [sum(dense_file_bytes(inst.tier)[f] for f in formats) for inst in selected]
    if args.list:
        for inst, size in zip(selected, sizes):
            print(f"{inst.name}\t{inst.family}\tn ≈ {inst.tier}\t~{size / 1e6:.1f} MB")
    if args.list or not args.quiet:
        print(f"{spec.name}: {len(selected)} instances, about {sum(sizes) / 1e9:.2f} GB on disk "
              f"({', '.join(formats)})", file=sys.stdout if args.list else sys.stderr)
    if args.list:
        return 0
    if not selected:
        raise InputError(f"no instance of {spec.name} has a tier ≤ {args.max_n}")
    import os
    import shutil

    from qubo_bench.paths import check_output

    check_output(args.output, [spec.path] if os.path.isfile(spec.path) else [], what="-o", directory=True)
    parent = os.path.dirname(os.path.abspath(args.output))
    free = shutil.disk_usage(parent if os.path.isdir(parent) else ".").free
    if sum(sizes) > free:
        raise InputError(f"{spec.name} needs about {sum(sizes) / 1e9:.1f} GB, only {free / 1e9:.1f} GB free "
                         f"on {parent}; use --max-n")
    build_library(spec, args.output, max_n=args.max_n, formats=formats, progress=not args.quiet,
                  reuse=not args.fresh)
    return 0


def _verify(args) -> int:
    from qubo_bench.library.manifest import read_manifest, verify_library

    failures = verify_library(args.directory)
    for line in failures:
        print(f"qubo-bench: error: {line}", file=sys.stderr)
    if failures:
        return 2
    manifest = read_manifest(args.directory)
    files = sum(len(r.get("files") or {}) for r in manifest["instances"])
    print(f"{args.directory}: {len(manifest['instances'])} instances, {files} files, every sha256 matches")
    return 0


def _update(args) -> int:
    from qubo_bench.library.update import update_library

    summary = update_library(args.directory, args.db)
    if not args.quiet:
        print(summary.text())
    return 0
