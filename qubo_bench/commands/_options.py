"""Command-line values shared by the commands that take a solver: ``--param K=V`` and seconds.

(A module of ``commands/`` whose name starts with an underscore is not a command.)
"""

from __future__ import annotations

import ast
import math

from qubo_bench.errors import InputError

__all__ = ["parse_value", "parse_params", "positive_seconds"]


def parse_value(text: str):
    """A parameter value from the command line: bool, None, int, float, tuple (a,b) or string."""
    lowered = text.strip().lower()
    if lowered in ("true", "yes"):
        return True
    if lowered in ("false", "no"):
        return False
    if lowered in ("none", "null"):
        return None
    if "," in text and not text.strip().startswith(("[", "(")):
        return tuple(parse_value(part) for part in text.split(","))
    try:
        value = ast.literal_eval(text.strip())
    except (ValueError, SyntaxError):
        return text
    if isinstance(value, list):
        return tuple(value)
    return value


def parse_params(items) -> dict:
    """``["k=v", ...]`` to a dict; a malformed item raises :class:`InputError`."""
    params = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise InputError(f"malformed parameter {item!r}: expected NAME=VALUE, e.g. --param num_reads=100")
        if key in params:
            raise InputError(f"parameter {key!r} given twice")
        params[key] = parse_value(value)
    return params


def positive_seconds(flag: str, value):
    """``value`` unchanged when it is None or a finite number of seconds > 0, else an InputError naming ``flag``."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"{flag} must be a positive number of seconds, got {value!r}")
    return value
