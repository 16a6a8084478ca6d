"""qubo-bench: QUBO/Ising solver benchmarks built from facet-orientation problems.

The instances come from making the facet orientations of meshes and polylines consistent by
minimizing the Dirichlet energy of generalized winding numbers (see MATH.md in the docs).
"""

__version__ = "0.1.0"
