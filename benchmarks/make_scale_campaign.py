"""Write the ``scale`` campaign TOML: six families at n ≈ 10², 10³, 3·10³, 10⁴ against every solver.

Run from the repository root::

    python benchmarks/make_scale_campaign.py > qubo_bench/campaign/scale.toml
    python benchmarks/make_scale_campaign.py --sizes 100,1000 --name scale-small \\
        > qubo_bench/campaign/scale-small.toml

The one knob that sizes the grid is ``--sizes`` (the target numbers of spins); ``--budget``
multiplies every time limit and ``--seeds`` sets the solver seeds. Each solver is one entry whose
time limit, hard limit and time-dependent parameters are rules of the instance's n
(``qubo_bench/campaign/budgets.py``), so the same solver has one label at every size. The generator parameters that
give each target n are found here, by generating seed 0 and counting its patches (a few seconds),
so the TOML holds plain numbers. The printed estimate of the wall time assumes that every run uses
its whole time limit on one of ``--workers`` cores; runs that end early (spectral, declines) only
shorten it.
"""

from __future__ import annotations

import argparse
import inspect
import sys

from qubo_bench.generators import generate
from qubo_bench.patches import extract_patches
from qubo_bench.sandbox.limits import hard_limit

#: Seconds each solver gets on n spins: TIME_PER_SPIN·n clipped to [TIME_MIN, TIME_MAX], the same for
#: every solver at a given n (2 s at n ≤ 1000, 6 s at 3000, 20 s from 10⁴ on).
TIME_PER_SPIN, TIME_MIN, TIME_MAX = 2e-3, 2.0, 20.0
#: neal's sweeps per read, NEAL_SWEEP_WORK/n clipped to [30, 1000]: one read must fit several times
#: into the time limit on a dense n × n problem (a sweep touches every coupling).
NEAL_SWEEP_WORK, NEAL_SWEEPS_MIN, NEAL_SWEEPS_MAX = 3e5, 30, 1000
#: Reads "without end": more than fit in any time limit, so neal and steepest-descent read until the
#: limit (10⁶ made neal allocate and seed a million reads up front and die at the hard limit).
UNBOUNDED_READS = 10_000
#: Open and closed parts of attachments3d by size ("dozens of parts").
ATTACHMENT_PARTS = {100: (8, 4), 1000: (16, 8), 3000: (24, 12), 10000: (32, 16)}


def time_limit(n: int, budget: float = 1.0) -> float:
    """Seconds at ``n`` spins: what the campaign's ``time_limit`` rule gives (the estimate uses it)."""
    return budget * min(max(TIME_PER_SPIN * n, TIME_MIN), TIME_MAX)


def n_spins(family: str, params: dict) -> int:
    """Number of patches (spins) of the seed-0 instance of ``family`` with ``params``."""
    return extract_patches(generate(family, seed=0, **params)).n_patches


def _calibrated(family: str, params: dict, target: int, knob: str = "patches", rounds: int = 3) -> dict:
    """``params`` with ``knob`` corrected until the instance has about ``target`` spins.

    Gaps delete small regions whole and split others, so ``patches`` regions do not give exactly
    ``patches`` spins; a few proportional corrections bring it within a few percent.
    """
    params = dict(params)
    for _ in range(rounds):
        n = n_spins(family, params)
        if abs(n - target) <= 0.02 * target:
            break
        params[knob] = max(1, int(round(params[knob] * target / n)))
    return params


