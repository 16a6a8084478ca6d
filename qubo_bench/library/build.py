"""Building a library: generate, assemble and write every instance of a spec, then its manifest.

Every instance is written as its energy file ``NAME.npz`` (Q, h, offset and its truth:
``truth_flipped``, ``truth_spins`` where the truth is a spin vector, ``face_measure``,
``face_patch``, ``patch_flip``) and as an MQLib file ``NAME.mqlib``; ``formats`` adds OR-Library
(``NAME.orlib``), dimod BQM (``NAME.bqm``) and plain QUBO text (``NAME.qubo``, qbsolv's format). The writers are those of :mod:`solvers.formats`.
Nothing in a file depends on the time or the machine (the energy file's zip entries carry a fixed
date, the assembly does not depend on the thread count), so building twice gives the same bytes.
The best-known solution of a new library is the truth itself (source ``truth``);
``qubo-bench library update`` improves it from results stores.
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.library.manifest import MANIFEST_JSON, file_sha256, write_manifest

__all__ = ["FORMATS", "DEFAULT_FORMATS", "build_library", "dense_file_bytes"]

#: Format name -> file suffix. ``npz`` and ``mqlib`` are always written.
FORMATS = {"npz": ".npz", "mqlib": ".mqlib", "orlib": ".orlib", "bqm": ".bqm", "qubo": ".qubo"}
DEFAULT_FORMATS = ("npz", "mqlib")


def dense_file_bytes(n: int) -> dict:
    """Approximate bytes of one dense instance of n spins per format (the npz exactly, the text
    formats at ~34 bytes per pair ``i j w`` line, the BQM at 8 bytes per pair plus its header)."""
    pairs = n * (n - 1) // 2
    return {"npz": 8 * n * n, "mqlib": 34 * pairs, "orlib": 34 * pairs, "bqm": 8 * pairs + 16 * n, "qubo": 34 * (pairs + n)}


def _write_file(fmt: str, path: str, problem, arrays: dict, comment: str) -> None:
    from solvers import formats

    tmp = f"{path}.tmp-{os.getpid()}"
    if fmt == "npz":
        formats.write_energy_npz(tmp, problem, **arrays)
    elif fmt == "mqlib":
        formats.write_mqlib(tmp, problem, comment=comment)
    elif fmt == "orlib":
        formats.write_orlib(tmp, [problem])
    elif fmt == "qubo":
        formats.write_qubo(tmp, problem, comment=comment)
    else:
        formats.write_bqm(tmp, problem)
    os.replace(tmp, path)


def _instance_arrays(model, instance, meta: dict, truth_spins) -> dict:
    """The energy file's extra arrays: the assembly's (without its timings) and the truth's."""
    from qubo_bench.mesh_measures import face_measures

    arrays = {
        "face_patch": model.patches.face_patch,
        "patch_flip": model.patches.patch_flip,
        "eps_abs": np.float64(model.eps_abs),
        "eps_rel": np.float64(model.eps_rel),
        "method": model.method,
        "meta": json.dumps(meta, sort_keys=True),
    }
    if instance.truth_flipped is not None:
        arrays["truth_flipped"] = np.asarray(instance.truth_flipped, dtype=bool)
        arrays["face_measure"] = face_measures(instance.vertices, instance.faces)
        if truth_spins is not None:
            arrays["truth_spins"] = np.asarray(truth_spins, dtype=np.int8)
    return arrays


def _reusable(directory: str, inst, formats, meta_text: str) -> bool:
    """Whether every file of ``inst`` exists and its energy file records exactly this instance
    (name, generator parameters, seed, assembly, library and qubo-bench versions)."""
    paths = [os.path.join(directory, inst.name + FORMATS[fmt]) for fmt in formats]
    if not all(os.path.isfile(path) for path in paths):
        return False
    try:
        with np.load(paths[0], allow_pickle=False) as archive:
            return "meta" in archive.files and str(archive["meta"]) == meta_text
    except (OSError, ValueError, EOFError):
        return False


