"""The registry of instance families and :func:`generate`, the one way to make an instance.

Each family is a function ``build(rng, *, knob=default, ...) -> Instance``; its keyword defaults
are the family's parameters. :func:`generate` checks and converts parameters, seeds the random
generator and records family, seed and all parameters in ``meta``.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

import numpy as np

from qubo_bench.errors import InputError
from qubo_bench.generators.attachments3d import attachments3d
from qubo_bench.generators.nonmanifold3d import nonmanifold3d
from qubo_bench.generators.open_surfaces3d import open3d
from qubo_bench.generators.polylines2d import gaps2d, random2d, torso2d
from qubo_bench.generators.surfaces3d import cracks3d, gaps3d, soup3d
from qubo_bench.instance import Instance

__all__ = ["Family", "FAMILIES", "generate"]


@dataclass(frozen=True)
class Family:
    """An instance family.

    Attributes
    ----------
    name : str
    build : callable
        ``build(rng, **params) -> Instance`` in the true orientation plus random flips.
    dim : int
        2 or 3.
    size_knobs, difficulty_knobs : tuple of str
        Parameters that scale the instance and those that make it harder.
    takes_mesh : bool
        True if the family accepts a user mesh (``mesh=PATH``) as its base shape.
    """

    name: str
    build: callable
    dim: int
    size_knobs: tuple
    difficulty_knobs: tuple
    params: dict = field(init=False)

    def __post_init__(self):
        signature = inspect.signature(self.build)
        params = {name: p.default for name, p in signature.parameters.items() if p.kind is p.KEYWORD_ONLY}
        object.__setattr__(self, "params", params)

    @property
    def takes_mesh(self) -> bool:
        return "mesh" in self.params

    @property
    def description(self) -> str:
        doc = inspect.getdoc(self.build) or ""
        return " ".join(doc.split("\n\n")[0].replace("``", "").split())

    def convert(self, name: str, value):
        """Check that ``name`` is a parameter and convert ``value`` (maybe a string) to its type."""
        if name not in self.params:
            known = ", ".join(self.params)
            raise InputError(f"family {self.name} has no parameter '{name}' (parameters: {known})")
        default = self.params[name]
        if value is None or default is None:
            return None if value is None else str(value)
        kind = type(default)
        try:
            if kind is bool:
                return _as_bool(value)
            if kind is int:
                number = float(value)
                if number != int(number):
                    raise ValueError
                return int(number)
            return kind(value)
        except (TypeError, ValueError):
            raise InputError(f"parameter {name} of family {self.name} needs a {kind.__name__}, got {value!r}") from None


def _as_bool(value) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("1", "true", "yes", "on"):
        return True
    if text in ("0", "false", "no", "off"):
        return False
    raise ValueError(value)


FAMILIES = {
    family.name: family
    for family in (
        Family("gaps3d", gaps3d, 3, ("faces", "patches", "subdivide"), ("gap", "flip_prob")),
        Family("cracks3d", cracks3d, 3, ("faces", "patches", "subdivide"), ("flip_prob",)),
        Family(
            "attachments3d",
            attachments3d,
            3,
            ("faces", "patches", "open_parts", "closed_parts"),
            ("size", "depth", "gap", "flip_prob"),
        ),
        Family("nonmanifold3d", nonmanifold3d, 3, ("resolution", "walls"), ("walls", "fins", "fin_height", "flip_prob")),
        Family("soup3d", soup3d, 3, ("faces",), ("flip_prob",)),
        Family("open3d", open3d, 3, ("faces", "patches"), ("gap", "flip_prob")),
        Family("gaps2d", gaps2d, 2, ("segments", "pieces"), ("gap", "flip_prob")),
        Family(
            "torso2d",
            torso2d,
            2,
            ("segments", "pieces"),
            ("attachment_size", "attachment_offset", "gap", "flip_prob"),
        ),
        Family("random2d", random2d, 2, ("shapes", "segments", "pieces"), ("gap", "flip_prob")),
    )
}


def generate(family: str, seed: int = 0, **params) -> Instance:
    """Make an instance of ``family`` with ground truth; the same seed gives identical arrays.

    Parameters
    ----------
    family : str
        A key of :data:`FAMILIES`.
    seed : int
        Seed of ``numpy.random.default_rng``, the only source of randomness.
    **params
        Family parameters (strings are converted); the rest keep their defaults.

    Returns
    -------
    Instance
        ``meta`` holds ``family``, ``seed``, ``params`` (all of them) and ``parts``.
    """
    if family not in FAMILIES:
        raise InputError(f"unknown family '{family}' (families: {', '.join(FAMILIES)})")
    spec = FAMILIES[family]
    try:
        seed = int(seed)
    except (TypeError, ValueError):
        raise InputError(f"seed must be an integer, got {seed!r}") from None
    if seed < 0:
        raise InputError(f"seed must be >= 0, got {seed}")
    values = dict(spec.params)
    values.update({name: spec.convert(name, value) for name, value in params.items()})
    instance = spec.build(np.random.default_rng(seed), **values)
    instance.meta = {"family": family, "seed": seed, "params": values, **instance.meta}
    return instance
