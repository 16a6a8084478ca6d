"""A fake clock for time limits without wall-clock luck (``Deadline.clock`` in the solver tests)."""


class SteppingClock:
    """Advances ``step`` seconds per reading, from 0."""

    def __init__(self, step):
        self.now, self.step = 0.0, step

    def __call__(self):
        self.now += self.step
        return self.now
