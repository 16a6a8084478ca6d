"""A library spec, once read: its name and version, its assembly, and the instances it fixes.

A spec is a TOML file (the shipped ones live beside this module, ``qb-lib-1.toml``)::

    [library]
    name = "qb-lib-1"
    version = 1
    [assembly]
    method = "boundary"
    eps = 1e-3
    [[instances]]
    family = "nonmanifold3d"
    tier = 1000                      # the target number of spins, part of the name
    params = { walls = 400, fins = 200, resolution = 2 }
    seeds = [0, 1, 2]                # one instance per generator seed

Every instance is named ``FAMILY-nTIER-sSEED`` (``FAMILY-VARIANT-nTIER-sSEED`` with a ``variant``).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from importlib import resources

from qubo_bench.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["LibrarySpec", "LibraryInstance", "load_library_spec", "parse_library_spec", "shipped_libraries"]

_TOP_KEYS = {"library": dict, "assembly": dict, "instances": list}
_LIBRARY_KEYS = {"name": str, "version": int, "description": str}
_ASSEMBLY_KEYS = {"method": str, "eps": float, "order": int}
_INSTANCE_KEYS = {"family": str, "tier": int, "params": dict, "seeds": list, "variant": str}


@dataclass(frozen=True)
class LibraryInstance:
    """One instance of a library: a generator family, its parameters and one seed.

    Attributes
    ----------
    name : str
        ``FAMILY-nTIER-sSEED`` (with ``-VARIANT`` after the family when given); file names start with it.
    family : str
    tier : int
        The target number of spins (the exact n is known only once the patches are extracted).
    params : dict
        Every generator parameter given in the spec.
    seed : int
        The generator seed.
    """

    name: str
    family: str
    tier: int
    params: dict
    seed: int


@dataclass(frozen=True)
class LibrarySpec:
    """A parsed library spec: ``name``, ``version``, ``description``, ``assembly`` (keyword options of
    :func:`qubo_bench.energy_model.assemble_instance`), ``instances`` (list of :class:`LibraryInstance`)
    and ``path`` (the file it came from)."""

    name: str
    version: int
    description: str
    assembly: dict
    instances: list
    path: str

    def selected(self, max_n: int | None = None) -> list:
        """The instances whose tier is at most ``max_n`` (all when None)."""
        return [inst for inst in self.instances if max_n is None or inst.tier <= max_n]


def shipped_libraries() -> list:
    """Names of the specs shipped with qubo-bench (``qb-lib-1``, ...)."""
    folder = resources.files("qubo_bench.library")
    return sorted(entry.name[:-5] for entry in folder.iterdir() if entry.name.endswith(".toml"))


def _check_table(path, table: dict, allowed: dict, where: str) -> None:
    for key, value in table.items():
        if key not in allowed:
            raise InputError(f"{path}: {where}: unknown key {key!r} (allowed: {', '.join(sorted(allowed))})")
        expected = allowed[key]
        ok = isinstance(value, expected) and not (expected is int and isinstance(value, bool))
        if expected is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok:
            raise InputError(f"{path}: {where}: {key} must be {expected.__name__}, got {value!r}")


def _instances(path, entries) -> list:
    from qubo_bench.generators import FAMILIES

    out, names = [], set()
    for index, entry in enumerate(entries, start=1):
        where = f"[[instances]] #{index}"
        if not isinstance(entry, dict):
            raise InputError(f"{path}: {where} must be a table")
        _check_table(path, entry, _INSTANCE_KEYS, where)
        for key in ("family", "tier", "seeds"):
            if key not in entry:
                raise InputError(f"{path}: {where}: missing {key!r}")
        family = entry["family"]
        if family not in FAMILIES:
            raise InputError(f"{path}: {where}: unknown family {family!r} (known: {', '.join(sorted(FAMILIES))})")
        if entry["tier"] < 1:
            raise InputError(f"{path}: {where}: tier must be a positive number of spins, got {entry['tier']}")
        seeds = entry["seeds"]
        if not seeds or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**32 for s in seeds):
            raise InputError(f"{path}: {where}: seeds must be a non-empty list of integers in [0, 2^32)")
        variant = entry.get("variant")
        stem = family if variant is None else f"{family}-{variant}"
        for seed in seeds:
            name = f"{stem}-n{entry['tier']}-s{seed}"
            if name in names:
                raise InputError(f"{path}: {where}: instance name {name} is repeated (give a distinct 'variant')")
            names.add(name)
            out.append(LibraryInstance(name, family, int(entry["tier"]), dict(entry.get("params", {})), int(seed)))
    return out


def parse_library_spec(text: str, *, path: str = "<library>") -> LibrarySpec:
    """Parse and validate a library spec's TOML ``text`` (errors name ``path``)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None
    _check_table(path, data, _TOP_KEYS, "top level")
    library = data.get("library", {})
    _check_table(path, library, _LIBRARY_KEYS, "[library]")
    for key in ("name", "version"):
        if key not in library:
            raise InputError(f"{path}: [library] needs {key!r}")
    assembly = data.get("assembly", {})
    _check_table(path, assembly, _ASSEMBLY_KEYS, "[assembly]")
    from qubo_bench.energy_model import check_assembly_options

    check_assembly_options(assembly.get("method", "boundary"), assembly.get("eps", 1e-3), assembly.get("order"))
    if not data.get("instances"):
        raise InputError(f"{path}: the library lists no [[instances]]")
    return LibrarySpec(library["name"], library["version"], library.get("description", ""), dict(assembly),
                       _instances(path, data["instances"]), path)


def load_library_spec(spec: str | None = None) -> LibrarySpec:
    """Read a library spec: a shipped name (``qb-lib-1``, the default) or a TOML file's path."""
    spec = spec or "qb-lib-1"
    if not os.path.exists(spec) and spec in shipped_libraries():
        text = resources.files("qubo_bench.library").joinpath(f"{spec}.toml").read_text(encoding="utf-8")
        return parse_library_spec(text, path=f"{spec}.toml")
    from qubo_bench.paths import read_text_file

    if not os.path.isfile(spec):
        raise InputError(f"{spec}: no such library spec (shipped: {', '.join(shipped_libraries())})")
    return parse_library_spec(read_text_file(spec, "library spec"), path=spec)
