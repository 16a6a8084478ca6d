"""Every failure is the documented one line with exit status 2 (issue 10 §3), and start-up is cheap."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.cli import command_table, main
from qubo_bench.errors import InputError

TESTS = os.path.dirname(os.path.abspath(__file__))


def _cli(*args):
    """Run the CLI in a fresh process (warnings and all), returning (code, stdout, stderr)."""
    env = {**os.environ, "PYTHONPATH": TESTS + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run([sys.executable, "-m", "qubo_bench", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=300)
    return done.returncode, done.stdout, done.stderr


def _one_line(err: str) -> str:
    assert err.startswith("qubo-bench: error: ") and err.count("\n") == 1, err
    return err


@pytest.fixture(scope="module")
def instance(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inst")
    assert main(["generate", "gaps3d", "--faces", "80", "--patches", "2", "-o", str(folder / "g.npz")]) == 0
    return folder, dict(np.load(folder / "g.npz"))


@pytest.mark.parametrize("change,message", [
    (lambda d: {**d, "meta": np.array(json.dumps([1, 2]))}, "meta must be a JSON object"),
    (lambda d: {**d, "vertices": d["vertices"] + 1j}, "vertices must be real numbers, got complex numbers"),
    (lambda d: {**d, "vertices": d["vertices"].astype(str)}, "vertices must be real numbers, got text"),
    (lambda d: {**d, "faces": d["faces"].astype(str)}, "face indices must be real numbers, got text"),
    (lambda d: {**d, "vertices": d["vertices"] * 1e200}, "coordinates up to 1e+200 are too large"),
], ids=["meta-list", "complex", "text", "text-faces", "1e200"])
def test_bad_instance_files_are_one_clean_line(instance, change, message):
    folder, arrays = instance
    path = folder / "bad.npz"
    np.savez(path, **change(arrays))
    for command in (["info", path], ["assemble", path, "-o", folder / "out.npz"]):
        code, _, err = _cli(*command)
        assert code == 2 and message in _one_line(err)  # one line: no warning before it


def test_garbage_stl_says_it_is_not_an_stl_file(tmp_path):
    path = tmp_path / "garbage.stl"
    path.write_bytes(bytes(range(256)) * 3)
    code, _, err = _cli("info", path)
    assert code == 2 and "not an STL file" in _one_line(err) and "charset" not in err


def test_huge_eps_is_refused_before_assembly(instance):
    folder, _ = instance
    code, _, err = _cli("assemble", folder / "g.npz", "-o", folder / "e.npz", "--eps", "1e300")
    assert code == 2 and "eps must be at most" in _one_line(err)


@pytest.mark.parametrize("argv,message", [
    (["solve"], "the following arguments are required"),
    (["solve", "p.npz", "--solver", "neal", "--time-limit", "abc"], "invalid float value: 'abc'"),
    (["nosuch"], "invalid choice: 'nosuch'"),
    (["run", "--executor", "mpi"], "invalid choice: 'mpi'"),
    (["--frobnicate"], "unrecognized arguments"),
])
def test_usage_errors_are_one_line_pointing_to_help(capsys, argv, message):
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = _one_line(captured.err)
    assert message in err and "--help')" in err and "usage:" not in captured.err + captured.out


HEAVY = ("numpy", "numba", "scipy", "trimesh", "dimod", "ortools", "matplotlib")


def test_help_and_command_discovery_import_nothing_heavy():
    code = ("import sys; from qubo_bench.cli import build_parser, command_table; "
            "build_parser(None).format_help(); table = command_table(); "
            f"print(len(table), [m for m in {HEAVY!r} if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    count, heavy = out.split(" ", 1)
    assert int(count) >= 10 and heavy.strip() == "[]"


# orient.py belongs to the orienters' work and still imports numpy at its top; the others must not.
@pytest.mark.parametrize("module", sorted(module for name, (module, _) in command_table().items() if name != "orient"))
def test_command_modules_import_nothing_heavy_at_module_level(module):
    code = f"import sys, {module}; print([m for m in {HEAVY!r} if m in sys.modules])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


CAMPAIGN = """
[campaign]
name = "checks"

[[instances]]
{instances}

