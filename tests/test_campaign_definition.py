"""Campaign files: parsing, grids, labels, and clear errors that name the key and line."""

import os
import subprocess
import sys

import pytest

from qubo_bench.campaign.toml_schema import format_label, load_campaign, parse_campaign
from qubo_bench.errors import InputError

TESTS = os.path.dirname(os.path.abspath(__file__))

GOOD = """
[campaign]
name = "tiny"
time_limit = 2
repetitions = 2

[[instances]]
family = "random_ising"
grid = { n = [3, 5] }
seeds = [0, 4]

[[solvers]]
name = "campaign_solvers:DescentSolver"
grid = { restarts = [1, 2] }
max_n = 4

[[solvers]]
name = "campaign_solvers:InstantSolver"
params = { delay = 0.0 }
seeds = [7]
hard_limit = 9.5
"""


def test_good_campaign_expands_grids_and_seeds():
    campaign = parse_campaign(GOOD, path="tiny.toml")
    assert campaign.name == "tiny"
    assert [i.label for i in campaign.instances] == [
        "random_ising[n=3,seed=0]", "random_ising[n=3,seed=4]", "random_ising[n=5,seed=0]", "random_ising[n=5,seed=4]"]
    labels = [s.label for s in campaign.solvers]
    assert labels == ["descent[restarts=1]", "descent[restarts=2]", "instant"]
    descent, _, instant = campaign.solvers
    assert descent.seeds == (0, 1) and descent.time_limit == 2.0 and descent.hard_limit == 2 * 2.0 + 30  # sandbox.limits.hard_limit
    assert instant.seeds == (7,) and instant.hard_limit == 9.5
    # Run keys see every parameter, defaults included.
    assert instant.key_params == {"delay": 0.0} and descent.key_params == {"restarts": 1}
    assert descent.skip_reason(n=5, family="random_ising", dim=None) == "n above max_n = 4"
    assert descent.skip_reason(n=4, family="random_ising", dim=None) is None


def test_format_label():
    assert format_label("neal", {}) == "neal"
    assert format_label("neal", {"num_reads": 10, "beta_range": [0.1, 4]}) == "neal[beta_range=[0.1,4],num_reads=10]"


def _cpsat_has_deterministic_time() -> bool:
    from solvers.registry import solver_info

    return "deterministic_time" in solver_info("cpsat").solver_class.parameter_names()


@pytest.mark.skipif(not _cpsat_has_deterministic_time(), reason="cpsat has no deterministic_time parameter yet")
def test_default_campaign_is_valid_and_uses_deterministic_budgets():
    campaign = load_campaign(None)
    assert campaign.instances and campaign.solvers
    families = {i.family for i in campaign.instances}
    assert {"gaps3d", "cracks3d", "attachments3d", "nonmanifold3d", "soup3d", "gaps2d", "torso2d",
            "random2d"} <= families
    by_name = {s.name: s for s in campaign.solvers}
    assert {"exhaustive", "neal", "cpsat", "spectral"} <= set(by_name)
    # Work budgets end every run; the wall-clock limits are only safety nets.
    assert by_name["cpsat"].params["deterministic_time"] > 0 and by_name["cpsat"].params["num_workers"] == 1
    assert all("num_reads" in s.params and "num_sweeps" in s.params for s in campaign.solvers if s.name == "neal")
    assert all(s.time_limit >= 60 and s.hard_limit >= s.time_limit for s in campaign.solvers)


def _error(text):
    with pytest.raises(InputError) as info:
        parse_campaign(text, path="bad.toml")
    return str(info.value)


def test_unknown_key_names_key_and_line():
    text = GOOD.replace('max_n = 4', 'max_m = 4')
    message = _error(text)
    line = text.splitlines().index("max_m = 4") + 1
    assert f"bad.toml: line {line}:" in message and "'max_m'" in message and "[[solvers]] #1" in message


def test_unknown_solver_and_family_and_parameter():
    message = _error(GOOD.replace('"campaign_solvers:InstantSolver"', '"no_such_solver"'))
    assert "[[solvers]] #2 name" in message and "no_such_solver" in message
    message = _error(GOOD.replace('"campaign_solvers:InstantSolver"', '"campaign_solvers:Nope"'))
    assert "has no attribute Nope" in message
    message = _error(GOOD.replace('params = { delay = 0.0 }', 'params = { pause = 0.0 }'))
    assert "pause" in message and "#2" in message
    message = _error(GOOD.replace('family = "random_ising"', 'family = "spheres"'))
    assert "unknown family 'spheres'" in message and "[[instances]] #1 family" in message


