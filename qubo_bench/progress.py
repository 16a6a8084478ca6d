"""Progress on stderr that never stays in front of an error: one status line, drawn on a terminal only.

On a terminal the line is rewritten in place (carriage return, erase to the end of the line) and
erased when the work ends, whether it succeeded or failed: what remains on the screen is the
command's result or its one error line. When stderr is not a terminal (a pipe, a log file, a test)
nothing is drawn. ``run``'s tqdm bars follow the same rule (:func:`draw_progress`).
"""

from __future__ import annotations

import contextlib
import sys

__all__ = ["draw_progress", "status_line"]


def draw_progress(stream=None) -> bool:
    """Whether progress is drawn on ``stream`` (default stderr): only when it is a terminal."""
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


@contextlib.contextmanager
def status_line(enabled: bool = True, stream=None):
    """A ``progress(text)`` callable for the duration of a ``with`` block (None when not drawn).

    Parameters
    ----------
    enabled : bool
        False (``--quiet``): yields None.
    stream : file, optional
        Default stderr; nothing is drawn unless it is a terminal.

    Yields
    ------
    callable or None
        ``progress(text)`` replaces the status line with ``text``; the line is erased on exit.
    """
    stream = sys.stderr if stream is None else stream
    if not (enabled and draw_progress(stream)):
        yield None
        return
    drawn = False

    def progress(text: str) -> None:
        nonlocal drawn
        stream.write("\r" + " ".join(str(text).split()) + "\x1b[K")
        stream.flush()
        drawn = True

    try:
        yield progress
    finally:
        if drawn:
            stream.write("\r\x1b[K")
            stream.flush()
