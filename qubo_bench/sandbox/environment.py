"""The environment a run ran in: package versions and machine information, hashed into an id.

Each worker reports its own (:func:`environment_info`); the store keeps each distinct one once
(``environments`` table) and every run refers to it by ``environment_id``.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sys

__all__ = ["environment_info", "RECORDED_PACKAGES"]

#: Packages whose versions are recorded with every run.
RECORDED_PACKAGES = (
    "qubo-bench", "numpy", "scipy", "numba", "dimod", "dwave-neal", "dwave-samplers", "ortools",
    "trimesh", "dask", "distributed",
)


def environment_info() -> dict:
    """Package versions and machine information of the current process.

    Returns
    -------
    dict
        ``environment_id`` (a hash of the rest), ``python``, ``platform``, ``machine`` (host name,
        architecture, processor, CPU count) and ``packages`` (name -> version or None).
    """
    from importlib import metadata

    packages = {}
    for name in RECORDED_PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            packages[name] = None
    machine = {
        "node": platform.node(),
        "architecture": platform.machine(),
        "processor": platform.processor(),
        "cpu_count": os.cpu_count(),
    }
    info = {
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": json.dumps(machine, sort_keys=True),
        "packages": json.dumps(packages, sort_keys=True),
    }
    info["environment_id"] = hashlib.sha256(json.dumps(info, sort_keys=True).encode()).hexdigest()[:16]
    return info
