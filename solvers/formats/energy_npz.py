"""The project's energy file (``.npz`` written by ``qubo-bench assemble``): a dense or sparse Q, h,
offset and any extra arrays (Λ, face_patch, ...)."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from pathlib import Path

import numpy as np
import scipy.sparse

from solvers.formats.errors import ProblemFileError
from solvers.memory import require_memory
from solvers.problem import IsingProblem

__all__ = ["read_energy_npz", "write_energy_npz", "ENERGY_NPZ_KEYS", "SPARSE_Q_KEYS", "COMPRESS_BELOW_BYTES"]

#: Keys of the project's energy file that :func:`read_energy_npz` turns into the problem.
ENERGY_NPZ_KEYS = ("Q", "h", "offset")

#: Keys of a sparse energy file's Q (CSR arrays) and its dropped-mass bound.
SPARSE_Q_KEYS = ("Q_data", "Q_indices", "Q_indptr", "Q_shape", "dropped_mass")
#: Old names of scalar extras, read under their new names (the absolute ε was stored as "eps" before 0.2).
LEGACY_KEYS = {"eps": "eps_abs"}

#: Files whose arrays exceed this many bytes are stored uncompressed: zlib runs at tens of
#: MB/s, so a 1 GB Q took minutes to deflate, for a small saving on float64 data.
COMPRESS_BELOW_BYTES = 16 * 2**20


def _extra_array(key, value):
    """An extra entry of the energy file as a plain array (dicts, and ``meta``, as JSON text)."""
    if isinstance(value, dict) or (key == "meta" and not isinstance(value, str)):
        return np.array(json.dumps(value, sort_keys=True, default=str))
    array = np.asarray(value)
    if array.dtype == object:
        raise ValueError(f"energy file entry {key!r} is not a plain array (dtype object)")
    return array


def _csr_arrays(prefix: str, matrix) -> dict:
    matrix = scipy.sparse.csr_matrix(matrix)
    return {f"{prefix}_data": matrix.data, f"{prefix}_indices": matrix.indices, f"{prefix}_indptr": matrix.indptr,
            f"{prefix}_shape": np.array(matrix.shape, dtype=np.int64)}


def write_energy_npz(path, problem: IsingProblem, **extra_arrays) -> None:
    """Write the project's energy file: ``Q``, ``h``, ``offset`` and any extra arrays.

    Parameters
    ----------
    path : path-like
        Written as given (``numpy.savez`` would append ``.npz`` to a bare name; this writer
        does not).
    problem : IsingProblem
        Dense: ``Q`` is stored as the full (n, n) float64 array, so every reader of the file
        (``numpy.load(path)["Q"]``) keeps working. Sparse: the CSR arrays ``Q_data``,
        ``Q_indices``, ``Q_indptr``, ``Q_shape`` and the scalar ``dropped_mass`` instead of ``Q``.
    **extra_arrays
        Stored under their names, e.g. ``Lambda`` (n, n), ``face_patch`` (F,), ``patch_flip``
        (F,), ``eps_abs``, ``eps_rel``, ``method`` (str), ``meta`` (dict, stored as JSON text).
        ``None`` values are skipped; a ``scipy.sparse`` matrix is stored as its CSR arrays
        ``<name>_data`` etc.

    Files up to :data:`COMPRESS_BELOW_BYTES` are zip-compressed, larger ones stored
    uncompressed (write and read at disk speed). The bytes depend only on the arrays (no
    timestamps), so writing the same problem twice gives the same file.
    """
    reserved = set(ENERGY_NPZ_KEYS) | set(SPARSE_Q_KEYS)
    clash = set(extra_arrays) & reserved
    if clash:
        raise ValueError(f"extra arrays may not be named {sorted(clash)}: those hold the problem")
    if problem.is_sparse:
        arrays = _csr_arrays("Q", problem.Q)
        arrays["dropped_mass"] = np.float64(problem.dropped_mass)
    else:
        arrays = {"Q": problem.Q}
    arrays.update(h=problem.h, offset=np.float64(problem.offset))
    for key, value in extra_arrays.items():
        if value is None:
            continue
        if scipy.sparse.issparse(value):
            arrays.update(_csr_arrays(key, value))
        else:
            arrays[key] = _extra_array(key, value)
    total = sum(np.asarray(a).nbytes for a in arrays.values())
    with open(path, "wb") as stream:
        _write_npz(stream, arrays, compress=total < COMPRESS_BELOW_BYTES)


#: The date of every zip entry: ``numpy.savez`` stamps entries with the current time, so the same
#: arrays written twice gave different bytes; a fixed date makes the file a function of its arrays.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _write_npz(stream, arrays: dict, *, compress: bool) -> None:
    """An ``.npz`` archive readable by ``numpy.load``, byte-identical for identical ``arrays``.

    Entries are written in the order of ``arrays``, each as ``<key>.npy`` with a fixed date and
    permissions (what ``numpy.savez`` writes, minus the timestamps).
    """
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with zipfile.ZipFile(stream, mode="w", compression=method, allowZip64=True) as archive:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_DATE)
            info.compress_type = method
            info.external_attr = 0o600 << 16
            with archive.open(info, mode="w", force_zip64=True) as entry:
                np.lib.format.write_array(entry, np.asanyarray(value), allow_pickle=False)


def _stored_shape(archive, key) -> tuple:
    """Shape of ``key`` in an open ``.npz``, read from its header without loading the data."""
    with archive.zip.open(f"{key}.npy") as stream:
        version = np.lib.format.read_magic(stream)
        read_header = {(1, 0): np.lib.format.read_array_header_1_0}.get(version, np.lib.format.read_array_header_2_0)
        shape, _, _ = read_header(stream)
    return shape


def _read_sparse_q(path, archive):
    missing = [key for key in SPARSE_Q_KEYS[:4] if key not in archive.files]
    if missing:
        raise ProblemFileError(f"{path}: sparse energy file lacks {', '.join(missing)}")
    stored_shape = archive["Q_shape"]
    if stored_shape.shape != (2,) or stored_shape.dtype.kind not in "iu":
        raise ProblemFileError(f"{path}: 'Q_shape' must hold two integers (rows, columns), got "
                               f"{'shape ' + str(stored_shape.shape) if stored_shape.shape != (2,) else stored_shape.dtype}")
    shape = tuple(int(v) for v in stored_shape)
    data, indices, indptr = archive["Q_data"], archive["Q_indices"], archive["Q_indptr"]
    if len(shape) != 2 or data.ndim != 1 or indices.shape != data.shape or indptr.shape != (shape[0] + 1,):
        raise ProblemFileError(f"{path}: inconsistent sparse Q arrays (shape {shape}, {data.shape[0]} entries)")
    if data.dtype.kind == "c":
        raise ProblemFileError(f"{path}: Q is complex ({data.dtype}); only real numbers are allowed")
    try:
        Q = scipy.sparse.csr_matrix((data, indices, indptr), shape=shape)
        Q.check_format(full_check=True)
    except ValueError as exc:
        raise ProblemFileError(f"{path}: malformed sparse Q ({exc})") from None
    dropped = archive["dropped_mass"] if "dropped_mass" in archive.files else 0.0
    if np.ndim(dropped) != 0 or np.asarray(dropped).dtype.kind not in "fiu":
        raise ProblemFileError(f"{path}: 'dropped_mass' must be a number, got shape {np.shape(dropped)}")
    return Q, float(dropped)


def read_energy_npz(path) -> IsingProblem:
    """The problem of an energy file (keys ``Q``, ``h``, ``offset``; ``h``/``offset`` optional).

    A sparse file (``Q_data``, ``Q_indices``, ``Q_indptr``, ``Q_shape``, ``dropped_mass``) gives a
    sparse problem with its ``dropped_mass``. Scalar extras (``eps_abs``, ``eps_rel``, ``method``; the
    absolute ε of older files, stored as ``eps``, is read as ``eps_abs``) and
    the JSON ``meta`` go into ``problem.meta``; array extras (``Lambda``, ``face_patch``, …) stay
    in the file, read them with ``numpy.load``. The memory a dense Q needs is checked before it
    is loaded.
    """
    try:
        archive = np.load(path, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise ProblemFileError(f"{path}: not a readable .npz file ({exc})") from None
    try:
        with archive:
            return _read_archive(path, archive)
    except (zipfile.BadZipFile, zlib.error, EOFError) as exc:  # a truncated or corrupt member
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise ProblemFileError(f"{path}: damaged .npz file ({detail})") from None


def _read_archive(path, archive) -> IsingProblem:
    dropped = 0.0
    sparse = "Q" not in archive.files and "Q_data" in archive.files
    if "Q" not in archive.files and not sparse:
        raise ProblemFileError(f"{path}: energy file has no 'Q' array (keys: {', '.join(archive.files)})")
    try:
        if sparse:
            Q, dropped = _read_sparse_q(path, archive)
        else:
            shape = _stored_shape(archive, "Q")
            if len(shape) == 2:
                # the loaded array, the problem's validated copy
                require_memory(2 * 8.0 * shape[0] * shape[1], f"{path}: Q of {shape[0]} spins (dense float64)")
            Q = archive["Q"]
        h = archive["h"] if "h" in archive.files else None
        offset = archive["offset"] if "offset" in archive.files else 0.0
    except ValueError as exc:
        if isinstance(exc, ProblemFileError) or type(exc).__name__ == "InsufficientMemory":
            raise
        raise ProblemFileError(f"{path}: {exc}") from None
    meta: dict = {}
    if "meta" in archive.files:
        text = str(archive["meta"])
        try:
            loaded = json.loads(text)
            meta.update(loaded if isinstance(loaded, dict) else {"meta": loaded})
        except json.JSONDecodeError:
            meta["meta"] = text
    for key in archive.files:
        if key in ENERGY_NPZ_KEYS or key in SPARSE_Q_KEYS or key == "meta":
            continue
        if _stored_shape(archive, key) != ():
            continue
        value = archive[key]
        if value.dtype.kind in "fiubU":
            # energy files before 0.2 stored the absolute ε under the ambiguous key "eps"
            meta[LEGACY_KEYS.get(key, key)] = value.item()
    if np.ndim(offset) != 0 or (np.asarray(offset).dtype.kind not in "fiu"):
        raise ProblemFileError(f"{path}: 'offset' must be a number, got shape {np.shape(offset)}")
    meta.update({"source": os.fspath(path), "format": "energy-npz"})
    try:
        return IsingProblem(Q, h, float(offset), name=Path(path).stem, meta=meta, dropped_mass=dropped)
    except ValueError as exc:
        raise ProblemFileError(f"{path}: {exc}") from None
