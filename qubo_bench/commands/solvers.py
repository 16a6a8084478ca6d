"""``qubo-bench solvers``: list the registered solvers, their parameters and availability."""

from __future__ import annotations

import json

NAME = "solvers"
HELP = "list the solvers (built-in and plugins), their parameters and whether each is available"


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object per solver (a JSON list)")


def _entries() -> list[dict]:
    from solvers.registry import list_solvers

    rows = []
    for entry in list_solvers():
        rows.append({
            "name": entry.name,
            "origin": entry.origin,
            "target": entry.target,
            "available": entry.available,
            "reason": entry.reason,
            "exact": bool(getattr(entry.solver_class, "exact", False)),
            "parameters": {k: (v if isinstance(v, (int, float, str, bool, type(None))) else repr(v))
                           for k, v in entry.parameters.items()},
        })
    return rows


def run(args) -> int:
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
