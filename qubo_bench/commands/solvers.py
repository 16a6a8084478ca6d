"""``qubo-bench solvers``: list the registered solvers and orienters, their parameters and availability."""

from __future__ import annotations

import json

NAME = "solvers"
HELP = "list the solvers (built-in and plugins) and orienters, their parameters and whether each is available"


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object per solver (a JSON list)")


def _plain(parameters: dict) -> dict:
    return {k: (v if isinstance(v, (int, float, str, bool, type(None))) else repr(v)) for k, v in parameters.items()}


def _entries() -> list[dict]:
    from qubo_bench.orienters import ORIENTERS, available_orienters
    from solvers.registry import list_solvers

    rows = []
    for entry in list_solvers():
        rows.append({
            "kind": "solver",
            "name": entry.name,
            "origin": entry.origin,
            "target": entry.target,
            "available": entry.available,
            "reason": entry.reason,
            "exact": bool(getattr(entry.solver_class, "exact", False)),
            "parameters": _plain(entry.parameters),
        })
    for name, (available, reason) in available_orienters().items():
        rows.append({"kind": "orienter", "name": name, "origin": "built-in orienter",
                     "target": f"{ORIENTERS[name].__module__}:{ORIENTERS[name].__name__}", "available": available,
                     "reason": reason, "exact": False, "parameters": _plain(ORIENTERS[name].parameter_defaults())})
    return rows


def main(args) -> int:
    rows = _entries()
    if args.json:
        print(json.dumps(rows))
        return 0
    width = max(len(row["name"]) for row in rows)
    for row in rows:
        status = "available" if row["available"] else f"unavailable: {row['reason']}"
        kind = ", exact" if row["exact"] else ""
        print(f"{row['name']:<{width}}  {row['origin']}{kind}  [{status}]")
        if row["parameters"]:
            params = ", ".join(f"{k}={v}" for k, v in row["parameters"].items())
            print(f"{'':<{width}}    {params}")
    return 0
