"""The campaign file: reading its TOML and checking it against the schema.

The format is documented, with a commented example, in docs/campaigns.md; the default campaign
is ``qubo_bench/campaign/default.toml``. :func:`load_campaign` reads and validates a file and
:func:`parse_campaign` a text, into a :class:`~qubo_bench.campaign.spec.Campaign`; every mistake
raises :class:`~qubo_bench.errors.InputError` naming the file, the line (where it can be found)
and the key.
"""

from __future__ import annotations

import glob
import math
import os
import sys
from importlib import resources

from qubo_bench.campaign.budgets import is_size_rule, parse_size_rule
from qubo_bench.campaign.grid import expand_grid
from qubo_bench.campaign.keys import canonical_json, solver_key_params
from qubo_bench.campaign.spec import (INSTANCE_SEED_BOUND, RANDOM_ISING, SOLVER_SEED_BOUND, Campaign, InstanceSpec,
                                      SolverSpec, resolve_budget)
from qubo_bench.campaign.toml_locations import ErrorContext
from qubo_bench.errors import InputError
from solvers.base import BUDGETS

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "load_campaign",
    "parse_campaign",
    "format_label",
    "TIME_BUDGET_SUFFIX",
]

#: Appended to the label of a solver entry on a time budget (``rank2/time``), so that the same
#: solver on both budgets has two labels, and the kind of budget shows wherever the label does.
TIME_BUDGET_SUFFIX = "/time"

_CAMPAIGN_KEYS = {
    "name": str, "time_limit": float, "hard_limit": float, "setup_limit": float, "repetitions": int,
    "seeds": list, "references": list, "warmup": bool, "description": str, "reference_values": str,
}
_ASSEMBLY_KEYS = {"method": str, "eps": float, "order": int}
_INSTANCE_SOURCES = ("family", "meshes", "problems")
_INSTANCE_KEYS = {
    "family": str, "meshes": list, "problems": list, "seeds": list, "params": dict, "grid": dict,
    "index": list, "weld": float, "label": str, "repetitions": int,
}
_SOLVER_KEYS = {
    "name": str, "params": dict, "grid": dict, "repetitions": int, "seeds": list, "time_limit": float,
    "hard_limit": float, "max_n": int, "min_n": int, "families": list, "dims": list, "label": str,
    "budget": str,
}
_TOP_KEYS = {"campaign": dict, "assembly": dict, "instances": list, "solvers": list, "orienters": list}
_RANDOM_ISING_PARAMS = {"n", "density", "field"}
#: Number-valued keys for which 0 is meaningful (``weld = 0`` merges exact duplicates only).
_NON_NEGATIVE_KEYS = {"weld"}


def format_label(name: str, params: dict) -> str:
    """BenchOpt-style label ``name[k=v,...]`` (keys sorted), or ``name`` without parameters."""
    if not params:
        return name
    parts = []
    for key in sorted(params):
        value = params[key]
        text = canonical_json(value) if isinstance(value, (list, dict)) else str(value)
        parts.append(f"{key}={text}")
    return f"{name}[{','.join(parts)}]"


def _type_name(value) -> str:
    return {str: "a string", int: "an integer", float: "a number", bool: "true or false",
            list: "an array", dict: "a table"}.get(type(value), type(value).__name__)


def _check_table(ctx: ErrorContext, data: dict, allowed: dict, table, index) -> None:
    for key, value in data.items():
        if key not in allowed:
            raise ctx.error(f"unknown key {key!r} (allowed: {', '.join(sorted(allowed))})", table, index, key)
        expected = allowed[key]
        ok = isinstance(value, expected) and not (expected in (int, float) and isinstance(value, bool))
        if expected is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True
        if not ok:
            raise ctx.error(f"must be {_type_name(expected())}, got {_type_name(value)} {value!r}", table, index, key)
        if expected is float and key in _NON_NEGATIVE_KEYS:
            if not (math.isfinite(value) and value >= 0):
                raise ctx.error(f"must be a non-negative number, got {value!r}", table, index, key)
        elif expected is float and not (math.isfinite(value) and value > 0):
            raise ctx.error(f"must be a positive number, got {value!r}", table, index, key)
        if expected is int and key in ("repetitions",) and value < 1:
            raise ctx.error(f"must be at least 1, got {value!r}", table, index, key)
        if expected is int and key == "repetitions" and value > SOLVER_SEED_BOUND:
            raise ctx.error(f"must be at most {SOLVER_SEED_BOUND}, got {value!r}", table, index, key)


