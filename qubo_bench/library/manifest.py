"""A built library's manifest: ``manifest.json`` (everything) and ``manifest.csv`` (one line per instance).

Both are written from the same records, with keys in a fixed order, floats at full precision
(``repr``) and no timestamps, so the same library gives the same bytes. The columns are listed in
:data:`MANIFEST_COLUMNS` and documented in docs/library.md; each file of an instance appears as
``FORMAT_file``, ``FORMAT_bytes`` and ``FORMAT_sha256`` columns in the CSV and under ``files`` in the
JSON, and the JSON also holds the best-known spins (``best_spins``, ``+``/``-`` per variable).
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os

from qubo_bench.errors import InputError
from qubo_bench.values import csv_cell, json_safe

__all__ = ["MANIFEST_COLUMNS", "BEST_KNOWN_KEYS", "MANIFEST_JSON", "MANIFEST_CSV", "file_sha256", "write_manifest",
           "read_manifest", "verify_library"]

MANIFEST_JSON = "manifest.json"
MANIFEST_CSV = "manifest.csv"

#: What a library update may change: the best-known solution, its provenance, its bound and status.
BEST_KNOWN_KEYS = (
    "best_energy", "best_solver", "best_source", "best_run", "best_campaign", "best_wall_time",
    "best_time_to_target", "lower_bound", "bound_source", "certified_gap", "optimality",
    "argmin_differs_from_truth", "best_accuracy",
)

#: Per-instance columns of manifest.csv (before the files' columns), in order.
MANIFEST_COLUMNS = (
    "name", "family", "tier", "n", "nonzero_couplings", "generator", "params", "seed", "assembly",
    "library", "library_version", "qubo_bench_version", "instance_key", "problem_key", "energy_scale",
    "truth_energy", *BEST_KNOWN_KEYS,
)


def file_sha256(path, *, chunk: int = 2**22) -> str:
    """SHA-256 of a file's bytes, read in chunks (library files reach gigabytes)."""
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(chunk), b""):
            digest.update(block)
    return digest.hexdigest()


def _atomic_write(path, text: str) -> None:
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8", newline="") as handle:
        handle.write(text)
    os.replace(tmp, path)


def _csv_text(manifest: dict) -> str:
    formats = manifest["formats"]
    columns = list(MANIFEST_COLUMNS) + [f"{fmt}_{part}" for fmt in formats for part in ("file", "bytes", "sha256")]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for record in manifest["instances"]:
        row = dict(record)
        for fmt in formats:
            entry = record["files"][fmt]
            row.update({f"{fmt}_file": entry["file"], f"{fmt}_bytes": entry["bytes"], f"{fmt}_sha256": entry["sha256"]})
        writer.writerow([csv_cell(row.get(column)) for column in columns])
    return buffer.getvalue()


def write_manifest(directory, manifest: dict) -> None:
    """Write ``manifest.json`` and ``manifest.csv`` into ``directory`` (each replaced atomically).

    Parameters
    ----------
    manifest : dict
        ``library``, ``library_version``, ``description``, ``qubo_bench_version``, ``assembly``,
        ``formats`` (list), ``instances`` (list of records with :data:`MANIFEST_COLUMNS`, ``files``
        and ``best_spins``).
    """
    text = json.dumps(json_safe(manifest), indent=1, allow_nan=False, ensure_ascii=False) + "\n"
    _atomic_write(os.path.join(directory, MANIFEST_JSON), text)
    _atomic_write(os.path.join(directory, MANIFEST_CSV), _csv_text(manifest))


def read_manifest(directory) -> dict:
    """The manifest of a built library (``DIR/manifest.json``); one error line when it is missing or broken."""
    path = os.path.join(os.fspath(directory), MANIFEST_JSON)
    if not os.path.isdir(directory):
        raise InputError(f"{directory}: no such library directory")
    if not os.path.isfile(path):
        raise InputError(f"{directory}: no {MANIFEST_JSON} (not a built library; see qubo-bench library build)")
    try:
        with open(path, encoding="utf-8") as handle:
            manifest = json.load(handle)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: unreadable manifest ({exc})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("instances"), list):
        raise InputError(f"{path}: not a library manifest (no 'instances' list)")
    return manifest


def verify_library(directory) -> list:
    """Check every file of a built library against its manifest.

    Returns
    -------
    list of str
        One line per failure (a missing file, a different size, a different SHA-256); empty when
        every file is intact.
    """
    manifest = read_manifest(directory)
    failures = []
    for record in manifest["instances"]:
        for fmt, entry in sorted((record.get("files") or {}).items()):
            path = os.path.join(directory, entry["file"])
            if not os.path.isfile(path):
                failures.append(f"{entry['file']}: missing ({record['name']}, {fmt})")
                continue
            size = os.path.getsize(path)
            if size != entry["bytes"]:
                failures.append(f"{entry['file']}: {size} bytes, the manifest says {entry['bytes']}")
                continue
            digest = file_sha256(path)
            if digest != entry["sha256"]:
                failures.append(f"{entry['file']}: sha256 {digest}, the manifest says {entry['sha256']}")
    return failures
