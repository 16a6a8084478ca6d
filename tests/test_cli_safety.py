"""No command destroys or alters a file it was not asked to write (issue 10 §1).

Every command refuses an output that resolves to one of its inputs (by the same path, a symbolic
link or a hard link), in one line with exit status 2. Readers open the store read-only, and any
file that is not a qubo-bench store of this schema is left byte for byte as it was.
"""

import hashlib
import os
import sqlite3

import pytest

from qubo_bench.results.store import ResultStore
from qubo_bench.results.sql_schema import SCHEMA_VERSION
from qubo_bench.cli import main

TINY = """
[campaign]
name = "tiny"
time_limit = 2
warmup = false

[[instances]]
family = "random_ising"
grid = { n = [3, 4] }

[[solvers]]
name = "campaign_solvers:InstantSolver"
"""

OBJ = """# a comment
mtllib box.mtl
v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vt 0 0
vn 0 0 1
usemtl red
f 1/1/1 3/1/1 2/1/1
f 1/1/1 2/1/1 4/1/1
f 1/1/1 4/1/1 3/1/1
f 2/1/1 3/1/1 4/1/1
"""


def _digest(path) -> str:
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1, err
    return err


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    folder = tmp_path_factory.mktemp("store")
    (folder / "tiny.toml").write_text(TINY)
    db = folder / "R.sqlite"
    assert main(["run", str(folder / "tiny.toml"), "--db", str(db), "--quiet", "--workers", "1"]) == 0
    return db


@pytest.fixture
def files(tmp_path):
    (tmp_path / "M.obj").write_text(OBJ)
    assert main(["generate", "gaps3d", "--faces", "80", "--patches", "2", "-o", str(tmp_path / "S.npz")]) == 0
    return tmp_path


def _aliases(tmp_path, target, how):
    """``target`` itself, a symbolic link to it, or a hard link to it."""
    if how == "same":
        return target
    alias = tmp_path / f"alias-{how}{target.suffix}"
    (os.symlink if how == "symlink" else os.link)(target, alias)
    return alias


@pytest.mark.parametrize("how", ["same", "symlink", "hardlink"])
@pytest.mark.parametrize("command", [
    lambda i, o: ["assemble", i, "-o", o],
    lambda i, o: ["export", i, "-o", o],
], ids=["assemble", "export-geometry"])
def test_geometry_commands_refuse_to_overwrite_their_input(files, capsys, how, command):
    for name in ("S.npz", "M.obj"):
        target = files / name
        before = _digest(target)
        capsys.readouterr()
        output = _aliases(files, target, how)
        assert main(command(str(target), str(output))) == 2
        assert "refusing to overwrite the input" in _error(capsys)
        assert _digest(target) == before
        if how != "same":
            os.unlink(output)


@pytest.mark.parametrize("how", ["same", "symlink", "hardlink"])
def test_export_and_report_refuse_to_overwrite_the_database(store, tmp_path, capsys, how):
    before = _digest(store)
    output = _aliases(tmp_path, store, how) if how != "hardlink" else None
    if how == "hardlink":  # a hard link must live on the same file system as the store
        output = store.parent / f"hard-{os.getpid()}.sqlite"
        if not output.exists():
            os.link(store, output)
    try:
        capsys.readouterr()
        assert main(["export", "--db", str(store), "-o", str(output)]) == 2
        assert "refusing to overwrite the input" in _error(capsys)
        assert main(["report", "--db", str(store), "-o", str(output), "--no-gallery"]) == 2
        assert "refusing to overwrite the input" in _error(capsys)
        assert _digest(store) == before
    finally:
        if how == "hardlink":
            os.unlink(output)


def test_generate_refuses_to_overwrite_its_base_mesh(files, capsys):
    base = files / "base.npz"
    os.link(files / "S.npz", base)
    before = _digest(base)
    assert main(["generate", "gaps3d", "--mesh", str(base), "-o", str(base)]) == 2
    assert "refusing to overwrite the input" in _error(capsys)
    assert _digest(base) == before


def test_run_refuses_a_db_that_is_its_campaign_file(tmp_path, capsys):
    campaign = tmp_path / "c.toml"
    campaign.write_text(TINY)
    before = _digest(campaign)
    assert main(["run", str(campaign), "--db", str(campaign)]) == 2
    assert "refusing to overwrite the input" in _error(capsys)
    assert _digest(campaign) == before