def _rename_legacy_keys(path: str) -> bool:
    """Rewrite a reused energy file whose extras carry old names (``eps`` for ``eps_abs``), the arrays
    copied bit for bit and kept in their order; True when it was rewritten."""
    from solvers.formats import read_energy_npz, write_energy_npz
    from solvers.formats.energy_npz import ENERGY_NPZ_KEYS, LEGACY_KEYS

    with np.load(path, allow_pickle=False) as archive:
        if not set(archive.files) & set(LEGACY_KEYS):
            return False
        extras = {}
        for key in archive.files:
            if key not in ENERGY_NPZ_KEYS:
                value = archive[key]
                extras[LEGACY_KEYS.get(key, key)] = str(value) if key == "meta" else value
    tmp = f"{path}.tmp-{os.getpid()}"
    write_energy_npz(tmp, read_energy_npz(path), **extras)
    os.replace(tmp, path)
    return True


def _build_one(spec, inst, directory: str, formats, *, reuse: bool = True) -> tuple:
    """Generate, assemble and write one instance; (its manifest record, whether its files were reused).

    With ``reuse``, files already written by a build of the same instance (same meta in the energy
    file) are kept and only hashed: the build is a function of the spec, so an interrupted build
    resumes where it stopped. (An energy file from before the ``eps`` → ``eps_abs`` rename gets its
    key renamed, the arrays copied unchanged.)
    """
    from qubo_bench import __version__
    from qubo_bench.campaign.keys import instance_key
    from qubo_bench.results.store import encode_spins
    from qubo_bench.energy_model import assemble_instance, check_assembly_options
    from qubo_bench.generators import generate
    from qubo_bench.library.best_known import argmin_differs, load_instance_truth, solution_scores
    from qubo_bench.orientation import spins_of_flips
    from qubo_bench.scoring import energy_scale

    from solvers.memory import require_memory

    # The peak of one instance: Q and Λ of the assembly, then the QUBO text writers' W, its upper
    # triangle and their index arrays, about 8 dense n × n float64 arrays (6.3 GB measured at n = 10^4).
    require_memory(8 * 8.0 * inst.tier**2, f"building {inst.name} (n ≈ {inst.tier}, dense)")
    try:
        instance = generate(inst.family, seed=inst.seed, **inst.params)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{spec.path}: {inst.name}: {exc}") from None
    method, eps_rel, order = check_assembly_options(spec.assembly.get("method", "boundary"),
                                                    spec.assembly.get("eps", 1e-3), spec.assembly.get("order"))
    meta = {"library": spec.name, "library_version": spec.version, "name": inst.name, "family": inst.family,
            "tier": inst.tier, "seed": inst.seed, "params": instance.meta.get("params", inst.params),
            "assembly": {"method": method, "eps_rel": eps_rel, "order": order},
            "qubo_bench_version": __version__}
    npz_path = os.path.join(directory, inst.name + FORMATS["npz"])
    reused = reuse and _reusable(directory, inst, formats, json.dumps(meta, sort_keys=True))
    if reused:
        _rename_legacy_keys(npz_path)
        with np.load(npz_path, allow_pickle=False) as archive:
            truth_spins = archive["truth_spins"] if "truth_spins" in archive.files else None
    else:
        model = assemble_instance(instance, **spec.assembly)
        truth_spins = None
        if instance.truth_flipped is not None:
            spins, exact = spins_of_flips(model.patches, instance.truth_flipped)
            truth_spins = spins if exact else None
        arrays = _instance_arrays(model, instance, meta, truth_spins)
        for fmt in formats:
            _write_file(fmt, os.path.join(directory, inst.name + FORMATS[fmt]), model.problem, arrays,
                        comment=f"{spec.name} {inst.name}")
    files = {}
    for fmt in formats:
        file_name = inst.name + FORMATS[fmt]
        path = os.path.join(directory, file_name)
        files[fmt] = {"file": file_name, "bytes": os.path.getsize(path), "sha256": file_sha256(path)}
    # A campaign over the written file keys the problem read back from it, without its geometry.
    read_back = load_instance_truth(npz_path)
    problem = read_back.problem
    scale = energy_scale(problem)
    truth_energy = best = None
    record_best = {}
    if truth_spins is not None:
        scores = solution_scores(read_back, truth_spins)
        truth_energy = best = scores["energy"]
        record_best = {"best_energy": best, "best_solver": "truth", "best_source": "truth", "best_accuracy":
                       scores["accuracy"], "optimality": "neither",
                       "argmin_differs_from_truth": argmin_differs(best, "neither", truth_energy, scale)}
    Q = problem.Q
    nonzero = (int(np.count_nonzero(Q)) - int(np.count_nonzero(np.diagonal(Q)))) // 2
    record = {
        "name": inst.name, "family": inst.family, "tier": inst.tier, "n": problem.n, "nonzero_couplings": nonzero,
        "generator": f"qubo_bench.generators.generate({inst.family!r})", "params": meta["params"], "seed": inst.seed,
        "assembly": meta["assembly"], "library": spec.name, "library_version": spec.version,
        "qubo_bench_version": __version__, "instance_key": instance_key(problem, instance),
        "problem_key": instance_key(read_back.problem, None), "energy_scale": scale, "truth_energy": truth_energy,
    }
    from qubo_bench.library.manifest import BEST_KNOWN_KEYS

    record.update({key: record_best.get(key) for key in BEST_KNOWN_KEYS})
    record["files"] = files
    record["best_spins"] = encode_spins(truth_spins) if truth_spins is not None else None
    return record, reused


