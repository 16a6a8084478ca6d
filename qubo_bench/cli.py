"""The ``qubo-bench`` console command: discovers the subcommand modules and reports errors.

Bad input of any kind ends in one line on stderr and exit status 2 (argparse's usage errors
included, with a pointer to ``--help``); ``--debug`` shows the traceback instead, for developers.

Discovery is cheap: each command's ``NAME`` and ``HELP`` are read from its module's source (no
import), and only the command being run is imported and given its arguments. So ``qubo-bench
--help`` and a command's start-up never pay for numpy, numba or the other commands' imports.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import os
import pkgutil
import sys
import warnings

from qubo_bench import __version__, commands

EXIT_INPUT_ERROR = 2
EXIT_INTERNAL_ERROR = 1
PROG = "qubo-bench"


class UsageError(Exception):
    """A command line argparse rejected; its message is one line."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line pointing to ``--help``, not the usage block."""

    def error(self, message):
        raise UsageError(f"{' '.join(message.split())} (see '{self.prog} --help')")


def _constant(tree: ast.Module, name: str):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name for t in node.targets):
            return ast.literal_eval(node.value)
    return None


def command_table() -> dict:
    """``name -> (module name, one-line help)`` of every subcommand, sorted, without importing them."""
    table = {}
    for info in pkgutil.iter_modules(commands.__path__):
        if info.name.startswith("_"):
            continue
        path = os.path.join(os.path.dirname(commands.__file__), f"{info.name}.py")
        with open(path, encoding="utf-8") as handle:
            tree = ast.parse(handle.read(), path)
        name = _constant(tree, "NAME") or info.name
        table[name] = (f"{commands.__name__}.{info.name}", _constant(tree, "HELP") or "")
    return dict(sorted(table.items()))


def build_parser(command: str | None = "*") -> argparse.ArgumentParser:
    """The argument parser; only ``command`` gets its arguments (``"*"``: every command)."""
    parser = _Parser(prog=PROG, description="Benchmark QUBO/Ising solvers on facet-orientation instances.")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module_name, text) in command_table().items():
        cmd = sub.add_parser(name, help=text, description=text)
        if command in ("*", name):
            module = importlib.import_module(module_name)
            module.add_arguments(cmd)
            cmd.set_defaults(_main=module.main)
    return parser


def _requested_command(argv: list) -> str | None:
    """The first word that is not an option: the subcommand (the global options take no value)."""
    for word in argv:
        if not word.startswith("-"):
            return word
    return None


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


def _report_warnings(caught) -> None:
    """Warnings of a command that succeeded, each distinct one once, on one line."""
    seen = set()
    for item in caught:
        text = f"{item.category.__name__}: {_one_line(item.message)}"
        if text not in seen:
            seen.add(text)
            print(f"{PROG}: warning: {text}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(_requested_command(argv))
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT_ERROR
    if args.command is None:
        parser.print_help()
        return EXIT_INPUT_ERROR
    # Numerical warnings are held back: when the command fails, its one-line error must not
    # arrive after a screenful of RuntimeWarnings; when it succeeds, each is shown once.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            code = int(args._main(args) or 0)
        except KeyboardInterrupt:
            print(f"{PROG}: interrupted", file=sys.stderr)
            return 130
        except (ValueError, OSError, KeyError) as exc:
            if args.debug:
                raise
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_INPUT_ERROR
        except MemoryError as exc:
            if args.debug:
                raise
            detail = _one_line(exc) if str(exc) else "not enough memory"
            print(f"{PROG}: error: out of memory: {detail}", file=sys.stderr)
            return EXIT_INPUT_ERROR
        except Exception as exc:  # an internal bug: still one line unless --debug
            if args.debug:
                raise
            print(f"{PROG}: internal error: {type(exc).__name__}: {_one_line(exc)} (rerun with --debug)",
                  file=sys.stderr)
            return EXIT_INTERNAL_ERROR
    _report_warnings(caught)
    return code


if __name__ == "__main__":
    sys.exit(main())