def _foreign_files(folder):
    empty = folder / "empty.sqlite"
    empty.write_bytes(b"")
    text = folder / "text.sqlite"
    text.write_text("a,b\n1,2\n")
    foreign = folder / "foreign.sqlite"
    with sqlite3.connect(foreign) as conn:
        conn.execute("CREATE TABLE customers (id INTEGER, name TEXT)")
        conn.execute("INSERT INTO customers VALUES (1, 'x')")
    conn.close()
    newer = folder / "newer.sqlite"
    with ResultStore(newer):
        pass
    with sqlite3.connect(newer) as conn:
        conn.execute("UPDATE schema SET version = ?", (SCHEMA_VERSION + 1,))
        conn.execute("PRAGMA journal_mode=DELETE")
    conn.close()
    return {"empty": empty, "text": text, "foreign": foreign, "newer": newer}


@pytest.mark.parametrize("kind", ["empty", "text", "foreign", "newer"])
def test_readers_leave_anything_but_a_store_unchanged(tmp_path, capsys, kind):
    path = _foreign_files(tmp_path)[kind]
    listing = sorted(os.listdir(tmp_path))
    before = _digest(path)
    for argv in (["export", "--db", str(path)],
                 ["export", "--db", str(path), "-o", str(tmp_path / "out.csv")],
                 ["report", "--db", str(path), "-o", str(tmp_path / "rep"), "--no-gallery"]):
        assert main(argv) == 2
        err = _error(capsys)
        assert str(path) in err
        expected = {"empty": "empty file", "text": "not an SQLite file", "foreign": "something else",
                    "newer": "newer qubo-bench"}[kind]
        assert expected in err
        assert _digest(path) == before
        assert sorted(os.listdir(tmp_path)) == listing  # no -wal, -shm, output or report directory


@pytest.mark.parametrize("kind", ["text", "foreign", "newer"])
def test_run_refuses_a_foreign_database(tmp_path, capsys, kind):
    path = _foreign_files(tmp_path)[kind]
    (tmp_path / "tiny.toml").write_text(TINY)
    before = _digest(path)
    for extra in ([], ["--dry-run"]):
        assert main(["run", str(tmp_path / "tiny.toml"), "--db", str(path), "--quiet", *extra]) == 2
        _error(capsys)
        assert _digest(path) == before


def test_run_initialises_an_empty_file(tmp_path, capsys):
    path = _foreign_files(tmp_path)["empty"]
    (tmp_path / "tiny.toml").write_text(TINY)
    assert main(["run", str(tmp_path / "tiny.toml"), "--db", str(path), "--quiet", "--workers", "1"]) == 0
    with ResultStore(path, readonly=True) as opened:
        assert opened.count_runs() == 2


def test_readers_open_the_store_read_only(store, tmp_path):
    os.chmod(store, 0o444)
    try:
        with ResultStore(store, readonly=True) as opened:
            assert opened.count_runs() == 2
            with pytest.raises(sqlite3.OperationalError):
                opened._conn.execute("DELETE FROM runs")
    finally:
        os.chmod(store, 0o644)


def test_report_reference_must_be_a_solver_of_the_store(store, tmp_path, capsys):
    assert main(["report", "--db", str(store), "-o", str(tmp_path / "rep"), "--reference", "nosuch"]) == 2
    assert "--reference 'nosuch' is not a solver" in _error(capsys)
    assert not (tmp_path / "rep").exists()


@pytest.mark.parametrize("argv", [
    lambda f: ["assemble", str(f / "S.npz"), "-o", str(f / "missing" / "S.energy.npz")],
    lambda f: ["export", str(f / "S.npz"), "-o", str(f / "missing" / "S.obj")],
    lambda f: ["generate", "gaps3d", "-o", str(f / "missing" / "G.npz")],
], ids=["assemble", "export", "generate"])
def test_output_into_a_missing_directory_names_the_users_path(files, capsys, argv):
    args = argv(files)
    capsys.readouterr()
    assert main(args) == 2
    err = _error(capsys)
    assert f"{args[-1]}: directory {files / 'missing'} does not exist" in err and ".tmp" not in err


def test_exporting_a_store_leaves_it_and_its_folder_as_they_were(store, capsys):
    listing = sorted(os.listdir(store.parent))
    before = _digest(store)
    assert main(["export", "--db", str(store)]) == 0
    assert capsys.readouterr().out.count("\n") == 3  # header and two runs
    assert _digest(store) == before and sorted(os.listdir(store.parent)) == listing
