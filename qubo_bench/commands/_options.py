"""Command-line values shared by the commands: ``--param K=V``, seconds, and the argparse types of
``--seed`` and ``--time-limit``.

A bad ``--seed`` or ``--time-limit`` given to an option of type :func:`solver_seed`,
:func:`instance_seed` or :func:`seconds` is refused while the command line is parsed, in argparse's
one line naming the option (``argument --seed: must be an integer in [0, 2**32), got -1``), before
any file is read. (A module of ``commands/`` whose name starts with an underscore is not a command.)
"""

from __future__ import annotations

import argparse
import ast
import math

from qubo_bench.campaign.spec import INSTANCE_SEED_BOUND, SOLVER_SEED_BOUND  # light: no solver is imported
from qubo_bench.errors import InputError

__all__ = ["parse_value", "parse_params", "positive_seconds", "solver_seed", "instance_seed", "seconds"]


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




def _seed(text: str, bound: int, bound_text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {bound_text}), got {text!r}") from None
    if not 0 <= value < bound:
        raise argparse.ArgumentTypeError(f"must be an integer in [0, {bound_text}), got {text}")
    return value


def solver_seed(text: str) -> int:
    """A seed for solvers and other random choices: an integer in [0, 2**32)."""
    return _seed(text, SOLVER_SEED_BOUND, "2**32")


def instance_seed(text: str) -> int:
    """A generator's seed: an integer in [0, 2**63)."""
    return _seed(text, INSTANCE_SEED_BOUND, "2**63")


def seconds(text: str) -> float:
    """A time limit: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value