def _int_list(ctx, values, table, index, key, bound=None) -> tuple:
    if not values or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in values):
        raise ctx.error(f"must be a non-empty array of non-negative integers, got {values!r}", table, index, key)
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise ctx.error(f"lists {repeated[0]} twice (each value gives one run; a repeat would silently be merged)",
                        table, index, key)
    if bound is not None:
        too_big = [v for v in values if v >= bound]
        if too_big:
            exponent = bound.bit_length() - 1
            raise ctx.error(f"every seed must be below 2**{exponent}, got {too_big[0]}", table, index, key)
    return tuple(values)


def _seeds(ctx, entry: dict, defaults: tuple, table, index, bound=SOLVER_SEED_BOUND) -> tuple:
    if "seeds" in entry and "repetitions" in entry:
        raise ctx.error("give either seeds or repetitions, not both", table, index, "seeds")
    if "seeds" in entry:
        return _int_list(ctx, entry["seeds"], table, index, "seeds", bound)
    if "repetitions" in entry:
        return tuple(range(entry["repetitions"]))
    return defaults


def _resolve_paths(ctx, patterns, base_dir, table, index, key) -> list:
    paths = []
    for pattern in patterns:
        if not isinstance(pattern, str):
            raise ctx.error(f"must be an array of paths or globs, got {pattern!r}", table, index, key)
        full = pattern if os.path.isabs(pattern) else os.path.join(base_dir, pattern)
        matches = sorted(glob.glob(full, recursive=True))
        if not matches:
            raise ctx.error(f"no file matches {pattern!r}", table, index, key)
        paths.extend(matches)
    return paths


def _parse_instances(ctx, entries, base_dir) -> list:
    try:
        from qubo_bench.generators import FAMILIES
    except ImportError:  # the generators package is optional for QUBO-only campaigns
        FAMILIES = {}
    specs = []
    for index, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ctx.error("each [[instances]] entry must be a table", "instances", index)
        _check_table(ctx, entry, _INSTANCE_KEYS, "instances", index)
        sources = [k for k in _INSTANCE_SOURCES if k in entry]
        if len(sources) != 1:
            raise ctx.error(f"needs exactly one of {', '.join(_INSTANCE_SOURCES)} (found {sources or 'none'})",
                            "instances", index)
        source = sources[0]
        seeds = _seeds(ctx, entry, (0,), "instances", index, INSTANCE_SEED_BOUND)
        if source == "family":
            family = entry["family"]
            if family != RANDOM_ISING and family not in FAMILIES:
                known = sorted(FAMILIES) + [RANDOM_ISING]
                raise ctx.error(f"unknown family {family!r} (known: {', '.join(known)})", "instances", index, "family")
            fixed = dict(entry.get("params", {}))
            if isinstance(fixed.get("mesh"), str) and not os.path.isabs(fixed["mesh"]):
                fixed["mesh"] = os.path.join(base_dir, fixed["mesh"])  # relative to the campaign file
            if family in FAMILIES:
                for where in ("params", "grid"):
                    for key, value in entry.get(where, {}).items():
                        values = value if where == "grid" and isinstance(value, list) else [value]
                        try:
                            for one in values:
                                FAMILIES[family].convert(key, one)
                        except InputError as exc:
                            raise ctx.error(str(exc), "instances", index, f"{where}.{key}") from None
            for params in expand_grid(ctx, fixed, entry.get("grid", {}), "instances", index):
                if family == RANDOM_ISING:
                    unknown = set(params) - _RANDOM_ISING_PARAMS
                    if unknown or "n" not in params:
                        raise ctx.error(f"random_ising takes n (required), density and field; got {sorted(params)}",
                                        "instances", index, "params")
                for seed in seeds:
                    label = format_label(family, {**params, "seed": seed})
                    specs.append(InstanceSpec("family", family, label,
                                              {"family": family, "seed": seed, "params": params}))
        elif source == "meshes":
            for path in _resolve_paths(ctx, entry["meshes"], base_dir, "instances", index, "meshes"):
                label = os.path.basename(path)
                specs.append(InstanceSpec("mesh", entry.get("label", "file"), label,
                                          {"path": os.path.abspath(path), "weld": entry.get("weld")}))
        else:
            indices = entry.get("index", [None])
            for path in _resolve_paths(ctx, entry["problems"], base_dir, "instances", index, "problems"):
                for problem_index in indices:
                    label = os.path.basename(path) + (f"#{problem_index}" if problem_index is not None else "")
                    specs.append(InstanceSpec("problem", entry.get("label", "qubo"), label,
                                              {"path": os.path.abspath(path), "index": problem_index}))
        applicability = (("index", ("problems",)), ("weld", ("meshes",)), ("label", ("meshes", "problems")),
                         ("seeds", ("family",)), ("repetitions", ("family",)), ("params", ("family",)),
                         ("grid", ("family",)))
        for key, applies_to in applicability:
            if key in entry and source not in applies_to:
                raise ctx.error(f"only applies to {' and '.join(applies_to)} entries", "instances", index, key)
    return specs


