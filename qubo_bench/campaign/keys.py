"""Keys and hashing: the canonical JSON text, instance content hashes and run keys.

An instance's key is a hash of its content (the Ising problem's numbers and, for geometry, the
vertices, faces and ground truth), never of its name, so renaming a family or moving a file keeps
the stored runs valid while any change to the numbers gives new runs. A run's key hashes the
instance key with the solver, every parameter (defaults included), the seed and the time limit.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

__all__ = ["canonical_json", "geometry_hash", "instance_key", "run_key", "solver_key_params"]

_KEY_VERSION = "qubo-bench-instance-v1"


def canonical_json(value) -> str:
    """JSON with sorted keys and no spaces: the canonical text hashed into keys."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)


def solver_key_params(solver, params: dict) -> dict:
    """Every parameter of a built solver with its value, defaults included when it reports them
    (``get_params``), as plain JSON values: what goes into run keys, so that spelling out a default
    changes nothing."""
    get_params = getattr(solver, "get_params", None)
    return json.loads(canonical_json(get_params() if callable(get_params) else params))


def geometry_hash(instance) -> str:
    """SHA-256 of an instance's vertices, faces and ground truth."""
    digest = hashlib.sha256()
    for array in (instance.vertices, instance.faces):
        digest.update(str(array.shape).encode())
        digest.update(np.ascontiguousarray(array).tobytes())
    if instance.truth_flipped is not None:
        digest.update(np.ascontiguousarray(instance.truth_flipped).tobytes())
    return digest.hexdigest()


def instance_key(problem, instance) -> str:
    """Key of one instance: a hash of its problem's content and (if any) its geometry's."""
    parts = [_KEY_VERSION, problem.content_hash(), geometry_hash(instance) if instance is not None else ""]
    return hashlib.sha256("|".join(parts).encode()).hexdigest()


def run_key(instance_key: str, kind: str, solver_name: str, params: dict, seed: int, time_limit: float,
            budget: str = "work") -> str:
    """Key of one run: a hash of the instance content, the solver, its parameters, the seed and the
    time limit, and the budget when it is a time budget (work-budget keys are those of before
    budgets had a kind, so stores written then resume)."""
    fields = {"instance": instance_key, "kind": kind, "solver": solver_name, "params": params,
              "seed": seed, "time_limit": time_limit}
    if budget != "work":
        fields["budget"] = budget
    text = canonical_json(fields)
    return hashlib.sha256(text.encode()).hexdigest()
