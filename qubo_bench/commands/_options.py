"""Value types of the options several commands share (``--seed``, ``--time-limit``), for argparse.

A bad value is refused while the command line is parsed, in argparse's one line naming the option
(``argument --seed: must be an integer in [0, 2**32), got -1``), before any file is read.
"""

from __future__ import annotations

import argparse
import math

__all__ = ["solver_seed", "instance_seed", "seconds"]

#: Solver seeds: what neal, tabu and CP-SAT accept (``solvers._params.SEED_BOUND``, repeated here
#: so that parsing imports no solver; tests/test_hostile_inputs.py checks the two agree).
SOLVER_SEED_BOUND = 2**32
#: Instance seeds: stored as SQLite integers (``campaign.spec.INSTANCE_SEED_BOUND``).
INSTANCE_SEED_BOUND = 2**63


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
