"""The ``qubo-bench`` console command: discovers the subcommand modules and reports errors.

Bad input of any kind ends in one line on stderr and a non-zero exit; ``--debug`` shows the
traceback instead, for developers.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from qubo_bench import __version__, commands

EXIT_INPUT_ERROR = 2
EXIT_INTERNAL_ERROR = 1


def _command_modules():
    """Import every subcommand module, sorted by command name."""
    modules = []
    for info in pkgutil.iter_modules(commands.__path__):
        if info.name.startswith("_"):
            continue
        modules.append(importlib.import_module(f"{commands.__name__}.{info.name}"))
    return sorted(modules, key=lambda m: m.NAME)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="qubo-bench",
        description="Benchmark QUBO/Ising solvers on facet-orientation instances.",
    )
    parser.add_argument("--version", action="version", version=f"qubo-bench {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _command_modules():
        cmd = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_INPUT_ERROR
    try:
        return int(args._run(args) or 0)
    except KeyboardInterrupt:
        print("qubo-bench: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError, KeyError) as exc:
        if args.debug:
            raise
        print(f"qubo-bench: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    except Exception as exc:  # an internal bug: still one line unless --debug
        if args.debug:
            raise
        print(
            f"qubo-bench: internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL_ERROR


if __name__ == "__main__":
    sys.exit(main())
