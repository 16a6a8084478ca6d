"""Reference optima from outside the store: a CSV of published best-knowns, matched to a campaign's instances.

The CSV (named by a campaign's ``reference_values``) has a header and one line per value:

==========  =========================================================================
column      meaning
==========  =========================================================================
instance    the instance's label in the campaign (``bqp250.txt#3``, ``nonmanifold3d-n1000-s0.npz``)
key         or its content key (the ``instance_key`` of the store, 64 hex digits)
value       the reference energy
source      where it comes from (a paper, a library, a URL): shown in the report
proven      whether the value is a proven optimum: yes/no, true/false or 1/0
sense       optional: ``min`` (default) when ``value`` is qubo-bench's energy E(s), ``max`` when
            it is the maximised objective xᵀWx of an OR-Library or MQLib QUBO file (whose reader
            gives E = −xᵀWx exactly), so published OR-Library values can be used as printed
==========  =========================================================================

Every line needs ``instance`` or ``key``. The values matched to the instances of a campaign are
stored with the runs (:mod:`qubo_bench.results.reference_values`); scoring takes the best of them
and the store's own energies (:func:`qubo_bench.scoring.reference_optima`).
"""

from __future__ import annotations

import csv
import math
import os

from qubo_bench.errors import InputError

__all__ = ["read_reference_csv", "match_reference_values"]

_TRUE = {"yes", "true", "1"}
_FALSE = {"no", "false", "0", ""}


def read_reference_csv(path) -> list:
    """The rows of a reference-values CSV as dicts ``instance``, ``key``, ``value`` (an energy E), ``source``, ``proven``.

    Raises
    ------
    InputError
        A missing file, a missing column, or a bad line (naming the file and line).
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such reference-values file")
    try:
        with open(path, encoding="utf-8", newline="") as handle:
            reader = csv.DictReader(handle)
            header = reader.fieldnames or []
            for column in ("value", "source", "proven"):
                if column not in header:
                    raise InputError(f"{path}: the reference-values CSV has no {column!r} column "
                                     f"(columns: instance or key, value, source, proven, optional sense)")
            if "instance" not in header and "key" not in header:
                raise InputError(f"{path}: the reference-values CSV needs an 'instance' or a 'key' column")
            rows = [_parse_row(path, line, row) for line, row in enumerate(reader, start=2)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{path}: unreadable reference-values file ({exc})") from None
    return rows


def _parse_row(path, line: int, row: dict) -> dict:
    where = f"{path}:{line}"
    instance, key = (row.get("instance") or "").strip(), (row.get("key") or "").strip()
    if not instance and not key:
        raise InputError(f"{where}: needs an instance name or a key")
    try:
        value = float(row["value"])
    except (TypeError, ValueError):
        raise InputError(f"{where}: value {row.get('value')!r} is not a number") from None
    if not math.isfinite(value):
        raise InputError(f"{where}: value {row.get('value')!r} is not finite")
    proven = (row.get("proven") or "").strip().lower()
    if proven not in _TRUE | _FALSE:
        raise InputError(f"{where}: proven must be yes/no, true/false or 1/0, got {row.get('proven')!r}")
    sense = (row.get("sense") or "min").strip().lower()
    if sense not in ("min", "max"):
        raise InputError(f"{where}: sense must be min or max, got {row.get('sense')!r}")
    return {"instance": instance or None, "key": key or None, "value": value if sense == "min" else -value,
            "source": (row.get("source") or "").strip(), "proven": proven in _TRUE}


def match_reference_values(rows, instances: dict, *, file: str = "") -> dict:
    """The reference value of each instance that a row names.

    Parameters
    ----------
    rows : list of dict
        :func:`read_reference_csv` rows.
    instances : dict
        ``instance_key -> record`` with ``label``.
    file : str
        The CSV's path, recorded with each value.

    Returns
    -------
    dict
        ``instance_key -> {"value", "source", "proven", "file"}``; where several rows name one
        instance the lowest value wins (proven when a proven row gives it).
    """
    by_label = {}
    for key, record in instances.items():
        by_label.setdefault(record.get("label"), []).append(key)
    matched = {}
    for row in rows:
        keys = [row["key"]] if row["key"] in instances else []
        keys += by_label.get(row["instance"], []) if row["instance"] is not None else []
        for key in keys:
            old = matched.get(key)
            if old is None or row["value"] < old["value"] or (row["value"] == old["value"] and row["proven"]):
                matched[key] = {"value": row["value"], "source": row["source"], "proven": row["proven"], "file": file}
    return matched
