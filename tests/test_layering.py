"""The package layering of docs/architecture.md, read from the source (the AST of every module).

assembly and solvers are the numerical core and import nothing above them. Inside ``qubo_bench``
the modules sit on floors, one ordered list (:data:`FLOORS`), and every import points down or
stays on its floor: errors → instance → patches → energy_model → scoring → results → orienters →
sandbox → campaign → library → report → reproduce → commands. The report reads a results store and runs
nothing (no campaign runner, no solver, not the paper's reproduction); no module imports itself
through a chain of others.
"""

from __future__ import annotations

import ast
import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("assembly", "solvers", "qubo_bench")


def _module_name(path: str) -> str:
    rel = os.path.relpath(path, ROOT)[:-3].replace(os.sep, ".")
    return rel[: -len(".__init__")] if rel.endswith(".__init__") else rel


def _modules() -> dict:
    """``module name -> path`` of every .py file under the three packages."""
    found = {}
    for package in PACKAGES:
        for directory, _, files in os.walk(os.path.join(ROOT, package)):
            for name in files:
                if name.endswith(".py"):
                    path = os.path.join(directory, name)
                    found[_module_name(path)] = path
    return found


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The longest prefix of ``name`` that is one of our modules (None: outside the project)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in MODULES:
            return candidate
        parts.pop()
    return None


def _imports(module: str) -> dict:
    """``imported module -> first line`` for every import in ``module`` (lazy ones included)."""
    path = MODULES[module]
    tree = ast.parse(open(path, encoding="utf-8").read(), filename=path)
    is_package = path.endswith("__init__.py")
    package = module if is_package else module.rpartition(".")[0]
    out = {}
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            # "from pkg import sub" imports the submodule pkg.sub when there is one.
            names = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in MODULES else base for alias in node.names]
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                out.setdefault(target, node.lineno)
    return out


GRAPH = {module: _imports(module) for module in MODULES}


def _violations(source_prefix: str, forbidden) -> list:
    bad = []
    for module, targets in GRAPH.items():
        if module == source_prefix or module.startswith(source_prefix + "."):
            for target, line in targets.items():
                if any(target == f or target.startswith(f + ".") for f in forbidden):
                    bad.append(f"{MODULES[module]}:{line} imports {target}")
    return sorted(bad)


def test_the_walk_sees_the_packages():
    assert {"solvers.base", "assembly.boundary", "qubo_bench.report.build", "qubo_bench.cli"} <= set(MODULES)
    assert "solvers.problem" in GRAPH["solvers.base"]  # the graph has edges


#: The floors of ``qubo_bench``, lowest first: (floor, module prefixes). A module is on the floor of
#: its longest matching prefix; the package ``qubo_bench`` itself is on the lowest.
FLOORS = [
    ("errors", ["qubo_bench", "qubo_bench.errors", "qubo_bench.values", "qubo_bench.extras", "qubo_bench.paths",
                "qubo_bench.orienter_names", "qubo_bench.solver_template"]),
    ("instance", ["qubo_bench.instance", "qubo_bench.mesh_measures", "qubo_bench.mesh_formats",
                  "qubo_bench.geometry_io", "qubo_bench.real_meshes"]),
    ("patches", ["qubo_bench.patches", "qubo_bench.orientation", "qubo_bench.generators"]),
    ("energy_model", ["qubo_bench.energy_model", "qubo_bench.sign_aware", "qubo_bench.problem_files"]),
    ("scoring", ["qubo_bench.scoring"]),
    ("results", ["qubo_bench.results"]),
    ("orienters", ["qubo_bench.orienters"]),
    ("sandbox", ["qubo_bench.sandbox"]),
    ("campaign", ["qubo_bench.campaign"]),
    ("library", ["qubo_bench.library"]),
    ("report", ["qubo_bench.report"]),
    ("reproduce", ["qubo_bench.reproduce"]),
    ("commands", ["qubo_bench.commands", "qubo_bench.cli", "qubo_bench.__main__"]),
]


def floor_of(module: str) -> int | None:
    """Index in :data:`FLOORS` of the module's longest matching prefix (None: not in qubo_bench)."""
    best, length = None, -1
    for index, (_, prefixes) in enumerate(FLOORS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > length:
                best, length = index, len(prefix)
    return best


def _upward_imports(graph) -> list:
    bad = []
    for module, targets in graph.items():
        here = floor_of(module)
        for target, line in targets.items():
            there = floor_of(target)
            if here is not None and there is not None and there > here:
                where = os.path.relpath(MODULES[module], ROOT).replace(os.sep, "/") if module in MODULES else module
                bad.append(f"{where}:{line} imports {target} "
                           f"(floor {FLOORS[here][0]} imports floor {FLOORS[there][0]})")
    return sorted(bad)


def test_every_module_of_qubo_bench_has_a_floor():
    assert [m for m in MODULES if m.startswith("qubo_bench") and floor_of(m) is None] == []
    assert [name for name, _ in FLOORS] == ["errors", "instance", "patches", "energy_model", "scoring", "results",
                                            "orienters", "sandbox", "campaign", "library", "report", "reproduce",
                                            "commands"]


def test_every_import_points_down():
    assert _upward_imports(GRAPH) == []


def test_an_upward_import_is_found():
    graph = {"qubo_bench.scoring.metrics": {"qubo_bench.campaign.runner": 3}, "qubo_bench.report.build": {
        "qubo_bench.results.scored": 5}}
    assert _upward_imports(graph) == [
        "qubo_bench/scoring/metrics.py:3 imports qubo_bench.campaign.runner (floor scoring imports floor campaign)"]


def test_scoring_imports_nothing_from_campaign_or_results():
    assert _violations("qubo_bench.scoring", ("qubo_bench.campaign", "qubo_bench.results")) == []


def test_solvers_import_nothing_from_assembly_or_qubo_bench():
    assert _violations("solvers", ("assembly", "qubo_bench")) == []


def test_assembly_imports_nothing_from_solvers_or_qubo_bench():
    assert _violations("assembly", ("solvers", "qubo_bench")) == []


def test_report_runs_nothing():
    assert _violations("qubo_bench.report", ("qubo_bench.campaign.runner", "solvers", "qubo_bench.reproduce",
                                             "qubo_bench.orienters.evaluate")) == []


def _cycles() -> list:
    """Every strongly connected component of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles():
    assert _cycles() == []


def test_a_cycle_is_found():
    """The cycle finder itself: two modules importing each other are one cycle."""
    saved = {k: dict(v) for k, v in GRAPH.items()}
    try:
        GRAPH["solvers.base"]["solvers.result"] = 1
        GRAPH["solvers.result"]["solvers.base"] = 1
        assert any({"solvers.base", "solvers.result"} <= set(c) for c in _cycles())
    finally:
        GRAPH.clear()
        GRAPH.update(saved)
