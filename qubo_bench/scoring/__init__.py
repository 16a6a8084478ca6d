"""Scores for benchmark runs: optimality gaps, success, time to solution, ground-truth accuracy.

Everything here works on plain records (dicts, as stored one per run by
:mod:`qubo_bench.results.store`) and returns plain rows (lists of dicts). The package is cut by
job; this module re-exports every public name, so ``scoring.score_runs`` etc. keep working:

- :mod:`.metrics`: per-run quantities (energy scale and tolerance, relative gap, success, TTS99);
- :mod:`.traces`: time to target from the anytime traces (search time, set-up apart), the budget
  of a run, and the TTS99 of time-budget runs from their traces;
- :mod:`.truth`: ground-truth accuracy of one orientation;
- :mod:`.sizes`: nominal sizes, and whether budgets follow the size (grouping);
- :mod:`.aggregation`: reference optima and the tables across runs;
- :mod:`.run_problems`: failed, error and killed runs, overruns and dropped claims per solver, with
  their messages;
- :mod:`.text`: the terminal table (``qubo-bench run``'s summary).

Definitions are in each module's docstring and in MATH.md §8.
"""

from qubo_bench.scoring import aggregation, metrics, run_problems, sizes, text, traces, truth
from qubo_bench.scoring.aggregation import *  # noqa: F401,F403
from qubo_bench.scoring.metrics import *  # noqa: F401,F403
from qubo_bench.scoring.run_problems import *  # noqa: F401,F403
from qubo_bench.scoring.sizes import *  # noqa: F401,F403
from qubo_bench.scoring.text import *  # noqa: F401,F403
from qubo_bench.scoring.traces import *  # noqa: F401,F403
from qubo_bench.scoring.truth import *  # noqa: F401,F403

__all__ = [*aggregation.__all__, *metrics.__all__, *run_problems.__all__, *sizes.__all__, *text.__all__,
           *traces.__all__,
           *truth.__all__]