def _parse_solvers(ctx, entries, table, defaults) -> list:
    from qubo_bench.sandbox.factory import build_component
    from qubo_bench.sandbox.limits import hard_limit as hard_limit_of

    kind = "solver" if table == "solvers" else "orienter"
    specs = []
    for index, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise ctx.error(f"each [[{table}]] entry must be a table", table, index)
        per_n, entry = _size_rules(ctx, entry, table, index)
        _check_table(ctx, entry, _SOLVER_KEYS, table, index)
        if "name" not in entry:
            raise ctx.error("missing required key 'name'", table, index)
        seeds = _seeds(ctx, entry, defaults["seeds"], table, index)
        time_limit = hard_limit = None
        if "time_limit" not in per_n:
            time_limit = float(entry.get("time_limit", defaults["time_limit"]))
        if "hard_limit" not in per_n:
            if "hard_limit" in entry or defaults["hard_limit"]:
                hard_limit = float(entry.get("hard_limit", defaults["hard_limit"]))
            elif time_limit is not None:
                hard_limit = hard_limit_of(time_limit)
        if time_limit is not None and hard_limit is not None and hard_limit < time_limit:
            raise ctx.error(f"hard_limit {hard_limit} is below time_limit {time_limit}", table, index, "hard_limit")
        families = tuple(entry["families"]) if "families" in entry else None
        if families is not None and (not families or not all(isinstance(f, str) for f in families)):
            raise ctx.error(f"must be a non-empty array of family names (strings), got {list(families)!r}",
                            table, index, "families")
        dims = tuple(entry["dims"]) if "dims" in entry else None
        if dims is not None and (not dims or not all(type(d) is int and d in (2, 3) for d in dims)):
            raise ctx.error(f"dims must list 2 and/or 3, got {list(dims)!r}", table, index, "dims")
        for key in ("max_n", "min_n"):
            if key in entry and entry[key] < 0:
                raise ctx.error(f"must be non-negative, got {entry[key]}", table, index, key)
        if "min_n" in entry and "max_n" in entry and entry["min_n"] > entry["max_n"]:
            raise ctx.error(f"min_n = {entry['min_n']} is above max_n = {entry['max_n']}: every run of this entry "
                            "would be skipped", table, index, "min_n")
        budget = entry.get("budget", "work")
        if budget not in BUDGETS:
            raise ctx.error(f"must be one of {', '.join(map(repr, BUDGETS))}, got {budget!r}", table, index, "budget")
        if kind == "orienter" and "budget" in entry:
            raise ctx.error("only applies to [[solvers]] (orienters have no budget)", table, index, "budget")
        points = expand_grid(ctx, entry.get("params", {}), entry.get("grid", {}), table, index)
        if "label" in entry and len(points) != 1:
            raise ctx.error(f"one label cannot name the {len(points)} configurations of a grid (each is labelled by "
                            "its parameters); drop label or split the entry", table, index, "label")
        for params in points:
            try:
                solver = build_component(kind, entry["name"], params)
            except (InputError, ValueError, TypeError) as exc:
                key = "params" if ("parameter" in str(exc) and params) else "name"
                raise ctx.error(str(exc), table, index, key) from None
            if per_n:
                _check_size_rules(ctx, kind, entry["name"], params, per_n, time_limit, hard_limit, table, index)
            if budget == "time" and not getattr(solver, "supports_time_budget", False):
                raise ctx.error(f"{entry['name']} has no time budget (it ends on its work budget); "
                                "remove budget or set it to 'work'", table, index, "budget")
            key_params = solver_key_params(solver, params)
            if len(points) == 1 and "label" in entry:
                label = entry["label"]
            elif isinstance(getattr(solver, "label", None), str) and solver.label:
                label = solver.label
            else:
                label = format_label(entry["name"], params)
            if budget == "time" and not (len(points) == 1 and "label" in entry):
                label += TIME_BUDGET_SUFFIX
            specs.append(SolverSpec(kind, entry["name"], params, label, key_params, seeds, time_limit, hard_limit,
                                    entry.get("max_n"), entry.get("min_n"), families, dims, budget, per_n))
    return specs


