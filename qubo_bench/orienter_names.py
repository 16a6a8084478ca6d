"""The names of the built-in orienters by role, as plain constants.

Imported by the ``orient`` command (whose ``--help`` must not import the orienters), by the
orienters themselves and by the report's orienter section, so each list has this one home.
"""

__all__ = ["ENERGY_ORIENTERS", "DEFAULT_ENERGY", "BASELINE_ORIENTERS", "DEFAULT_ORIENTER"]

#: The energy orienters: each minimizes an energy over the patch spins.
ENERGY_ORIENTERS = ("dirichlet", "dirichlet+rays", "dirichlet+winding")
#: The energy ``qubo-bench orient`` minimizes without ``--energy``.
DEFAULT_ENERGY = "dirichlet+rays"
#: The orienters that are not energies: the ones the default must match or beat.
BASELINE_ORIENTERS = ("trimesh", "igl", "rays")
#: The orienter ``qubo-bench orient`` runs without options (the energy, its solver and sign chosen by size).
DEFAULT_ORIENTER = "auto"
