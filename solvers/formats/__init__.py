"""Problem files, one module per format: OR-Library ``bqp`` (:mod:`.orlib`), MQLib/rudy edge lists
(:mod:`.mqlib`), qbsolv's plain QUBO text (:mod:`.qubo_plain`), dimod BQM files (:mod:`.bqm`) and the
energy ``.npz`` (:mod:`.energy_npz`); :mod:`.qubo_text` holds what the QUBO text formats share (the
QUBO ↔ Ising conversion, with its formulas, the constant comment and the parsing). Dispatch is
here: :func:`detect_format` tells the formats apart by content, :func:`read_problem` reads a file
by its format and :func:`write_problem` writes one.

Every reader returns an :class:`~solvers.problem.IsingProblem` (minimise
E(s) = sᵀQs + hᵀs + offset, s ∈ {−1, +1}ⁿ) and raises :class:`ProblemFileError` on a bad file;
every writer takes one.
"""

from __future__ import annotations

import zipfile
import zlib

import numpy as np

from solvers.formats.bqm import BQM_MAGIC, bqm_bytes, bqm_to_problem, problem_to_bqm, read_bqm, write_bqm
from solvers.formats.energy_npz import ENERGY_NPZ_KEYS, SPARSE_Q_KEYS, read_energy_npz, write_energy_npz
from solvers.formats.errors import ProblemFileError
from solvers.formats.mqlib import read_mqlib, write_mqlib
from solvers.formats.orlib import read_orlib, read_orlib_all, write_orlib
from solvers.formats.qubo_plain import read_qubo, write_qubo
from solvers.formats.qubo_text import ising_to_qubo, qubo_to_ising
from solvers.problem import IsingProblem

__all__ = [
    "ProblemFileError",
    "qubo_to_ising",
    "ising_to_qubo",
    "read_orlib",
    "read_orlib_all",
    "write_orlib",
    "read_mqlib",
    "write_mqlib",
    "read_qubo",
    "write_qubo",
    "read_bqm",
    "write_bqm",
    "problem_to_bqm",
    "bqm_bytes",
    "bqm_to_problem",
    "read_energy_npz",
    "write_energy_npz",
    "detect_format",
    "read_problem",
    "write_problem",
    "WRITE_FORMATS",
    "KEEPS_CONSTANT",
    "ENERGY_NPZ_KEYS",
    "SPARSE_Q_KEYS",
]

#: The reader of each format :func:`detect_format` names.
READERS = {"energy-npz": read_energy_npz, "bqm": read_bqm, "orlib": read_orlib, "mqlib": read_mqlib,
           "qubo": read_qubo}

#: The formats :func:`write_problem` writes (short names: ``npz`` is the energy ``.npz``).
WRITE_FORMATS = ("npz", "bqm", "orlib", "mqlib", "qubo")

#: Where each written format keeps the constant c of E(s) = c − xᵀWx: in the data, in a comment
#: line that the reader here gives back (other programs skip it), or nowhere.
KEEPS_CONSTANT = {"npz": "data", "bqm": "data", "mqlib": "comment", "qubo": "comment", "orlib": "nowhere"}


def detect_format(path) -> str | None:
    """Guess a problem file's format from its content.

    Returns
    -------
    {"energy-npz", "bqm", "orlib", "mqlib", "qubo"} or None
        None when the file is none of these (for example a mesh or a geometry instance ``.npz``).
    """
    with open(path, "rb") as stream:
        head = stream.read(4096)
    if head.startswith(BQM_MAGIC):
        return "bqm"
    if head.startswith(b"PK"):
        try:
            with np.load(path, allow_pickle=False) as archive:
                return "energy-npz" if "Q" in archive.files or "Q_data" in archive.files else None
        except (OSError, ValueError, zipfile.BadZipFile, zlib.error, EOFError):  # damaged: its reader says how
            return None
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        return None
    for line in text.splitlines():
        stripped = line.split("#", 1)[0].strip()
        if not stripped:
            continue
        tokens = stripped.split()
        if tokens[0] == "c":  # a .qubo comment line
            continue
        if tokens[:2] == ["p", "qubo"]:
            return "qubo"
        if not all(t.lstrip("+-").isdigit() for t in tokens):
            return None
        return {1: "orlib", 2: "mqlib"}.get(len(tokens))
    return None


def read_problem(path, kind: str | None = None, *, index: int | None = None) -> IsingProblem:
    """The problem in a problem file, read by its format.

    Parameters
    ----------
    path : path-like
    kind : str, optional
        A key of :data:`READERS`; by default :func:`detect_format`'s answer.
    index : int, optional
        The 1-based problem of an OR-Library file (see :func:`read_orlib`); other formats hold one.

    Raises
    ------
    ProblemFileError
        The file is none of the formats, or its format's reader refuses it.
    """
    kind = kind or detect_format(path)
    if kind not in READERS:
        raise ProblemFileError(f"{path}: not a problem file (energy .npz, dimod BQM, OR-Library, MQLib or .qubo)")
    return read_orlib(path, index=index) if kind == "orlib" else READERS[kind](path)


def write_problem(path, problem: IsingProblem, kind: str, *, comment: str | None = None) -> float | None:
    """Write ``problem`` to ``path`` in format ``kind`` (one of :data:`WRITE_FORMATS`).

    Returns
    -------
    float or None
        None where the file holds the constant in its data (npz, bqm); else c with
        E(s) = c − xᵀWx (mqlib, orlib) or E(s) = c + Σ P_ij x_i x_j (qubo), see :data:`KEEPS_CONSTANT`.
    """
    if kind == "npz":
        write_energy_npz(path, problem)
        return None
    if kind == "bqm":
        write_bqm(path, problem)
        return None
    if kind == "orlib":
        return write_orlib(path, [problem])[0]
    if kind == "mqlib":
        return write_mqlib(path, problem, comment=comment)
    if kind == "qubo":
        return write_qubo(path, problem, comment=comment)
    raise ValueError(f"unknown problem format {kind!r}; choose one of {', '.join(WRITE_FORMATS)}")
