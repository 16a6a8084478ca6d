"""The results store: the one package that reads and writes results files (SQLite).

- :mod:`.sql_schema`: the tables and columns, ``inspect_store``, the read-only connection URI, the
  wall-clock columns;
- :mod:`.store`: :class:`~.store.ResultStore` (one transaction per run, read-only readers), the spin encoding;
- :mod:`.leases`: lease rows so that runners sharing a file split the plan (a mixin of the store);
- :mod:`.bounds_table`: the ``bounds`` table (certified lower bounds per instance);
- :mod:`.reference_values`: the ``reference_values`` table (reference optima from outside, per instance);
- :mod:`.scored`: ``read_scored``, the one store → scored rows (``run``'s summary, the report, export);
- :mod:`.orienter_runs`: the orienter runs joined with their instance's case (the report's orienter section);
- :mod:`.export`: the scored runs as CSV or JSON.
"""
