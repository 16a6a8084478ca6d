"""Checks on the files a command is asked to read or write, made before anything is read or computed.

One home for the rule "no command destroys data it was not asked to write": an output may not
resolve to one of the command's inputs (symbolic links followed, hard links recognised by device
and inode), and its directory must exist, so that the error names the path the user typed rather
than a temporary file next to it.
"""

from __future__ import annotations

import os

from qubo_bench.errors import InputError

__all__ = ["same_file", "check_output", "check_input"]


def check_input(path) -> str:
    """``path`` as a string, once it names an existing regular file (else one :class:`InputError`)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if not os.path.isfile(path):
        raise InputError(f"{path}: not a regular file")
    return path


def same_file(a, b) -> bool:
    """True when paths ``a`` and ``b`` name the same existing file (links followed)."""
    try:
        return os.path.samefile(a, b)
    except (OSError, ValueError):  # either one missing or unreadable: not the same file
        return False


def check_output(output, inputs=(), *, what: str = "output", directory: bool = False) -> None:
    """Refuse an ``output`` that is one of ``inputs`` or that lies in a missing directory.

    Parameters
    ----------
    output : path
        The file (or, with ``directory``, the directory) the command will write.
    inputs : iterable of path or None
        Files the command reads; None entries are ignored.
    what : str
        How the output is called in the message (``"-o"``, ``"--db"``, ...).
    directory : bool
        ``output`` is a directory the command creates or fills (``report -o DIR``): it may exist
        as a directory (missing parents are created), but it may not be one of the inputs.

    Raises
    ------
    InputError
        ``OUT: refusing to overwrite the input IN with -o (...)`` or ``OUT: directory D does not
        exist``.
    """
    output = os.fspath(output)
    for source in inputs:
        if source is None:
            continue
        source = os.fspath(source)
        if same_file(output, source):
            detail = "" if os.path.abspath(output) == os.path.abspath(source) else " (the same file through a link)"
            raise InputError(f"{output}: refusing to overwrite the input {source} with {what}{detail}; "
                             "choose another output path")
    if directory:  # created with its parents, like mkdir -p
        if os.path.exists(output) and not os.path.isdir(output):
            raise InputError(f"{output}: exists and is not a directory")
        return
    if os.path.isdir(output):
        raise InputError(f"{output}: is a directory; {what} needs a file path")
    parent = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(parent):
        raise InputError(f"{output}: directory {os.path.dirname(output) or parent} does not exist")
