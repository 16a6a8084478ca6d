"""The plugin template written by ``qubo-bench new-solver NAME``: a package that passes the kit.

:func:`write_solver_template` writes, in a new directory, a ``pyproject.toml`` declaring the
solver under the entry-point group ``qubo_bench.solvers``, the package with a working solver
(a one-flip descent with restarts that reads Q and h, honours the deadline, returns a trace and the
spins of each read), a test running the conformance kit, and a README. The contract the template
follows is docs/solvers.md, "The plugin contract".
"""

from __future__ import annotations

import os
import re

from qubo_bench.errors import InputError

__all__ = ["write_solver_template", "template_files"]

_NAME = re.compile(r"^[a-z][a-z0-9]*(-[a-z0-9]+)*$")

_PYPROJECT = '''[build-system]
requires = ["setuptools>=64"]
build-backend = "setuptools.build_meta"

[project]
name = "{dist}"
version = "0.1.0"
description = "The {name} solver, a qubo-bench plugin"
requires-python = ">=3.10"
dependencies = ["qubo-bench", "numpy"]

# qubo-bench finds the solver here: `qubo-bench solvers` lists it, `--solver {name}` runs it.
[project.entry-points."qubo_bench.solvers"]
{name} = "{package}.solver:{cls}"

[tool.setuptools]
packages = ["{package}"]
'''

_INIT = '''"""The {name} solver (a qubo-bench plugin)."""

from {package}.solver import {cls}

__all__ = ["{cls}"]
'''

_SOLVER = '''"""{name}: steepest one-flip descent from random starts (the qubo-bench template: put your search here).

The plugin contract (docs/solvers.md, "The plugin contract"): parameters are keyword-only,
stored under their names and checked from their hints; ``_solve`` gets the problem, a seed and a
deadline, and returns the best spins, a status, a trace and, for a solver that makes several
reads, the spins of each read. The harness recomputes every energy; it trusts nothing else.
"""

from __future__ import annotations

from typing import Annotated

import numpy as np

from solvers import Solver, SolverOutput
from solvers.params import Range


class {cls}(Solver):
    """Best of ``restarts`` steepest one-flip descents, each from a random start."""

    name = "{name}"
    # exact = True                 # if it proves optimality when it finishes
    # reaches_small_optima = True  # if its defaults always find the optimum for n <= 12
    # accepts_sparse = True        # if it reads a scipy.sparse CSR Q (problem.is_sparse)

    def __init__(self, *, restarts: Annotated[int, Range(minimum=1)] = 20):
        self.restarts = restarts  # checked before __init__ runs: restarts=0, -3, True or "abc" are refused

    def _solve(self, problem, *, seed, deadline):
        Q, h = problem.Q, problem.h  # (n, n) symmetric float64 with its diagonal, (n,) float64 (zeros if none)
        n = problem.n
        diagonal = np.diagonal(Q)
        tolerance = 1e-12 * max(1.0, problem.energy_scale)
        rng = np.random.default_rng(seed)  # every random choice from the seed: same seed, same result
        reads, trace, best, best_energy = [], [], None, np.inf
        status = "ok"
        for _ in range(self.restarts):
            if deadline.expired():
                status = "timeout"  # stopped by the time limit: the best spins so far
                break
            s = rng.choice(np.array([-1, 1], np.int8), size=n)
            field = Q @ s  # (n,): (Qs)_i
            while not deadline.expired():
                # E(s) = s'Qs + h's + offset; flipping spin i changes it by -2 s_i (2 (Qs)_i - 2 Q_ii s_i + h_i)
                change = -2.0 * s * (2.0 * field - 2.0 * diagonal * s + h)
                i = int(np.argmin(change))
                if change[i] >= -tolerance:
                    break
                field -= 2.0 * s[i] * Q[:, i]
                s[i] = -s[i]
            reads.append(s.copy())
            energy = problem.energy(s)  # exact, not the running sum: a trace is never below the final energy
            if energy < best_energy:
                best, best_energy = s.copy(), energy
                trace.append((deadline.elapsed(), energy))  # seconds since the start, best energy by then
        if best is None:  # the limit ended before the first read: any valid spins, said as a timeout
            return SolverOutput(np.ones(n, np.int8), status="timeout", info={{"reads": 0}})
        return SolverOutput(best, status=status, trace=trace, info={{"reads": len(reads)}},
                            read_spins=np.array(reads, dtype=np.int8))
'''

_TEST = '''"""The {name} solver passes qubo-bench's conformance kit (run: python -m pytest)."""

from solvers.testing import parametrize_with_checks

from {package}.solver import {cls}


@parametrize_with_checks([{cls}(), {cls}(restarts=3)])
def test_conformance(solver, check):
    check(solver)
'''

_README = '''# {name}

A solver for [qubo-bench](https://github.com/) written from its plugin template
(`qubo-bench new-solver {name}`). It minimises E(s) = sᵀQs + hᵀs + offset over s ∈ {{−1, +1}}ⁿ;
the template's search is a steepest one-flip descent from `restarts` random starts. Replace it in
`{package}/solver.py`, keeping the contract (docs/solvers.md of qubo-bench, "The plugin contract").

```sh
pip install -e .                 # declares the entry point qubo_bench.solvers: {name}
python -m pytest                 # the conformance kit
qubo-bench solvers               # lists {name}
qubo-bench solve PROBLEM --solver {name} --param restarts=50 --time-limit 5
```

In a campaign:

```toml
[[solvers]]
name = "{name}"
params = {{ restarts = 50 }}
```

Without installing, `--solver {package}/solver.py:{cls}` (a file) or `--solver {package}.solver:{cls}`
(a module, from this directory) run it too.
'''


def template_files(name: str) -> dict:
    """``{relative path: text}`` of the template for the solver ``name`` (lower case, digits, dashes)."""
    if not _NAME.match(name or ""):
        raise InputError(f"solver name {name!r}: use lower-case letters, digits and single dashes, "
                         "starting with a letter (e.g. my-annealer)")
    package = name.replace("-", "_")
    values = {"name": name, "package": package, "dist": f"qubo-bench-{name}",
              "cls": "".join(part.capitalize() for part in name.split("-")) + "Solver"}
    return {
        "pyproject.toml": _PYPROJECT.format(**values),
        "README.md": _README.format(**values),
        f"{package}/__init__.py": _INIT.format(**values),
        f"{package}/solver.py": _SOLVER.format(**values),
        "tests/test_conformance.py": _TEST.format(**values),
    }


def write_solver_template(name: str, directory) -> list:
    """Write the template into ``directory``, which must not exist yet; returns the paths written."""
    files = template_files(name)
    directory = os.fspath(directory)
    if os.path.lexists(directory):
        raise InputError(f"{directory}: already exists; new-solver writes a new directory and changes no file")
    parent = os.path.dirname(os.path.abspath(directory))
    if not os.path.isdir(parent):
        raise InputError(f"{directory}: the directory {parent} does not exist")
    written = []
    for relative, text in files.items():
        path = os.path.join(directory, relative)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "x", encoding="utf-8") as handle:
            handle.write(text)
        written.append(path)
    return written
