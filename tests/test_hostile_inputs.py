"""Hostile and careless inputs, one row each: the command, its input, exit status 2 and one line (issue 23).

Every row runs ``qubo_bench.cli.main`` in this process on files made by the fixture and checks:
the exit status, that stderr is exactly one ``qubo-bench: error: ...`` line holding the expected
words (the file or option at fault), that no traceback or progress line came before it, and that
the folder is byte for byte as it was: no input changed, and no output, store, ``-wal`` or
``-shm`` left behind by a command that failed. benchmarks/hostile_inputs.py tries a few hundred
variants of the same kinds in subprocesses.
"""

from __future__ import annotations

import hashlib
import os
import sqlite3

import numpy as np
import pytest

from qubo_bench.cli import main

OBJ = """mtllib tet.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
f 1 3 2
f 1 2 4
f 1 4 3
f 2 3 4
"""

CAMPAIGN_HEAD = """
[campaign]
name = "hostile"
time_limit = 2
warmup = false
"""
RANDOM = """
[[instances]]
family = "random_ising"
params = { n = 4 }
"""
SOLVER = """
[[solvers]]
name = "exhaustive"
"""


def _campaign(*parts) -> str:
    return CAMPAIGN_HEAD + "".join(parts)


CAMPAIGNS = {
    "min_above_max.toml": _campaign(RANDOM, SOLVER, "min_n = 50\nmax_n = 10\n"),
    "repeated_seeds.toml": _campaign(RANDOM, SOLVER, "seeds = [3, 3]\n"),
    "repeated_instance_seeds.toml": _campaign(RANDOM, "seeds = [1, 1]\n", SOLVER),
    "repeated_grid.toml": _campaign('[[instances]]\nfamily = "random_ising"\ngrid = { n = [4, 4] }\n', SOLVER),
    "label_with_grid.toml": _campaign(RANDOM, SOLVER, 'label = "mine"\ngrid = { num_threads = [1, 2] }\n'),
    "negative_faces.toml": _campaign('[[instances]]\nfamily = "gaps3d"\nparams = { faces = -5 }\n', SOLVER),
    "negative_n.toml": _campaign('[[instances]]\nfamily = "random_ising"\nparams = { n = -3 }\n', SOLVER),
    "csv_problem.toml": _campaign('[[instances]]\nproblems = ["table.csv"]\n', SOLVER),
    "nan_bqm_problem.toml": _campaign('[[instances]]\nproblems = ["nan.bqm"]\n', SOLVER),
    "orlib_index_0.toml": _campaign('[[instances]]\nproblems = ["two.bqp"]\nindex = [0]\n', SOLVER),
    "orlib_index_99.toml": _campaign('[[instances]]\nproblems = ["two.bqp"]\nindex = [99]\n', SOLVER),
    "orlib_no_index.toml": _campaign('[[instances]]\nproblems = ["two.bqp"]\n', SOLVER),
    "good.toml": _campaign(RANDOM, SOLVER),
}


