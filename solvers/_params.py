"""The old private name of :mod:`solvers.params`, kept so that imports of it keep working."""

from solvers.params import *  # noqa: F401,F403
from solvers.params import __all__  # noqa: F401