def family_params(target: int) -> list:
    """(family, params) pairs whose seed-0 instances have about ``target`` spins."""
    opened, closed = ATTACHMENT_PARTS.get(target, (max(2, target // 300), max(1, target // 600)))
    walls = max(1, int(round((target - 1) / 2.5)))
    return [
        ("soup3d", {"shape": "torus", "faces": target}),
        ("gaps3d", _calibrated("gaps3d", {"shape": "torus", "faces": 16 * target, "patches": target}, target)),
        ("cracks3d", {"shape": "torus", "faces": 6 * target, "patches": target}),
        ("attachments3d", _calibrated("attachments3d", {"faces": 16 * target, "patches": target - opened - closed,
                                                        "open_parts": opened, "closed_parts": closed}, target)),
        ("nonmanifold3d", {"walls": walls, "fins": max(1, walls // 2), "resolution": 2}),
        ("random2d", {"shapes": max(1, target // 10), "pieces": 10, "segments": 60}),
    ]


def _cpsat_takes_deterministic_time() -> bool:
    from solvers.registry import get_solver_class

    return "deterministic_time" in inspect.signature(get_solver_class("cpsat").__init__).parameters


def _rule(coefficient: str, lo, hi) -> str:
    return f'{{ per_n = "{coefficient}", lo = {lo!r}, hi = {hi!r} }}'


def time_rule(budget: float = 1.0) -> str:
    """The ``time_limit`` rule (inline TOML): TIME_PER_SPIN·n in [TIME_MIN, TIME_MAX], times ``budget``."""
    return _rule(f"{budget * TIME_PER_SPIN:g} * n", budget * TIME_MIN, budget * TIME_MAX)


def hard_rule(budget: float = 1.0) -> str:
    """The ``hard_limit`` rule: :func:`hard_limit` of the time limit, as a rule of its own."""
    return _rule(f"30 + {2 * budget * TIME_PER_SPIN:g} * n", hard_limit(budget * TIME_MIN),
                 hard_limit(budget * TIME_MAX))


def solver_entries(budget: float = 1.0) -> list:
    """(name, params) of every sampling solver, one entry each; size-dependent parameters as rules.

    Every parameter that must follow the time limit is a rule of n with the limit's clipping:
    CP-SAT's deterministic time equals it, tabu's 10 reads take a tenth of it each (milliseconds).
    """
    cpsat = {"num_workers": 1}
    if _cpsat_takes_deterministic_time():
        cpsat["deterministic_time"] = time_rule(budget)
    tabu_reads = 10
    tabu_timeout = _rule(f"{1000 * budget * TIME_PER_SPIN / tabu_reads:g} * n",
                         max(20, int(1000 * budget * TIME_MIN / tabu_reads)), int(1000 * budget * TIME_MAX / tabu_reads))
    return [
        ("neal", {"num_reads": UNBOUNDED_READS,
                  "num_sweeps": _rule(f"{NEAL_SWEEP_WORK:g} * n^-1", NEAL_SWEEPS_MIN, NEAL_SWEEPS_MAX)}),
        ("cpsat", cpsat),
        ("spectral", {"num_vectors": 3, "num_samples": 50, "polish": True}),
        ("tabu", {"num_reads": tabu_reads, "timeout": tabu_timeout}),
        ("steepest-descent", {"num_reads": UNBOUNDED_READS}),
        ("rank2", {"restarts": UNBOUNDED_READS}),
    ]


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value + '"'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _inline(params: dict) -> str:
    """Inline TOML table; a value already written as a size rule (``{ per_n = ... }``) goes in as is."""
    def value(v):
        return v if isinstance(v, str) and v.startswith("{ per_n") else _toml_value(v)

    return "{ " + ", ".join(f"{k} = {value(v)}" for k, v in params.items()) + " }"


def estimate(sizes: list, seeds: int, budget: float, workers: int, n_families: int, n_solvers: int) -> tuple:
    """(expected, worst) wall seconds: every run uses its limit, or its hard limit."""
    expected = worst = 0.0
    for size in sizes:
        runs = n_families * n_solvers * seeds
        expected += runs * time_limit(size, budget) / workers
        worst += runs * hard_limit(time_limit(size, budget)) / workers
    return expected, worst


def campaign_text(sizes: list, *, seeds: int = 3, budget: float = 1.0, name: str = "scale", workers: int = 2) -> str:
    """The campaign TOML for target sizes ``sizes`` (sorted ascending)."""
    sizes = sorted(int(s) for s in sizes)
    instances = [(size, family, params) for size in sizes for family, params in family_params(size)]
    n_families = len(family_params(sizes[0]))
    expected, worst = estimate(sizes, seeds, budget, workers, n_families, len(solver_entries(budget)))
    command = f"python benchmarks/make_scale_campaign.py --sizes {','.join(map(str, sizes))}"
    if seeds != 3:
        command += f" --seeds {seeds}"
    if budget != 1.0:
        command += f" --budget {budget:g}"
    if name != "scale":
        command += f" --name {name}"
    lines = [
        f"# The {name} campaign: where the solvers part ways (issue 13 §5). Written by",
        f"#   {command}",
        "# (edit that script, not this file).",
        "#",
        "# Six families at n ≈ " + ", ".join(str(s) for s in sizes) + " spins, one instance each (generator seed 0),",
        f"# {seeds} solver seeds, every built-in solver with the same time limit at each n: one entry per",
        f"# solver whose limits and size-dependent parameters are rules of n (time_limit = "
        f"{budget * TIME_PER_SPIN:g}·n clipped",
        f"# to [{budget * TIME_MIN:g}, {budget * TIME_MAX:g}] s; docs/campaigns.md, \"Budgets that depend on n\"). "
        "Anytime traces are stored with every run.",
        f"# Estimated wall time on {workers} cores: {expected / 60:.0f} min if every run uses its whole",
        f"# time limit (spectral and declines end earlier), at most {worst / 60:.0f} min if every run hit",
        "# its hard limit; plus the instances' assembly.",
        "",
        "[campaign]",
        f'name = "{name}"',
        f'description = "six families at n = {"/".join(str(s) for s in sizes)}, every solver, equal time per size"',
        f"repetitions = {seeds}",
        "",
        "[assembly]",
        'method = "boundary"',
        "eps = 1e-3",
        "",
    ]
    for size, family, params in instances:
        lines += ["[[instances]]", f'family = "{family}"    # n ≈ {size}', f"params = {_inline(params)}", ""]
    lines += [
        "# ------------------------------------------------------------------------------- solvers",
        "",
        "[[solvers]]",
        'name = "exhaustive"      # declines above its max_n (36) through skip(), with the reason',
        'label = "exhaustive"',
        "params = { num_threads = 1 }",
        "repetitions = 1",
        f"time_limit = {budget * TIME_MIN!r}",
        "",
    ]
    for solver, params in solver_entries(budget):
        lines += ["[[solvers]]", f'name = "{solver}"', f'label = "{solver}"', f"params = {_inline(params)}",
                  f"time_limit = {time_rule(budget)}", f"hard_limit = {hard_rule(budget)}", ""]
    return "\n".join(lines).rstrip() + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="100,1000,3000,10000", help="target spins, comma-separated")
    parser.add_argument("--seeds", type=int, default=3, help="solver seeds (default 3)")
    parser.add_argument("--budget", type=float, default=1.0, help="factor on every time limit (default 1)")
    parser.add_argument("--name", default="scale", help="campaign name (default scale)")
    parser.add_argument("--workers", type=int, default=2, help="cores assumed by the estimate (default 2)")
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    text = campaign_text(sizes, seeds=args.seeds, budget=args.budget, name=args.name, workers=args.workers)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