def test_bad_types_and_values():
    message = _error(GOOD.replace("time_limit = 2", 'time_limit = "two"'))
    line = GOOD.splitlines().index("time_limit = 2") + 1
    assert f"line {line}:" in message and "[campaign] time_limit: must be a number" in message
    assert "must be an integer" in _error(GOOD.replace("repetitions = 2", "repetitions = 2.5"))
    assert "must be a positive number" in _error(GOOD.replace("time_limit = 2", "time_limit = -1"))
    assert "grid values must be non-empty arrays" in _error(GOOD.replace("grid = { n = [3, 5] }", "grid = { n = 3 }"))
    assert "invalid TOML" in _error(GOOD.replace('name = "tiny"', 'name = "tiny'))
    assert "unknown top-level key 'solver'" in _error(GOOD.replace("[[solvers]]", "[[solver]]", 1))
    assert "exactly one of" in _error(GOOD.replace('family = "random_ising"', 'label = "x"'))
    assert "below time_limit" in _error(GOOD.replace("hard_limit = 9.5", "hard_limit = 1.0"))


def test_generator_parameters_are_checked_at_load_time():
    text = """
[[instances]]
family = "gaps2d"
grid = { segments = [32, 64], wobble = [1] }

[[solvers]]
name = "campaign_solvers:InstantSolver"
"""
    message = _error(text)
    assert "wobble" in message and "[[instances]] #1 grid.wobble" in message and "line 4:" in message


def test_files_resolve_relative_to_the_campaign(tmp_path):
    (tmp_path / "campaign.toml").write_text(
        '[[instances]]\nproblems = ["missing/*.txt"]\n[[solvers]]\nname = "campaign_solvers:InstantSolver"\n')
    with pytest.raises(InputError, match="no file matches 'missing/\\*.txt'"):
        load_campaign(str(tmp_path / "campaign.toml"))
    with pytest.raises(InputError, match="no such campaign file"):
        load_campaign(str(tmp_path / "nope.toml"))


def test_cli_prints_one_line_and_exits_2(tmp_path):
    path = tmp_path / "bad.toml"
    text = GOOD.replace("max_n = 4", "max_n = 'four'")
    path.write_text(text)
    line = text.splitlines().index("max_n = 'four'") + 1
    env = {**os.environ, "PYTHONPATH": TESTS + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-m", "qubo_bench", "run", str(path), "--db", str(tmp_path / "r.sqlite")],
                          capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "max_n: must be an integer" in lines[0] and f"line {line}:" in lines[0]
    assert not (tmp_path / "r.sqlite").exists()


def test_dry_run_validates_without_running(tmp_path, capsys):
    from qubo_bench.cli import main

    path = tmp_path / "tiny.toml"
    path.write_text(GOOD)
    assert main(["run", str(path), "--db", str(tmp_path / "r.sqlite"), "--dry-run"]) == 0
    assert "4 instances, 3 solver configurations, 20 runs at most" in capsys.readouterr().out
    assert not (tmp_path / "r.sqlite").exists()
    assert main(["run", str(path), "--workers", "0", "--dry-run"]) == 2
    assert "--workers must be a positive integer" in capsys.readouterr().err


def test_documented_example_parses(tmp_path):
    docs = os.path.join(os.path.dirname(TESTS), "docs", "campaigns.md")
    with open(docs, encoding="utf-8") as handle:
        text = handle.read()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    for name in ("meshes/a.obj", "bunny.ply", "data/bqp50.txt"):  # the files it names, empty
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("")
    (tmp_path / "refs.csv").write_text("instance,value,source,proven\n")  # its reference values, none
    example = example.replace("my_package.solvers:TabuSolver", "campaign_solvers:InstantSolver")
    campaign = parse_campaign(example, path="example.toml", base_dir=str(tmp_path))
    assert campaign.references == ("exhaustive", "neal")
    labels = [s.label for s in campaign.solvers]
    assert "neal[num_reads=10]" in labels and "neal" in labels  # 100 reads and 1000 sweeps are the defaults
    sources = [spec.source for spec in campaign.instances]
    assert sources.count("family") == 8 and sources.count("mesh") == 2 and sources.count("problem") == 3
