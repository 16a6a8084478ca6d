"""Validation of solver parameters and solve arguments, with one clear message per mistake.

The one home of these checks, for the built-in solvers and for plugins alike. A plugin gets them
without writing any: :class:`solvers.Solver` (through :class:`solvers.component.Component`) checks
every parameter given to ``__init__`` against its **type hint** before ``__init__`` runs, and
against a :class:`Range` attached with ``typing.Annotated``::

    from typing import Annotated

    from solvers import Solver
    from solvers.params import Range

    class GreedyFlip(Solver):
        name = "greedy-flip"

        def __init__(self, *, restarts: Annotated[int, Range(minimum=1)] = 10,
                     temperature: Annotated[float, Range(positive=True)] = 1.0,
                     polish: bool = True, schedule: Literal["linear", "geometric"] = "linear",
                     max_flips: int | None = None):
            ...

Then ``GreedyFlip(restarts="abc")``, ``restarts=-3``, ``restarts=True`` and
``restarts=99999999999999999999`` are refused with one line naming the parameter
(``greedy-flip: parameter restarts must be ≥ 1, got -3``), an integral float (``3.0``) becomes
``3``, and ``None`` passes only where the hint allows it (``int | None``). Hints understood:
``int``, ``float``, ``bool``, ``str``, ``Literal[...]``, ``X | None`` of those, and
``Annotated[X, Range(...)]``; any other hint is not checked. The functions below
(:func:`check_int`, :func:`check_float`, ...) are the same checks, for ``__init__`` bodies that
need more (a bound that depends on another parameter).
"""

from __future__ import annotations

import math
import numbers
import typing
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ParameterError",
    "Range",
    "check_hinted",
    "parameter_hints",
    "check_int",
    "check_float",
    "check_bool",
    "check_choice",
    "check_time_limit",
    "resolve_seed",
    "SEED_BOUND",
    "INT_BOUND",
]

#: Seeds are integers in [0, SEED_BOUND): what neal, tabu and CP-SAT all accept.
SEED_BOUND = 2**32


class ParameterError(ValueError, TypeError):
    """A solver parameter that does not exist or has a bad value.

    Both a ``ValueError`` (the CLI prints it as one line) and a ``TypeError`` (what Python raises
    for an unexpected keyword).
    """


#: Largest count a compiled sampler takes (a C ``int``): the default upper bound of :func:`check_int`.
INT_BOUND = 2**31 - 1


def check_int(owner: str, name: str, value, *, minimum: int | None = None, maximum: int | None = INT_BOUND,
              allow_none: bool = False):
    """``value`` as an int (bools refused), in [``minimum``, ``maximum``]; None passes if allowed.

    The default ``maximum`` is a C ``int`` (what neal, tabu and CP-SAT take), so a huge value
    is refused with the parameter's name instead of failing inside the sampler.
    """
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(f"{owner}: parameter {name} must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ParameterError(f"{owner}: parameter {name} must be ≥ {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ParameterError(f"{owner}: parameter {name} must be ≤ {maximum}, got {value}")
    return value


def check_float(owner: str, name: str, value, *, minimum: float | None = None, positive: bool = False,
                allow_none: bool = False):
    """``value`` as a finite float, ≥ ``minimum`` (or > 0 if ``positive``); None passes if allowed."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{owner}: parameter {name} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{owner}: parameter {name} must be finite, got {value!r}")
    if positive and value <= 0:
        raise ParameterError(f"{owner}: parameter {name} must be > 0, got {value!r}")
    if minimum is not None and value < minimum:
        raise ParameterError(f"{owner}: parameter {name} must be ≥ {minimum}, got {value!r}")
    return value


def check_bool(owner: str, name: str, value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterError(f"{owner}: parameter {name} must be true or false, got {value!r}")


def check_choice(owner: str, name: str, value, choices):
    if value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ParameterError(f"{owner}: parameter {name} must be one of {listed}, got {value!r}")
    return value


def check_time_limit(time_limit) -> float | None:
    """None (no limit) or a positive number of seconds."""
    if time_limit is None:
        return None
    if isinstance(time_limit, bool) or not isinstance(time_limit, numbers.Real):
        raise ParameterError(f"time_limit must be a number of seconds, got {time_limit!r}")
    time_limit = float(time_limit)
    if not time_limit > 0 or math.isnan(time_limit):
        raise ParameterError(f"time_limit must be > 0 seconds, got {time_limit!r}")
    return time_limit


def resolve_seed(seed) -> int:
    """The seed to use: ``seed`` checked to lie in [0, 2³²), or a fresh one drawn from the OS."""
    if seed is None:
        return int(np.random.SeedSequence().entropy % SEED_BOUND)
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise ParameterError(f"seed must be an integer in [0, 2**32), got {seed!r}")
    seed = int(seed)
    if not 0 <= seed < SEED_BOUND:
        raise ParameterError(f"seed must be an integer in [0, 2**32), got {seed}")
    return seed


@dataclass(frozen=True)
class Range:
    """Bounds of a numeric parameter, attached to its hint: ``Annotated[int, Range(minimum=1)]``.

    Parameters
    ----------
    minimum, maximum : number, optional
        Inclusive bounds (an ``int`` parameter's ``maximum`` defaults to :data:`INT_BOUND`).
    positive : bool
        The value must be > 0 (floats).
    """

    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False


def parameter_hints(init) -> dict:
    """``{name: hint}`` of ``init``'s parameters, with ``Annotated`` extras kept; {} if they do not resolve."""
    try:
        hints = typing.get_type_hints(init, include_extras=True)
    except Exception:  # a hint naming something that is not importable here: leave it unchecked
        return {}
    hints.pop("return", None)
    return hints


def _split(hint):
    """(base hint, Range or None, None allowed)."""
    bounds = None
    if typing.get_origin(hint) is typing.Annotated:
        base, *extras = typing.get_args(hint)
        bounds = next((e for e in extras if isinstance(e, Range)), None)
        hint = base
    allow_none = False
    args = typing.get_args(hint)
    if args and type(None) in args and typing.get_origin(hint) is not typing.Literal:
        rest = [a for a in args if a is not type(None)]
        allow_none = True
        hint = rest[0] if len(rest) == 1 else None
        if typing.get_origin(hint) is typing.Annotated:
            inner, inner_bounds, _ = _split(hint)
            hint, bounds = inner, bounds or inner_bounds
    return hint, bounds, allow_none


def check_hinted(owner: str, name: str, value, hint):
    """``value`` checked (and normalised) against the type ``hint`` of parameter ``name``.

    See the module docstring for the hints understood; others pass ``value`` through unchanged.
    """
    base, bounds, allow_none = _split(hint)
    if value is None and allow_none:
        return None
    bounds = bounds or Range()
    if base is bool:
        return check_bool(owner, name, value)
    if base is int:
        maximum = INT_BOUND if bounds.maximum is None else bounds.maximum
        minimum = 1 if bounds.positive and bounds.minimum is None else bounds.minimum
        return check_int(owner, name, value, minimum=minimum, maximum=maximum)
    if base is float:
        value = check_float(owner, name, value, minimum=bounds.minimum, positive=bounds.positive)
        if bounds.maximum is not None and value > bounds.maximum:
            raise ParameterError(f"{owner}: parameter {name} must be ≤ {bounds.maximum}, got {value!r}")
        return value
    if base is str:
        if not isinstance(value, str):
            raise ParameterError(f"{owner}: parameter {name} must be a string, got {value!r}")
        return value
    if typing.get_origin(base) is typing.Literal:
        return check_choice(owner, name, value, typing.get_args(base))
    return value