def _make_store(path) -> None:
    """A small results store with one finished run (made directly: no campaign is run)."""
    from qubo_bench.results.store import ResultStore

    with ResultStore(path) as store:
        store.record_instance({"instance_key": "k", "label": "random_ising[n=2,seed=0]", "family": "random_ising",
                               "dim": 0, "n": 2, "n_faces": 0, "has_truth": False})
        store.record_run({"run_key": "r", "campaign": "c", "instance_key": "k", "instance": "random_ising[n=2,seed=0]",
                          "family": "random_ising", "dim": 0, "n": 2, "kind": "solver", "solver": "exhaustive",
                          "solver_name": "exhaustive", "params": "{}", "seed": 0, "time_limit": 1.0, "status": "ok",
                          "energy": -1.0, "spins": [1, -1], "wall_time": 0.01})


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    import dimod
    import scipy.sparse

    d = tmp_path_factory.mktemp("hostile")
    (d / "tet.obj").write_text(OBJ)
    (d / "tet.mtl").write_text("newmtl red\nKd 1 0 0\n")
    os.symlink("tet.obj", d / "link.obj")
    os.link(d / "tet.obj", d / "hard.ply")
    (d / "degenerate.obj").write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    Q = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.savez(d / "e.npz", Q=Q, h=np.zeros(2), offset=0.0)
    data = (d / "e.npz").read_bytes()
    (d / "truncated.npz").write_bytes(data[: len(data) // 2])
    np.savez(d / "h_column.npz", Q=Q, h=np.zeros((2, 1)), offset=0.0)
    np.savez(d / "bool_q.npz", Q=Q.astype(bool), h=np.zeros(2), offset=0.0)
    np.savez(d / "huge.npz", Q=Q * 1e308, h=np.zeros(2), offset=0.0)
    csr = scipy.sparse.csr_matrix(Q)
    sparse = dict(Q_data=csr.data, Q_indices=csr.indices, Q_indptr=csr.indptr, h=np.zeros(2), offset=0.0)
    np.savez(d / "shape_0d.npz", Q_shape=np.array(2), dropped_mass=0.0, **sparse)
    np.savez(d / "mass_array.npz", Q_shape=np.array([2, 2]), dropped_mass=np.array([1.0, 2.0]), **sparse)
    (d / "negative.bqp").write_text("1\n-3 2\n1 2 5\n")
    (d / "two.bqp").write_text("2\n2 1\n1 2 5\n2 1\n1 2 -3\n")
    (d / "table.csv").write_text("a,b\n1,2\n")
    bqm = dimod.BinaryQuadraticModel({0: float("nan"), 1: 1.0}, {(0, 1): 1.0}, 0.0, "SPIN")
    (d / "nan.bqm").write_bytes(bqm.to_file().read())
    for name, text in CAMPAIGNS.items():
        (d / name).write_text(text)
    _make_store(d / "S.sqlite")
    return d


def _snapshot(folder) -> dict:
    """Every file under ``folder`` (links not followed) -> its SHA-256 (or its link target)."""
    state = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = os.path.join(root, name)
            if os.path.islink(path):
                state[path] = "-> " + os.readlink(path)
            elif os.path.isfile(path):
                state[path] = hashlib.sha256(open(path, "rb").read()).hexdigest()
            else:
                state[path] = "dir"
    return state


# (id, argv with {d} for the folder, words the one error line must hold)
CASES = [
    # outputs that are inputs, or files belonging to an input
    ("export-to-wal", ["export", "--db", "{d}/S.sqlite", "-o", "{d}/S.sqlite-wal"], ["S.sqlite-wal", "write-ahead log"]),
    ("export-to-shm", ["export", "--db", "{d}/S.sqlite", "-o", "{d}/S.sqlite-shm"], ["S.sqlite-shm", "shared-memory"]),
    ("export-to-journal", ["export", "--db", "{d}/S.sqlite", "-o", "{d}/S.sqlite-journal"], ["rollback journal"]),
    ("report-into-store", ["report", "--db", "{d}/S.sqlite", "-o", "{d}/S.sqlite"], ["refusing", "S.sqlite"]),
    ("orient-same-path", ["orient", "{d}/tet.obj", "-o", "{d}/tet.obj"], ["refusing", "tet.obj", "-o"]),
    ("orient-dotdot", ["orient", "{d}/tet.obj", "-o", "{d}/../{name}/tet.obj"], ["refusing", "tet.obj"]),
    ("orient-symlink", ["orient", "{d}/tet.obj", "-o", "{d}/link.obj"], ["refusing", "through a link"]),
    ("orient-hardlink", ["orient", "{d}/tet.obj", "-o", "{d}/hard.ply"], ["refusing", "hard.ply", "through a link"]),
    ("orient-symlink-input", ["orient", "{d}/link.obj", "-o", "{d}/tet.obj"], ["refusing", "tet.obj"]),
    ("orient-to-mtl", ["orient", "{d}/tet.obj", "-o", "{d}/tet.mtl"], ["tet.mtl", "material library"]),
    ("export-to-mtl", ["export", "{d}/tet.obj", "-o", "{d}/tet.mtl"], ["tet.mtl", "material library"]),
    ("orient-no-output", ["orient", "{d}/tet.obj"], ["-o OUT", "--in-place"]),
    ("orient-both", ["orient", "{d}/tet.obj", "-o", "{d}/x.obj", "--in-place"], ["not both"]),
    ("orient-in-place-missing", ["orient", "{d}/missing.obj", "--in-place"], ["missing.obj", "no such file"]),
    # writers whose suffix names another format
    ("assemble-obj-name", ["assemble", "{d}/tet.obj", "-o", "{d}/e1.obj"], ["e1.obj", "suffix"]),
    ("assemble-npz-as-bqm", ["assemble", "{d}/tet.obj", "-o", "{d}/e1.npz", "--format", "bqm"], ["e1.npz", "bqm"]),
    ("export-json-as-csv", ["export", "--db", "{d}/S.sqlite", "--format", "json", "-o", "{d}/x.csv"], ["x.csv", "json"]),
    ("export-unknown-suffix", ["export", "--db", "{d}/S.sqlite", "-o", "{d}/x.txt"], ["x.txt", "--format"]),
    # damaged or malformed problem files: one line naming the file
    ("solve-truncated-npz", ["solve", "{d}/truncated.npz", "--solver", "exhaustive"], ["truncated.npz"]),
    ("bound-truncated-npz", ["bound", "{d}/truncated.npz"], ["truncated.npz"]),
    ("solve-0d-shape", ["solve", "{d}/shape_0d.npz", "--solver", "exhaustive"], ["shape_0d.npz", "Q_shape"]),
    ("bound-array-mass", ["bound", "{d}/mass_array.npz"], ["mass_array.npz", "dropped_mass"]),
    ("solve-h-column", ["solve", "{d}/h_column.npz", "--solver", "exhaustive"], ["h_column.npz", "h must have shape (2,)"]),
    ("bound-bool-q", ["bound", "{d}/bool_q.npz"], ["bool_q.npz", "booleans"]),
    ("bound-huge", ["bound", "{d}/huge.npz"], ["huge.npz", "too large"]),
    ("solve-huge", ["solve", "{d}/huge.npz", "--solver", "exhaustive"], ["huge.npz", "too large"]),
    ("solve-nan-bqm", ["solve", "{d}/nan.bqm", "--solver", "exhaustive"], ["nan.bqm", "NaN"]),
    ("solve-negative-count", ["solve", "{d}/negative.bqp", "--solver", "exhaustive"], ["negative.bqp:2", "negative count"]),
    # options
    ("solve-seed-negative", ["solve", "{d}/e.npz", "--solver", "exhaustive", "--seed", "-1"], ["--seed", "2**32", "-1"]),
    ("bound-seed-2**70", ["bound", "{d}/e.npz", "--seed", str(2**70)], ["--seed", "2**32"]),
    ("orient-seed-negative", ["orient", "{d}/tet.obj", "-o", "{d}/x.obj", "--seed", "-1"], ["--seed"]),
    ("generate-seed-negative", ["generate", "gaps3d", "-o", "{d}/g.npz", "--seed", "-1"], ["--seed", "2**63"]),
    ("orient-time-limit-inf", ["orient", "{d}/tet.obj", "-o", "{d}/x.obj", "--time-limit", "inf"], ["--time-limit", "inf"]),
    ("bound-time-limit-nan", ["bound", "{d}/e.npz", "--time-limit", "nan"], ["--time-limit"]),
    ("bound-time-limit-zero", ["bound", "{d}/e.npz", "--time-limit", "0"], ["--time-limit"]),
    ("baseline-with-solver", ["orient", "{d}/tet.obj", "-o", "{d}/x.obj", "--baseline", "rays", "--solver", "neal"],
     ["--solver", "--baseline rays"]),
    ("baseline-with-param", ["orient", "{d}/tet.obj", "-o", "{d}/x.obj", "--baseline", "trimesh", "--param", "a=1"],
     ["--param", "--baseline trimesh"]),
    ("run-empty-db", ["run", "{d}/good.toml", "--db", ""], ["--db", "empty"]),
    # warnings never before the error
    ("orient-degenerate", ["orient", "{d}/degenerate.obj", "-o", "{d}/x.obj"], ["degenerate.obj", "every face is degenerate"]),
    ("report-into-proc", ["report", "--db", "{d}/S.sqlite", "-o", "/proc/qubo-bench-report"], ["/proc/qubo-bench-report"]),
    # campaign files that contradict themselves: file, line and key
    ("campaign-min-above-max", ["run", "{d}/min_above_max.toml", "--db", "{d}/new.sqlite"],
     ["min_above_max.toml: line 13", "min_n", "max_n"]),
    ("campaign-repeated-seeds", ["run", "{d}/repeated_seeds.toml", "--db", "{d}/new.sqlite"],
     ["repeated_seeds.toml: line 13", "seeds", "3 twice"]),
    ("campaign-repeated-instance-seeds", ["run", "{d}/repeated_instance_seeds.toml", "--db", "{d}/new.sqlite"],
     ["line 10", "1 twice"]),
    ("campaign-repeated-grid", ["run", "{d}/repeated_grid.toml", "--db", "{d}/new.sqlite"], ["repeated_grid.toml: line 8", "grid.n", "twice"]),
    ("campaign-label-with-grid", ["run", "{d}/label_with_grid.toml", "--db", "{d}/new.sqlite"],
     ["label_with_grid.toml: line 13", "label", "2 configurations"]),
    # a run that fails while building its instances: one line, no store left
    ("run-negative-faces", ["run", "{d}/negative_faces.toml", "--db", "{d}/new.sqlite"], ["faces", "-5"]),
    ("run-negative-n", ["run", "{d}/negative_n.toml", "--db", "{d}/new.sqlite"], ["n"]),
    ("run-csv-problem", ["run", "{d}/csv_problem.toml", "--db", "{d}/new.sqlite"], ["table.csv"]),
    ("run-nan-bqm", ["run", "{d}/nan_bqm_problem.toml", "--db", "{d}/new.sqlite"], ["nan.bqm", "NaN"]),
    ("run-orlib-index-0", ["run", "{d}/orlib_index_0.toml", "--db", "{d}/new.sqlite"], ["two.bqp", "index"]),
    ("run-orlib-index-99", ["run", "{d}/orlib_index_99.toml", "--db", "{d}/new.sqlite"], ["two.bqp", "99"]),
    ("run-orlib-no-index", ["run", "{d}/orlib_no_index.toml", "--db", "{d}/new.sqlite"], ["two.bqp", "index"]),
]


@pytest.mark.parametrize("argv, words", [pytest.param(a, w, id=i) for i, a, w in CASES])
def test_hostile_input_is_one_line_and_exit_2_and_changes_nothing(folder, capsys, argv, words):
    argv = [a.format(d=folder, name=folder.name) for a in argv]
    before = _snapshot(folder)
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    err = captured.err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err and "internal error" not in err
    for word in words:
        assert word in err, (word, err)
    assert _snapshot(folder) == before


def test_an_unreachable_dask_scheduler_fails_first_and_leaves_no_store(folder, capsys, monkeypatch):
    pytest.importorskip("distributed")
    import qubo_bench.campaign.executors as executors

    monkeypatch.setattr(executors, "DASK_CONNECT_TIMEOUT", 0.5)
    before = _snapshot(folder)
    capsys.readouterr()
    code = main(["run", str(folder / "good.toml"), "--db", str(folder / "dask.sqlite"), "--executor", "dask",
                 "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "tcp://127.0.0.1:1" in err, err
    assert _snapshot(folder) == before


def test_a_store_that_cannot_be_written_leaves_no_wal_or_shm(tmp_path, capsys):
    """A store whose pages past the first are damaged: refused in one line, its folder as it was."""
    path = tmp_path / "damaged.sqlite"
    _make_store(path)
    data = bytearray(path.read_bytes())
    page = int.from_bytes(data[16:18], "big")
    data[page:] = b"\xff" * (len(data) - page)  # every page but the schema page
    path.write_bytes(bytes(data))
    (tmp_path / "good.toml").write_text(_campaign(RANDOM, SOLVER))
    before = _snapshot(tmp_path)
    capsys.readouterr()
    assert main(["run", str(tmp_path / "good.toml"), "--db", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "damaged.sqlite" in err, err
    assert _snapshot(tmp_path) == before


def test_orient_in_place_replaces_the_input_in_its_format(tmp_path, capsys):
    source = tmp_path / "tet.obj"
    flipped = OBJ.replace("f 1 3 2", "f 1 2 3")  # one face inside-out
    source.write_text(flipped)
    os.link(source, tmp_path / "other.obj")
    assert main(["orient", str(source), "--in-place", "--baseline", "trimesh", "--quiet"]) == 0
    text = source.read_text()
    assert text.startswith("mtllib tet.mtl\nv 0 0 0") and "f 1 3 2" in text  # OBJ still, the face fixed
    assert (tmp_path / "other.obj").read_text() == flipped  # a rename: other hard links keep the old file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.obj", "tet.obj"]  # no temporary left


def test_old_store_without_the_natural_key_index(tmp_path, capsys):
    """A store written before the UNIQUE index and the budget column: read as before; written after
    migrating, or refused in one line when it already holds duplicate runs."""
    from qubo_bench.results.sql_schema import NATURAL_KEY_INDEX
    from qubo_bench.results.store import ResultStore

    def old_store(path, duplicates: bool):
        _make_store(path)
        conn = sqlite3.connect(path)
        conn.execute(f"DROP INDEX {NATURAL_KEY_INDEX}")
        conn.execute("ALTER TABLE runs DROP COLUMN budget")
        if duplicates:  # the same run under a second run key
            conn.execute("INSERT INTO runs SELECT 'r2', campaign, instance_key, instance, family, dim, n, kind, solver, "
                         "solver_name, params, seed, time_limit, status, message, energy, spins, wall_time, "
                         "proven_optimal, lower_bound, trace, info, accuracy, accuracy_up_to_flip, truth_mismatch, "
                         "environment_id, finished_at FROM runs WHERE run_key = 'r'")
        conn.commit()
        conn.close()

    clean, dirty = tmp_path / "clean.sqlite", tmp_path / "dirty.sqlite"
    old_store(clean, duplicates=False)
    old_store(dirty, duplicates=True)
    with ResultStore(dirty, readonly=True) as store:
        assert len(store.runs()) == 2
    assert main(["export", "--db", str(dirty), "-o", str(tmp_path / "dirty.csv")]) == 0
    before = _snapshot(tmp_path)
    capsys.readouterr()
    (tmp_path / "good.toml").write_text(_campaign(RANDOM, SOLVER))
    assert main(["run", str(tmp_path / "good.toml"), "--db", str(dirty)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1 duplicate runs" in err and "dirty.sqlite" in err, err
    assert {k: v for k, v in _snapshot(tmp_path).items() if not k.endswith("good.toml")} == before
    with ResultStore(clean) as store:  # migrated: the index is there, and a second row for the run is refused
        row = store.runs()[0]
        assert store.record_run({**row, "run_key": "another"}) is False
    conn = sqlite3.connect(clean)
    assert conn.execute("SELECT COUNT(*) FROM sqlite_master WHERE name = ?", (NATURAL_KEY_INDEX,)).fetchone()[0] == 1
    assert "budget" in {row[1] for row in conn.execute("PRAGMA table_info(runs)")}
    conn.close()


def test_progress_is_drawn_on_a_terminal_only_and_erased():
    import io

    from qubo_bench.progress import status_line

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    pipe, terminal = io.StringIO(), Terminal()
    with status_line(True, pipe) as progress:
        assert progress is None
    with pytest.raises(RuntimeError), status_line(True, terminal) as progress:
        progress("instances 1 of 3")
        raise RuntimeError("a failure")
    assert pipe.getvalue() == "" and terminal.getvalue().endswith("\r\x1b[K")  # erased on failure too
    with status_line(False, terminal) as progress:
        assert progress is None


def test_seed_bounds_agree_with_the_solvers_and_the_campaign():
    from qubo_bench.campaign.spec import INSTANCE_SEED_BOUND, SOLVER_SEED_BOUND
    from solvers.params import SEED_BOUND

    assert SOLVER_SEED_BOUND == SEED_BOUND and INSTANCE_SEED_BOUND == 2**63  # SQLite's signed 64-bit integers