def _size_rules(ctx, entry: dict, table, index) -> tuple:
    """The entry's size-dependent values (``{key: SizeRule}``), and the entry without them.

    ``time_limit`` and ``hard_limit`` are size-dependent when written as a rule string or a
    ``{per_n = ...}`` table; a parameter in ``params`` when written as a ``{per_n = ...}`` table.
    """
    budget = {}
    rest = dict(entry)
    for key in ("time_limit", "hard_limit"):
        if isinstance(entry.get(key), (str, dict)):
            budget[key] = _size_rule(ctx, rest.pop(key), table, index, key, limit=True)
    params = entry.get("params")
    if isinstance(params, dict) and any(is_size_rule(v) for v in params.values()):
        rest["params"] = {}
        for name, value in params.items():
            if is_size_rule(value):
                budget[name] = _size_rule(ctx, value, table, index, f"params.{name}", limit=False)
            else:
                rest["params"][name] = value
    for name, values in entry.get("grid", {}).items() if isinstance(entry.get("grid"), dict) else ():
        if isinstance(values, list) and any(is_size_rule(v) for v in values):
            raise ctx.error("a grid takes fixed values; give a size-dependent value in params", table, index,
                            f"grid.{name}")
    return budget, rest


def _size_rule(ctx, value, table, index, key, *, limit: bool):
    try:
        return parse_size_rule(value, limit=limit)
    except ValueError as exc:
        raise ctx.error(str(exc), table, index, key) from None


def _check_size_rules(ctx, kind, name, params, budget, time_limit, hard_limit, table, index) -> None:
    """Every size-dependent value at the sizes that matter: positive limits, parameters the solver takes."""
    from qubo_bench.sandbox.factory import build_component

    sizes = sorted({n for rule in budget.values() for n in rule.sample_sizes()})
    for n in sizes:
        resolved = resolve_budget(budget, params, time_limit, hard_limit, n)
        for key in ("time_limit", "hard_limit"):
            if key in budget and not resolved[key] > 0:
                raise ctx.error(f"{budget[key].describe()} gives {resolved[key]!r} s at n = {n}: a limit must be "
                                "positive (clip it with lo)", table, index, key)
        if resolved["hard_limit"] < resolved["time_limit"]:
            raise ctx.error(f"hard_limit {resolved['hard_limit']:g} is below time_limit {resolved['time_limit']:g} "
                            f"at n = {n}", table, index, "hard_limit" if "hard_limit" in budget else "time_limit")
        try:
            build_component(kind, name, resolved["params"])
        except (InputError, ValueError, TypeError) as exc:
            bad = next((k for k in budget if k not in ("time_limit", "hard_limit")), None)
            raise ctx.error(f"at n = {n}: {exc}", table, index, f"params.{bad}" if bad else "params") from None


def _check_family_filters(ctx, data: dict, instances: list) -> None:
    """A ``families`` filter naming no family of the campaign would skip everything: refuse it."""
    present = {spec.family for spec in instances}
    for table in ("solvers", "orienters"):
        for index, entry in enumerate(data.get(table, [])):
            unknown = [f for f in entry.get("families", ()) if f not in present]
            if unknown:
                raise ctx.error(f"family {unknown[0]!r} is not among this campaign's instances "
                                f"({', '.join(sorted(present))}); every run would be skipped", table, index, "families")


