"""The seed paper's experiments, re-run by brute force: its own product, beside the report.

:mod:`.paper_cases` builds and analyses the paper's cases, :mod:`.sweep` the sweep beyond them,
:mod:`.experiments` writes the table, galleries and figures with the report's writers. The report never
imports this package.
"""

from qubo_bench.reproduce.experiments import run_reproduce

__all__ = ["run_reproduce"]
