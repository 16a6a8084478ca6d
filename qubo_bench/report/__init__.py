"""Reports: tables and figures from a results store, picture galleries, and the seed paper's experiments.

Computing is kept apart from drawing: :mod:`.tables` and :mod:`.curves` compute plain data from
:mod:`qubo_bench.scoring`'s outputs; :mod:`.writers`, :mod:`.figures` and :mod:`.gallery_draw`
turn that data into Markdown, LaTeX, CSV, PNG and PDF.
"""
