"""``qubo-bench generate``: write an instance of a generator family, with ground truth."""

from __future__ import annotations

from qubo_bench.commands._options import instance_seed
from qubo_bench.errors import InputError

NAME = "generate"
HELP = "generate an instance with ground truth (families: gaps3d, cracks3d, ..., see --list)"


def _all_parameters() -> dict:
    """Every family parameter (except ``mesh``, which is ``--mesh``) -> families that take it."""
    from qubo_bench.generators import FAMILIES

    users = {}
    for family in FAMILIES.values():
        for name in family.params:
            if name != "mesh":
                users.setdefault(name, []).append(family.name)
    return dict(sorted(users.items()))


def add_arguments(parser) -> None:
    parser.add_argument("family", metavar="FAMILY", nargs="?", help="instance family (see --list)")
    parser.add_argument("-o", "--output", metavar="FILE.npz", help="instance file to write")
    parser.add_argument("--seed", default=0, type=instance_seed, help="random seed (default 0); same seed, same instance")
    parser.add_argument("--mesh", metavar="IN", help="closed, consistently oriented mesh to use as the base shape")
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="K=V",
        help="set a family parameter (repeatable); the same as the explicit option --K V",
    )
    parser.add_argument("--list", action="store_true", help="list the families with their parameters and exit")
    options = parser.add_argument_group("family parameters (each family uses some of them; see --list)")
    for name, families in _all_parameters().items():
        options.add_argument(
            f"--{name.replace('_', '-')}", dest=f"param_{name}", metavar="V", help=f"used by {', '.join(families)}"
        )


def _requested_parameters(args) -> dict:
    params = {}
    for item in args.param:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--param needs KEY=VALUE, got {item!r}")
        params[key.strip().replace("-", "_")] = value.strip()
    for name in _all_parameters():
        value = getattr(args, f"param_{name}")
        if value is not None:
            if name in params and params[name] != value:
                raise InputError(f"parameter {name} given twice with different values")
            params[name] = value
    if args.mesh is not None:
        params["mesh"] = args.mesh
    return params


def _print_families() -> None:
    from qubo_bench.generators import FAMILIES

    for family in FAMILIES.values():
        print(f"{family.name} ({family.dim}D): {family.description}")
        params = ", ".join(f"{k}={v}" for k, v in family.params.items())
        print(f"    parameters: {params}")
        print(f"    size: {', '.join(family.size_knobs)}; difficulty: {', '.join(family.difficulty_knobs)}")


def main(args) -> int:
    from qubo_bench.generators import FAMILIES, generate
    from qubo_bench.instance import save_instance

    if args.list:
        _print_families()
        return 0
    if args.family is None:
        raise InputError("generate needs a FAMILY (one of: " + ", ".join(FAMILIES) + ")")
    if args.output is None:
        raise InputError("generate needs -o FILE.npz")
    if not args.output.lower().endswith(".npz"):
        raise InputError(f"{args.output}: an instance file must end in .npz")
    from qubo_bench.paths import check_output

    check_output(args.output, [args.mesh], what="-o")
    params = _requested_parameters(args)
    if "mesh" in params and args.family in FAMILIES and not FAMILIES[args.family].takes_mesh:
        raise InputError(f"family {args.family} does not take --mesh")
    instance = generate(args.family, seed=args.seed, **params)
    save_instance(instance, args.output)
    flipped = int(instance.truth_flipped.sum())
    print(f"{args.output}: {args.family} seed {args.seed}, {instance.n_faces} faces, {flipped} flipped"
          + _patch_count_note(instance))
    return 0


def _patch_count_note(instance) -> str:
    """``", N patches"``, and what was asked for when the family's patch knob gave fewer (``""`` without one)."""
    from qubo_bench.patches import extract_patches

    knob = next((k for k in ("patches", "pieces") if k in instance.meta.get("params", {})), None)
    if knob is None:
        return ""
    asked = int(instance.meta["params"][knob])
    got = extract_patches(instance).n_patches
    if got >= asked:  # more: attached parts and polylines are patches of their own
        return f", {got} patches"
    resolution = "--faces" if instance.dim == 3 else "--segments"
    return f", {got} patches (asked for {knob} = {asked}; at this resolution it gives {got}: raise {resolution} for more)"