[[solvers]]
name = "campaign_solvers:InstantSolver"
{solvers}
"""


@pytest.mark.parametrize("instances,solvers,message", [
    ('family = "random_ising"\nparams = { n = 3 }', "seeds = [1099511627776]", "every seed must be below 2**32"),
    ('family = "random_ising"\nparams = { n = 3 }\nseeds = [18446744073709551616]', "",
     "every seed must be below 2**63"),
    ('family = "random_ising"\nparams = { n = 3 }', "families = [1]", "must be a non-empty array of family names"),
    ('family = "random_ising"\nparams = { n = 3 }', 'families = ["gaps3d"]', "every run would be skipped"),
    ('family = "random_ising"\nparams = { n = 3 }', "dims = [true]", "dims must list 2 and/or 3"),
], ids=["solver-seed-2**40", "instance-seed-2**64", "families-int", "families-absent", "dims-bool"])
def test_definition_errors(instances, solvers, message):
    with pytest.raises(InputError, match=message.replace("*", r"\*").replace("[", r"\[")):
        parse_campaign(CAMPAIGN.format(instances=instances, solvers=solvers), path="c.toml")


def test_assembly_options_are_checked_at_definition():
    text = CAMPAIGN.format(instances='family = "random_ising"\nparams = { n = 3 }', solvers="")
    with pytest.raises(InputError, match="eps must be at most"):
        parse_campaign("[assembly]\neps = 1e300\n" + text, path="c.toml")
    with pytest.raises(InputError, match="order"):
        parse_campaign("[assembly]\norder = 99\n" + text, path="c.toml")


@pytest.mark.parametrize("instances,message", [
    ('family = "gaps3d"\nparams = { faces = -5 }', "faces must be at least 1"),
    ('problems = ["broken.txt"]', "broken.txt"),
    ('meshes = ["broken.obj"]', "broken.obj"),
], ids=["faces=-5", "unreadable-problem", "unreadable-mesh"])
def test_dry_run_builds_every_instance(tmp_path, capsys, instances, message):
    (tmp_path / "broken.txt").write_text("this is not a QUBO\n")
    (tmp_path / "broken.obj").write_text("v 0 0\nf 1 2 3\n")
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.format(instances=instances, solvers=""))
    assert main(["run", str(path), "--db", str(tmp_path / "r.sqlite"), "--dry-run"]) == 2
    assert message in _one_line(capsys.readouterr().err)
    assert not (tmp_path / "r.sqlite").exists()


def test_setup_limit_is_a_campaign_setting_and_a_flag(tmp_path, capsys):
    text = CAMPAIGN.format(instances='family = "random_ising"\nparams = { n = 3 }', solvers="")
    campaign = parse_campaign(text.replace('name = "checks"', 'name = "checks"\nsetup_limit = 42'), path="c.toml")
    assert campaign.setup_limit == 42.0
    path = tmp_path / "c.toml"
    path.write_text(text)
    assert main(["run", str(path), "--setup-limit", "0", "--dry-run"]) == 2
    assert "--setup-limit must be a positive number" in _one_line(capsys.readouterr().err)


def test_warnings_never_come_before_an_error(monkeypatch, capsys):
    import warnings

    import qubo_bench.commands.info as info

    def noisy_failure(args):
        for _ in range(20):
            warnings.warn("overflow encountered in multiply", RuntimeWarning)
        raise InputError("the real problem")

    monkeypatch.setattr(info, "main", noisy_failure)
    assert main(["info", "x.obj"]) == 2
    assert capsys.readouterr().err == "qubo-bench: error: the real problem\n"


def test_warnings_of_a_success_are_shown_once_each(monkeypatch, capsys):
    import warnings

    import qubo_bench.commands.info as info

    def noisy_success(args):
        for _ in range(20):
            warnings.warn("overflow encountered in multiply", RuntimeWarning)
        return 0

    monkeypatch.setattr(info, "main", noisy_success)
    assert main(["info", "x.obj"]) == 0
    assert capsys.readouterr().err == "qubo-bench: warning: RuntimeWarning: overflow encountered in multiply\n"


def test_dry_run_states_the_memory_an_instance_needs(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text(CAMPAIGN.format(instances='family = "random_ising"\nparams = { n = 10000000 }', solvers=""))
    assert main(["run", str(path), "--db", str(tmp_path / "r.sqlite"), "--dry-run"]) == 2
    err = _one_line(capsys.readouterr().err)
    assert "random_ising with n = 10000000 needs" in err and "available" in err
