"""Instance generators with ground truth: one module per family group, and a registry.

``generate(family, seed=0, **params) -> Instance``; ``FAMILIES[name]`` describes a family's
parameters, defaults, and size and difficulty knobs.
"""

from qubo_bench.generators.registry import FAMILIES, Family, generate

__all__ = ["FAMILIES", "Family", "generate"]
