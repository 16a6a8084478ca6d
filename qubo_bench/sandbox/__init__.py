"""The sandbox: every solver and orienter run in a worker process under a hard wall-clock limit.

- :mod:`.limits`: ``hard_limit(time_limit)``, the one rule, and the set-up limit;
- :mod:`.process`: :class:`~.process.Sandbox`, one worker process running tasks one at a time;
- :mod:`.one_off`: :func:`~.one_off.solve_in_sandbox`, one problem in a fresh worker (``solve``, ``orient``);
- :mod:`.framing`: the parent–worker protocol's frames (length + pickle);
- :mod:`.worker`: the child process (``python -m qubo_bench.sandbox.worker``);
- :mod:`.tasks`: inside the worker, the harness run of one task and its result columns;
- :mod:`.factory`: ``build_component``, a registry solver or orienter, or a plugin;
- :mod:`.environment`: the worker's machine and package versions.
"""