def parse_campaign(text: str, *, path: str = "<campaign>", base_dir: str | None = None) -> Campaign:
    """Parse and validate campaign TOML ``text``.

    Parameters
    ----------
    text : str
        The TOML document.
    path : str
        Shown in error messages.
    base_dir : str, optional
        Directory that relative file paths and globs are resolved against (default: cwd).

    Raises
    ------
    InputError
        Syntax errors, unknown keys, wrong types, unknown solvers, families or parameters.
    """
    ctx = ErrorContext(path, text)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    base_dir = base_dir or os.getcwd()
    for key, value in data.items():
        if key not in _TOP_KEYS:
            raise ctx.error(f"unknown top-level key {key!r} (allowed: {', '.join(sorted(_TOP_KEYS))})", key=key)
        if not isinstance(value, _TOP_KEYS[key]):
            shape = "a table [" + key + "]" if _TOP_KEYS[key] is dict else "an array of tables [[" + key + "]]"
            raise ctx.error(f"must be {shape}", key=key)
    settings = data.get("campaign", {})
    _check_table(ctx, settings, _CAMPAIGN_KEYS, "campaign", None)
    assembly = data.get("assembly", {})
    _check_table(ctx, assembly, _ASSEMBLY_KEYS, "assembly", None)
    defaults = {
        "seeds": _seeds(ctx, settings, (0,), "campaign", None),
        "time_limit": float(settings.get("time_limit", 10.0)),
        "hard_limit": settings.get("hard_limit"),
    }
    if not data.get("instances"):
        raise ctx.error("the campaign lists no [[instances]]")
    if not data.get("solvers") and not data.get("orienters"):
        raise ctx.error("the campaign lists no [[solvers]] or [[orienters]]")
    if assembly:
        from qubo_bench.energy_model import check_assembly_options

        try:
            check_assembly_options(assembly.get("method", "boundary"), assembly.get("eps", 1e-3), assembly.get("order"))
        except InputError as exc:
            bad = "method" if "method" in str(exc) else "order" if "order" in str(exc) else "eps"
            raise ctx.error(str(exc), "assembly", None, bad) from None
    instances = _parse_instances(ctx, data["instances"], base_dir)
    solvers = _parse_solvers(ctx, data.get("solvers", []), "solvers", defaults)
    solvers += _parse_solvers(ctx, data.get("orienters", []), "orienters", defaults)
    _check_family_filters(ctx, data, instances)
    labels = [s.label for s in solvers]
    duplicates = sorted({label for label in labels if labels.count(label) > 1})
    if duplicates:
        raise ctx.error(f"solver labels must be unique; repeated: {', '.join(duplicates)}")
    references = settings.get("references")
    if references is not None:
        names = {s.name for s in solvers} | set(labels)
        for ref in references:
            if ref not in names:
                raise ctx.error(f"reference {ref!r} is not a solver of this campaign", "campaign", None, "references")
        references = tuple(references)
    name = settings.get("name") or os.path.splitext(os.path.basename(path))[0]
    reference_values, reference_rows = None, ()
    if settings.get("reference_values") is not None:
        from qubo_bench.campaign.reference_values import read_reference_csv

        reference_values = os.path.join(base_dir, settings["reference_values"])
        try:
            reference_rows = tuple(read_reference_csv(reference_values))
        except InputError as exc:
            raise ctx.error(str(exc), "campaign", None, "reference_values") from None
    return Campaign(name, instances, solvers, dict(assembly), references, settings.get("warmup", True), path,
                    settings.get("setup_limit"), reference_values, reference_rows)


def load_campaign(path: str | None = None) -> Campaign:
    """Read and validate the campaign file ``path`` (the embedded default when None)."""
    if path is None:
        text = resources.files("qubo_bench.campaign").joinpath("default.toml").read_text(encoding="utf-8")
        return parse_campaign(text, path="default.toml", base_dir=os.getcwd())
    from qubo_bench.paths import read_text_file

    text = read_text_file(path, "campaign file")
    return parse_campaign(text, path=path, base_dir=os.path.dirname(os.path.abspath(path)))
