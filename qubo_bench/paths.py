"""Checks on the files a command is asked to read or write, made before anything is read or computed.

One home for the rule "no command destroys data it was not asked to write": an output may not
resolve to one of the command's inputs, nor to a file that belongs to an input (an SQLite store's
``-wal``, ``-shm`` and ``-journal``, an OBJ's material libraries), whether by the same path, a
symbolic link or a hard link (recognised by device and inode); and its directory must exist, so
that the error names the path the user typed rather than a temporary file next to it.
"""

from __future__ import annotations

import os
import re

from qubo_bench.errors import InputError

__all__ = ["same_file", "companions", "check_output", "check_input", "read_text_file", "make_output_directory",
           "output_format"]

#: Files SQLite keeps beside a database, by suffix, and what they are called in messages.
SQLITE_COMPANIONS = (("-wal", "write-ahead log"), ("-shm", "shared-memory index"), ("-journal", "rollback journal"))
_MTLLIB = re.compile(rb"^[ \t]*mtllib[ \t]+(.+?)[ \t]*$", re.MULTILINE)


def check_input(path) -> str:
    """``path`` as a string, once it names an existing regular file (else one :class:`InputError`)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if not os.path.isfile(path):
        raise InputError(f"{path}: not a regular file")
    return path


def read_text_file(path, what: str) -> str:
    """The UTF-8 text of ``path``; a missing, unreadable or undecodable file is one :class:`InputError`.

    ``what`` names the file in the message (``"campaign file"``, ``"library spec"``).
    """
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such {what}")
    try:
        with open(path, encoding="utf-8") as handle:
            return handle.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: unreadable {what} ({exc})") from None


def same_file(a, b) -> bool:
    """True when paths ``a`` and ``b`` name the same file: the same existing file (links followed,
    hard links by device and inode) or, when one does not exist yet, the same resolved path."""
    try:
        if os.path.samefile(a, b):
            return True
    except (OSError, ValueError):  # either one missing or unreadable: compare where they point
        pass
    try:
        return os.path.realpath(a) == os.path.realpath(b)
    except (OSError, ValueError):
        return False


def _material_libraries(path: str) -> list:
    """The ``mtllib`` files an OBJ names, as paths beside it (none when it cannot be read)."""
    try:
        with open(path, "rb") as handle:
            text = handle.read()
    except OSError:
        return []
    folder = os.path.dirname(path)
    names = []
    for match in _MTLLIB.finditer(text):
        name = match.group(1).decode("utf-8", "replace").strip()
        if name:
            names.append(os.path.join(folder, name))
    return names


def companions(path) -> list:
    """``(file, what it is)`` for every file that belongs to the input ``path`` besides itself.

    An SQLite database's ``-wal``, ``-shm`` and ``-journal`` (for any input: overwriting a
    write-ahead log loses the runs that are only in it), and an OBJ's ``mtllib`` material libraries.
    The files need not exist.
    """
    path = os.fspath(path)
    found = [(path + suffix, f"the {what} of") for suffix, what in SQLITE_COMPANIONS]
    if path.lower().endswith(".obj") and os.path.isfile(path):
        found += [(name, "a material library of") for name in _material_libraries(path)]
    return found


def check_output(output, inputs=(), *, what: str = "output", directory: bool = False) -> None:
    """Refuse an ``output`` that is one of ``inputs`` or belongs to one, or lies in a missing directory.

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
        ``OUT: refusing to overwrite the input IN with -o (...)``, ``OUT: refusing to overwrite
        IN-wal, the write-ahead log of the input IN, ...`` (any of :func:`companions`), or ``OUT:
        directory D does not exist``.
    """
    output = os.fspath(output)
    if not output.strip():
        raise InputError(f"{what} needs a file name, got an empty one")
    for source in inputs:
        if source is None:
            continue
        source = os.fspath(source)
        if same_file(output, source):
            detail = "" if os.path.abspath(output) == os.path.abspath(source) else " (the same file through a link)"
            raise InputError(f"{output}: refusing to overwrite the input {source} with {what}{detail}; "
                             "choose another output path")
        for companion, relation in companions(source):
            if same_file(output, companion):
                raise InputError(f"{output}: refusing to overwrite {companion}, {relation} the input {source}, "
                                 f"with {what}; choose another output path")
    if directory:  # created with its parents, like mkdir -p
        if os.path.exists(output) and not os.path.isdir(output):
            raise InputError(f"{output}: exists and is not a directory")
        return
    if os.path.isdir(output):
        raise InputError(f"{output}: is a directory; {what} needs a file path")
    parent = os.path.dirname(os.path.abspath(output))
    if not os.path.isdir(parent):
        raise InputError(f"{output}: directory {os.path.dirname(output) or parent} does not exist")


def make_output_directory(path, *, what: str = "-o") -> None:
    """Create the output directory ``path`` (with its parents) before any work, or fail in one line."""
    path = os.fspath(path)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{path}: cannot create the {what} directory ({exc.strerror or exc})") from None


#: Suffixes that name a format some qubo-bench command reads or writes: a file named so in another
#: format would be misread later, so a writer refuses the mismatch.
KNOWN_SUFFIXES = frozenset({"npz", "bqm", "bqp", "orlib", "mqlib", "csv", "json", "sqlite", "db", "toml",
                            "obj", "off", "ply", "stl", "glb", "gltf", "svg", "dxf", "mtl"})


def output_format(output, given: str | None, by_suffix: dict, *, what: str = "--format") -> str:
    """The format to write ``output`` in: ``given``, or the one its suffix names; a mismatch refused.

    Parameters
    ----------
    output : path
    given : str or None
        The format asked for (``--format``); None: the suffix decides.
    by_suffix : dict
        Suffix (lower case, no dot) -> the format it names, for this writer.

    Raises
    ------
    InputError
        ``given`` is None and the suffix names none of the writer's formats, or the suffix names a
        format (any of :data:`KNOWN_SUFFIXES`) other than ``given``.
    """
    output = os.fspath(output)
    suffix = os.path.splitext(output)[1].lower().lstrip(".")
    implied = by_suffix.get(suffix)
    if given is None:
        if implied is None:
            names = ", ".join(f".{k}" for k in by_suffix)
            raise InputError(f"{output}: the suffix names none of the formats written here ({names}); "
                             f"rename the file or give {what}")
        return implied
    if implied not in (None, given) or (implied is None and suffix in KNOWN_SUFFIXES):
        raise InputError(f"{output}: a .{suffix} name for {what} {given}; name the file for its format "
                         "(or choose the format the name says)")
    return given
