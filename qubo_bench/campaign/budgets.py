"""Budgets that depend on the size: a solver entry's limits and work parameters as a function of n.

A ``[[solvers]]`` entry may give ``time_limit``, ``hard_limit`` or any of its ``params`` as a value
of the instance's number of variables n instead of a number (docs/campaigns.md, "Budgets that
depend on n")::

    time_limit = { per_n = "2e-3 * n", lo = 2, hi = 20 }      # a rule, clipped to [lo, hi]
    time_limit = "2e-3 * n"                                   # the same, unclipped
    params = { num_sweeps = { per_n = { 100 = 1000, 1000 = 300, 10000 = 30 } } }   # a table

A **rule** is a sum of terms ``c``, ``c * n``, ``c * n^p`` (``**`` too) with plain decimal
numbers: no names but ``n``, no function calls, nothing evaluated as Python. A **table** maps sizes
to values; an instance takes the value of the tabulated size nearest to its n on a log scale (the
smaller size on a tie), so a table written for target sizes fits instances that land near them.
``lo`` and ``hi`` clip either. A work parameter comes out as an integer when its table values, or
its rule's bounds, are all integers (a rule needs at least one bound for that); limits are seconds,
always floats.

:class:`SizeRule` is the parsed value; :func:`parse_size_rule` reads one from the TOML value and
raises ``ValueError`` with the reason (the schema adds the file, line and key). The planner
(:mod:`qubo_bench.campaign.plan`) resolves every rule of an entry at each instance's n, and the
resolved values are what the run keys and the stored rows hold.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

__all__ = ["SizeRule", "parse_size_rule", "is_size_rule", "SAMPLE_SIZES"]

_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_SIGNED = r"[-+]?" + _NUMBER
#: One term: ``c``, ``c * n``, ``c * n^p``, ``n``, ``n^p`` (``**`` for ``^`` too).
_TERM = re.compile(r"\s*(?:(?P<power_coef>" + _NUMBER + r")\s*\*\s*)?n(?:\s*(?:\^|\*\*)\s*(?P<exponent>" + _SIGNED
                   + r"))?\s*|\s*(?P<constant>" + _NUMBER + r")\s*")
_TABLE_KEYS = {"per_n", "lo", "hi"}
#: Sizes at which the schema checks an entry's rules (with its table's sizes): every value a rule
#: takes between them lies between its values there, or is clipped.
SAMPLE_SIZES = (1, 10, 100, 1_000, 10_000, 100_000, 1_000_000)


@dataclass(frozen=True)
class SizeRule:
    """A value as a function of n: a rule or a table, clipped to [lo, hi].

    Attributes
    ----------
    terms : tuple of (float, float) or None
        ``(c, p)`` pairs of the rule Σ c·n^p (a constant is p = 0); None for a table.
    table : tuple of (int, float) or None
        ``(size, value)`` pairs, sizes ascending; None for a rule.
    lo, hi : float or None
        Clipping bounds.
    integer : bool
        The value is rounded to the nearest integer.
    text : str
        The rule as written (``"2e-3 * n"``), or the table as ``{100 = 2, 1000 = 5}``, for messages.
    """

    terms: tuple | None
    table: tuple | None
    lo: float | None
    hi: float | None
    integer: bool
    text: str

    def at(self, n: int):
        """The value at ``n`` variables (an int when :attr:`integer`)."""
        if self.table is not None:
            log_n = math.log(max(n, 1))
            # Nearest on a log scale; ties go to the smaller size (the table is sorted ascending).
            value = min(self.table, key=lambda entry: abs(math.log(entry[0]) - log_n))[1]
        else:
            value = sum(c * float(n) ** p for c, p in self.terms)
        if self.lo is not None:
            value = max(value, self.lo)
        if self.hi is not None:
            value = min(value, self.hi)
        if not math.isfinite(value):
            raise ValueError(f"{self.text} is not finite at n = {n}")
        return int(round(value)) if self.integer else float(value)

    def sample_sizes(self) -> tuple:
        """The sizes at which a campaign file's entry is checked: its table's sizes, or :data:`SAMPLE_SIZES`."""
        return tuple(size for size, _ in self.table) if self.table is not None else SAMPLE_SIZES

    def describe(self) -> str:
        """``2e-3 * n in [2, 20]``: the rule and its clipping, for READMEs and messages."""
        bounds = ""
        if self.lo is not None or self.hi is not None:
            bounds = f" in [{_plain(self.lo) if self.lo is not None else '-inf'}, " \
                     f"{_plain(self.hi) if self.hi is not None else 'inf'}]"
        return self.text + bounds


def _plain(value) -> str:
    return f"{value:g}"


def is_size_rule(value) -> bool:
    """Whether a TOML value is written as a size-dependent value (a table with ``per_n``)."""
    return isinstance(value, dict) and "per_n" in value


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {value!r}")
    return value


def _parse_rule(text: str) -> tuple:
    terms = []
    position = 0
    while True:
        match = _TERM.match(text, position)
        if match is None or match.end() == position:
            raise ValueError(f"cannot read the rule {text!r} at {text[position:]!r}: a rule is a sum of terms "
                             "c, c * n or c * n^p with plain numbers (e.g. \"2e-3 * n\", \"30 + 4e-3 * n\")")
        if match.group("constant") is not None:
            terms.append((float(match.group("constant")), 0.0))
        else:
            coefficient = float(match.group("power_coef")) if match.group("power_coef") else 1.0
            exponent = float(match.group("exponent")) if match.group("exponent") else 1.0
            terms.append((coefficient, exponent))
        position = match.end()
        if position == len(text):
            return tuple(terms)
        if text[position] != "+":
            raise ValueError(f"cannot read the rule {text!r} at {text[position:]!r}: terms are joined by '+'")
        position += 1


def _parse_table(table: dict) -> tuple:
    if not table:
        raise ValueError("the table of n -> value is empty")
    entries = []
    for key, value in table.items():
        if not (isinstance(key, str) and key.isdigit() and int(key) >= 1):
            raise ValueError(f"table sizes must be positive integers (n), got {key!r}")
        entries.append((int(key), _number(value, f"the value at n = {key}")))
    return tuple(sorted(entries))


def parse_size_rule(value, *, limit: bool) -> SizeRule:
    """Read a size-dependent value from its TOML form.

    Parameters
    ----------
    value : str or dict
        A rule string (``"2e-3 * n"``), or a table ``{per_n = RULE or {N = VALUE, ...}, lo = ..., hi = ...}``.
    limit : bool
        A time or hard limit (a float of seconds, never rounded) rather than a work parameter.

    Raises
    ------
    ValueError
        A rule outside the grammar, a bad table, unknown keys, non-numeric or crossed bounds.
    """
    if isinstance(value, str):
        value = {"per_n": value}
    if not is_size_rule(value):
        raise ValueError(f"a size-dependent value is a rule string or a table with per_n, got {value!r}")
    unknown = sorted(set(value) - _TABLE_KEYS)
    if unknown:
        raise ValueError(f"unknown key {unknown[0]!r} in a size-dependent value (allowed: hi, lo, per_n)")
    lo = _number(value["lo"], "lo") if "lo" in value else None
    hi = _number(value["hi"], "hi") if "hi" in value else None
    if lo is not None and hi is not None and lo > hi:
        raise ValueError(f"lo = {lo} is above hi = {hi}")
    given = value["per_n"]
    if isinstance(given, str):
        terms, table = _parse_rule(given), None
        text = given.strip()
        bounds = [b for b in (value.get("lo"), value.get("hi")) if b is not None]
        integer = bool(bounds) and all(isinstance(b, int) for b in bounds)
    elif isinstance(given, dict):
        terms, table = None, _parse_table(given)
        text = "{" + ", ".join(f"{size} = {_plain(v)}" for size, v in table) + "}"
        integer = all(isinstance(v, int) for v in given.values())
    else:
        raise ValueError(f"per_n must be a rule string or a table of n -> value, got {given!r}")
    return SizeRule(terms, table, lo, hi, integer and not limit, text)
