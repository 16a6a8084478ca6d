"""Subcommands of the ``qubo-bench`` console command, one module each.

Every module here defines ``NAME`` (the subcommand), ``HELP`` (one line), ``add_arguments(parser)``
and ``main(args) -> int``. :mod:`qubo_bench.cli` discovers them, so adding a command means adding a
module and nothing else.
"""