def build_library(spec, directory, *, max_n: int | None = None, formats=DEFAULT_FORMATS, progress: bool = True,
                  stream=None, reuse: bool = True) -> dict:
    """Build the instances of ``spec`` with tier ≤ ``max_n`` into ``directory`` and write its manifest.

    Parameters
    ----------
    spec : LibrarySpec
    directory : path
        Created when missing. Files named after the library's instances are replaced; other files
        are left alone. A directory holding another library's manifest is refused.
    max_n : int, optional
        Largest tier built (all when None).
    formats : iterable of str
        Keys of :data:`FORMATS`; ``npz`` and ``mqlib`` are always included.
    progress : bool
        One line per instance on ``stream`` (stderr): n, seconds, bytes written.
    reuse : bool
        Keep the files of instances a previous build of the same spec wrote (their energy file
        records the same instance), hashing them instead of building them again.

    Returns
    -------
    dict
        The manifest written.
    """
    from qubo_bench import __version__

    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise InputError(f"unknown format {unknown[0]!r}; choose from {', '.join(FORMATS)}")
    formats = [f for f in FORMATS if f in set(DEFAULT_FORMATS) | set(formats)]
    directory = os.fspath(directory)
    existing = os.path.join(directory, MANIFEST_JSON)
    if os.path.isfile(existing):
        with open(existing, encoding="utf-8") as handle:
            try:
                other = json.load(handle).get("library")
            except (json.JSONDecodeError, AttributeError):
                other = None
        if other != spec.name:
            raise InputError(f"{directory}: holds the manifest of another library ({other!r}); choose another -o")
    os.makedirs(directory, exist_ok=True)
    selected = spec.selected(max_n)
    if not selected:
        raise InputError(f"no instance of {spec.name} has a tier ≤ {max_n}")
    stream = stream or sys.stderr
    records = []
    began = time.monotonic()
    for k, inst in enumerate(selected, start=1):
        start = time.monotonic()
        record, reused = _build_one(spec, inst, directory, formats, reuse=reuse)
        records.append(record)
        if progress:
            size = sum(entry["bytes"] for entry in record["files"].values())
            print(f"[{k}/{len(selected)}] {inst.name}: n = {record['n']}, {time.monotonic() - start:.1f} s, "
                  f"{size / 1e6:.1f} MB" + (" (files kept from an earlier build)" if reused else ""),
                  file=stream, flush=True)
    manifest = {
        "library": spec.name, "library_version": spec.version, "description": spec.description,
        "qubo_bench_version": __version__, "assembly": spec.assembly, "max_n": max_n, "formats": formats,
        "instances": records,
    }
    write_manifest(directory, manifest)
    if progress:
        total = sum(e["bytes"] for r in records for e in r["files"].values())
        print(f"{spec.name}: {len(records)} instances, {total / 1e9:.2f} GB in {directory}, "
              f"{time.monotonic() - began:.0f} s", file=stream, flush=True)
    return manifest
