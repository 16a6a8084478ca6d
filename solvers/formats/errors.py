"""The error every problem-file reader raises."""

from __future__ import annotations

__all__ = ["ProblemFileError"]


class ProblemFileError(ValueError):
    """A problem file that cannot be read: malformed, non-symmetric, NaN, bad index.

    A ``ValueError``, so the CLI prints it as one line.
    """
