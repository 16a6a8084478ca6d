"""The sandbox's time rules: the one hard wall-clock limit of a run with a time limit, and the set-up limit."""

from __future__ import annotations

__all__ = ["DEFAULT_SETUP_LIMIT", "HARD_LIMIT_FACTOR", "HARD_LIMIT_GRACE", "NO_TIME_LIMIT_HARD_LIMIT", "hard_limit"]

#: Seconds a worker may take to start, build the solver and warm it up (JIT compilation).
DEFAULT_SETUP_LIMIT = 300.0
#: A run given T seconds is killed ``HARD_LIMIT_FACTOR * T + HARD_LIMIT_GRACE`` seconds after it
#: starts: room for a solver that checks its clock coarsely and for building its model.
HARD_LIMIT_FACTOR = 2.0
HARD_LIMIT_GRACE = 30.0
#: The hard limit of a run without a time limit (seconds).
NO_TIME_LIMIT_HARD_LIMIT = 600.0


def hard_limit(time_limit: float | None) -> float:
    """Seconds after the start of a run at which its worker is killed.

    Parameters
    ----------
    time_limit : float or None
        The run's time limit in seconds (None: no time limit).

    Returns
    -------
    float
        ``2 T + 30`` for a time limit T, :data:`NO_TIME_LIMIT_HARD_LIMIT` without one.
    """
    if time_limit is None:
        return NO_TIME_LIMIT_HARD_LIMIT
    return HARD_LIMIT_FACTOR * float(time_limit) + HARD_LIMIT_GRACE
