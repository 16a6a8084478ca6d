"""Every ``qubo-bench`` command line in README.md's code blocks parses: the subcommand exists and
takes every option and choice the README gives it (parsed with the CLI's own parser, not run),
and ``COMMAND --help`` works for each."""

from __future__ import annotations

import os
import re
import shlex

import pytest

from qubo_bench.cli import UsageError, build_parser, command_table, main

README = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "README.md")


def readme_command_lines(text: str) -> list:
    """The argument lists of the ``qubo-bench ...`` lines in the Markdown's fenced code blocks.

    ``A && qubo-bench ...`` and ``qubo-bench ... # comment`` are cut to the command; a usage
    synopsis (``[--seed S]``, ``A|B``, ``…``) is not a command line and is skipped.
    """
    lines = []
    for block in re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            for part in line.split("&&"):
                part = part.split(" #", 1)[0].strip()
                if not part.startswith("qubo-bench"):
                    continue
                if any(mark in part for mark in ("[", "|", "…", "...")):
                    continue
                lines.append(shlex.split(part)[1:])
    return lines


COMMAND_LINES = readme_command_lines(open(README, encoding="utf-8").read())


def test_the_readme_has_command_lines():
    assert len(COMMAND_LINES) >= 8 and ["run"] in COMMAND_LINES


@pytest.mark.parametrize("argv", COMMAND_LINES, ids=[" ".join(a) for a in COMMAND_LINES])
def test_each_readme_command_line_parses(argv):
    command = next((word for word in argv if not word.startswith("-")), None)
    assert command in command_table(), f"unknown subcommand in README: {argv}"
    build_parser(command).parse_args(argv)  # raises UsageError on an unknown option or an invalid choice


def test_a_wrong_readme_line_would_be_caught():
    bad = readme_command_lines("```bash\nqubo-bench orient m.obj -o o.obj --energy nonsense\n```\n")
    with pytest.raises(UsageError, match="invalid choice"):
        build_parser("orient").parse_args(bad[0])


@pytest.mark.parametrize("command", sorted({next(w for w in a if not w.startswith("-")) for a in COMMAND_LINES}))
def test_each_readme_command_has_help(command, capsys):
    with pytest.raises(SystemExit) as stop:
        main([command, "--help"])
    assert stop.value.code == 0 and capsys.readouterr().out.startswith("usage: qubo-bench " + command)
