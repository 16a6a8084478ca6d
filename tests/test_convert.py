"""``qubo-bench convert``: round trips between every pair of formats keep every energy (the constant kept,
or stated on stderr), outputs onto inputs and contradicting suffixes are refused; and MQLib's own binary
values an assignment as qubo-bench does (when the binary is there: QUBO_BENCH_MQLIB=path)."""

import itertools
import os
import re
import subprocess

import numpy as np
import pytest

from qubo_bench.cli import main
from qubo_bench.commands.convert import SUFFIX_FORMATS
from qubo_bench.instance import save_instance
from solvers import formats
from solvers.command import parse_mqlib_output
from solvers.problem import sparsify
from solvers.testing import enumerate_minimum, random_problem

SUFFIX = {kind: suffix for suffix, kind in SUFFIX_FORMATS.items()}
SPINS = np.where(np.random.default_rng(0).random((64, 9)) < 0.5, -1, 1)  # (64, 9) random spin vectors


def _stated_constant(err: str) -> float:
    """c from convert's stderr line for a format that cannot hold it (0 when none is stated)."""
    match = re.search(r"cannot hold the constant: E\(s\) = (\S+) ", err)
    return float(match.group(1)) if match else 0.0


@pytest.mark.parametrize("source,target", list(itertools.product(formats.WRITE_FORMATS, repeat=2)))
def test_round_trip_keeps_energies(tmp_path, capsys, source, target):
    problem = random_problem(9, seed=1, offset=2.5)  # Gaussian Q, fields and a constant
    first = tmp_path / f"in{SUFFIX[source]}"
    formats.write_problem(first, problem, source)
    read_first = formats.read_problem(first)
    second = tmp_path / f"out{SUFFIX[target]}"
    assert main(["convert", str(first), "-o", str(second)]) == 0
    err = capsys.readouterr().err
    constant = _stated_constant(err)
    assert (constant != 0.0) == (target == "orlib")  # only OR-Library files lose it, and then it is said
    np.testing.assert_allclose(formats.read_problem(second).energies(SPINS) + constant, read_first.energies(SPINS),
                               rtol=1e-12, atol=1e-12)
    if source != "orlib":  # every other format keeps the constant: the original energies themselves
        np.testing.assert_allclose(read_first.energies(SPINS), problem.energies(SPINS), rtol=1e-12, atol=1e-12)


def test_integer_problems_convert_exactly_and_sparse_ones_too(tmp_path, capsys):
    for problem in (random_problem(9, seed=2, kind="integer", offset=1.5), sparsify(random_problem(9, seed=3), 0.5)):
        source = tmp_path / "p.npz"
        formats.write_energy_npz(source, problem)
        for kind in ("mqlib", "qubo", "bqm"):
            out = tmp_path / f"p{SUFFIX[kind]}"
            assert main(["convert", str(source), "-o", str(out), "--quiet"]) == 0
            read = formats.read_problem(out)
            if problem.is_sparse:
                np.testing.assert_allclose(read.energies(SPINS), problem.energies(SPINS), rtol=1e-12, atol=1e-12)
            else:
                assert np.array_equal(read.energies(SPINS), problem.energies(SPINS))
        source.unlink()


def test_geometry_is_assembled_with_the_defaults(tmp_path, capsys):
    from qubo_bench.generators import generate
    from qubo_bench.problem_files import load_problem

    instance = generate("gaps2d", seed=0)
    path = tmp_path / "gaps.npz"
    save_instance(instance, path)
    out = tmp_path / "gaps.mqlib"
    assert main(["convert", str(path), "-o", str(out)]) == 0
    assembled = load_problem(path)
    S = np.where(np.random.default_rng(1).random((16, assembled.n)) < 0.5, -1, 1)
    np.testing.assert_allclose(formats.read_mqlib(out).energies(S), assembled.energies(S), rtol=1e-12)
    assert "assembled with the defaults" in capsys.readouterr().out


def test_output_onto_input_and_contradicting_suffixes_are_refused(tmp_path, capsys):
    problem = random_problem(5, seed=4)
    source = tmp_path / "p.mqlib"
    formats.write_mqlib(source, problem)
    before = source.read_bytes()
    os.link(source, tmp_path / "link.mqlib")
    for args, message in [(["-o", str(source)], "refusing to overwrite the input"),
                          (["-o", str(tmp_path / "link.mqlib")], "the same file through a link"),
                          (["-o", str(tmp_path / "x.npz"), "--format", "bqm"], "the suffix .npz says npz, but --format says bqm"),
                          (["-o", str(tmp_path / "x.txt")], "cannot tell the format from the suffix .txt"),
                          (["-o", str(tmp_path / "x.txt"), "--format", "csv"], "unknown --format 'csv'"),
                          (["-o", str(tmp_path / "x.mqlib"), "--index", "2"], "--index applies to OR-Library files only")]:
        assert main(["convert", str(source), *args]) == 2
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (args, lines)
    assert source.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["link.mqlib", "p.mqlib"]
    assert main(["convert", str(source), "-o", str(tmp_path / "x.txt"), "--format", "orlib", "--quiet"]) == 0


MQLIB = os.environ.get("QUBO_BENCH_MQLIB")


@pytest.mark.skipif(not (MQLIB and os.access(MQLIB, os.X_OK)), reason="set QUBO_BENCH_MQLIB to an MQLib binary")
def test_mqlib_values_an_assignment_as_qubo_bench_does(tmp_path):
    """MQLib's reported value v of its solution x: E(2x − 1) = c − v, and its best is the true minimum."""
    for seed, kind in [(5, "gaussian"), (6, "integer"), (7, "gaussian")]:
        problem = random_problem(12, seed=seed, kind=kind, offset=0.75)
        path = tmp_path / f"p{seed}.mqlib"
        constant = formats.write_mqlib(path, problem)
        out = subprocess.run([MQLIB, "-fQ", str(path), "-h", "BURER2002", "-r", "0.2", "-s", "1", "-ps"],
                             capture_output=True, text=True, check=True).stdout
        x, value, _, history = parse_mqlib_output(out)
        energy = problem.energy(2 * x.astype(int) - 1)
        assert energy == pytest.approx(constant - value, rel=1e-12, abs=1e-9)
        assert energy == pytest.approx(enumerate_minimum(problem)[0], rel=1e-12, abs=1e-9)
        assert history[-1][1] == value
