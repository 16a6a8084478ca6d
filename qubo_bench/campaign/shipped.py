"""The campaigns shipped inside the package: ``qubo_bench/campaign/NAME.toml`` (``default``, ``scale``, ...)."""

from __future__ import annotations

from importlib import resources

from qubo_bench.errors import InputError

__all__ = ["shipped_campaigns", "shipped_campaign_path"]


def shipped_campaigns() -> list:
    """Names of the campaigns shipped beside the default one (``qubo_bench/campaign/NAME.toml``)."""
    folder = resources.files("qubo_bench.campaign")
    return sorted(entry.name[:-5] for entry in folder.iterdir() if entry.name.endswith(".toml"))


def shipped_campaign_path(name: str) -> str:
    """Path of the shipped campaign ``name`` (``default``, ``scale``, ...)."""
    if name not in shipped_campaigns():
        raise InputError(f"no shipped campaign {name!r} (shipped: {', '.join(shipped_campaigns())})")
    return str(resources.files("qubo_bench.campaign").joinpath(f"{name}.toml"))
