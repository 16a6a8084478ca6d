"""``qubo-bench reproduce`` on its reduced setting, checked against independent brute force."""

import csv
import dataclasses
import itertools
import os

import numpy as np
import pytest

from qubo_bench.cli import main
from qubo_bench.energy_model import assemble_instance
from qubo_bench.generators import generate
from qubo_bench.orientation import face_flips, spins_of_flips
from qubo_bench.reproduce import paper_cases
from qubo_bench.reproduce.experiments import explain, run_reproduce
from solvers.problem import ising_energies


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    return str(out), run_reproduce(str(out), quick=True, seeds=[0])


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_every_file_exists(quick):
    out, written = quick
    for name in ("README.md", "reproduce.md", "reproduce.tex", "reproduce.csv", "sweep.md", "sweep.tex",
                 "sweep.csv"):
        assert os.path.getsize(os.path.join(out, name)) > 0, name
    for name in ("gallery_2d", "gallery_3d", "sweep_attachment_size", "sweep_gap_width"):
        for ext in ("png", "pdf"):
            assert os.path.getsize(os.path.join(out, "figures", f"{name}.{ext}")) > 0, name
    assert all(os.path.isfile(p) for p in written["paths"])
    readme = open(os.path.join(out, "README.md"), encoding="utf-8").read()
    for case in paper_cases.QUICK_CASES:
        assert case.title in readme
    assert "figures/gallery_2d.png" in readme and "## Beyond the paper" in readme
    assert "the truth is the unique minimizer (up to the global flip) in 2 of 2 cases" in readme
    assert "2D torso with attachments: the optimum reverses shoulder, side" in readme


def test_table_energies_match_independent_brute_force(quick):
    out, _ = quick
    rows = _rows(os.path.join(out, "reproduce.csv"))
    assert [r["case"] for r in rows] == [c.title for c in paper_cases.QUICK_CASES]
    for row, case in zip(rows, paper_cases.QUICK_CASES):
        instance = generate(case.family, seed=int(row["seed"]), **case.params)
        model = assemble_instance(instance)
        n = model.problem.n
        assert int(row["n"]) == n <= 12
        every = np.array(list(itertools.product((-1, 1), repeat=n)))
        energies = ising_energies(model.problem.Q, every)
        assert float(row["energy_optimum"]) == pytest.approx(energies.min(), rel=1e-12)
        truth, exact = spins_of_flips(model.patches, instance.truth_flipped)
        assert exact
        assert float(row["energy_truth"]) == pytest.approx(model.problem.energy(truth), rel=1e-12)
        tol = 1e-9 * np.abs(model.problem.Q).sum()
        assert int(row["minimizers"]) == int(np.sum(energies <= energies.min() + tol))
        truth_optimal = model.problem.energy(truth) <= energies.min() + tol
        count = int(row["minimizers"])
        assert row["standing"] == ("no" if not truth_optimal else "yes" if count == 2 else f"tie ({count})")


def test_paper_verdicts_on_the_quick_cases(quick):
    _, written = quick
    by_key = {r.case.key: r for r in written["results"]}
    # The paper's success case: the truth is the unique minimizer (up to the global flip).
    assert by_key["circle"].unique_truth and by_key["circle"].verdict == "holds"
    assert by_key["circle"].scores["accuracy"] == 1.0
    # Its failure case: the torso's attachments, and only they, come out inside-out.
    torso = by_key["torso"]
    assert not torso.truth_is_minimizer and torso.energy_truth > torso.energy_optimum
    assert set(torso.wrong_parts) == {"shoulder", "side"} and torso.verdict == "holds"
    for result in written["results"]:
        assert result.n_coincident_pairs == 0  # gaps and attachments: no boundary coincides


def test_explanation_says_when_the_paper_is_contradicted(quick):
    _, written = quick
    torso = next(r for r in written["results"] if r.case.key == "torso")
    assert "The paper's claim holds." in explain(torso)
    flipped = dataclasses.replace(torso, standing="yes", degeneracy=2, wrong_parts=[])
    assert flipped.verdict == "contradicted"
    assert "contradicts the paper's claim" in explain(flipped)
    tie = dataclasses.replace(torso, standing="tie (4)", degeneracy=4)
    assert tie.verdict == "partly" and "ties" in explain(tie)


def test_sweep_rows_cover_every_point(quick):
    out, written = quick
    rows = _rows(os.path.join(out, "sweep.csv"))
    from qubo_bench.reproduce.sweep import QUICK_SWEEPS

    assert len(rows) == sum(len(s.values) for s in QUICK_SWEEPS)
    assert len(written["sweep_rows"]) == len(rows)  # one seed per point
    for row in rows:
        share = float(row["share_truth"])
        assert 0.0 <= float(row["share_unique"]) <= share <= 1.0


def test_spins_of_flips_inverts_face_flips():
    instance = generate("gaps3d", seed=3, faces=320, patches=5)
    patches = assemble_instance(instance).patches
    rng = np.random.default_rng(0)
    for _ in range(5):
        spins = rng.choice(np.array([-1, 1], np.int8), size=patches.n_patches)
        back, exact = spins_of_flips(patches, face_flips(patches, spins))
        assert exact and np.array_equal(back, spins)
    mixed = face_flips(patches, np.ones(patches.n_patches, np.int8))
    mixed[0] = ~mixed[0]
    assert not spins_of_flips(patches, mixed)[1]


def test_cli_reproduce(tmp_path, capsys):
    assert main(["reproduce", "-o", str(tmp_path / "cli"), "--quick", "--seeds", "1", "-q"]) == 0
    assert "the paper's claim holds on" in capsys.readouterr().out
    assert main(["reproduce", "-o", str(tmp_path / "bad"), "--quick", "--seeds", "0"]) == 2


def test_wilson_interval_reference_values():
    from qubo_bench.reproduce.sweep import wilson_interval

    # Reference values (Wilson 1927; e.g. statsmodels proportion_confint(method="wilson")).
    assert wilson_interval(1, 10) == pytest.approx((0.017876, 0.404150), abs=1e-6)
    low, high = wilson_interval(0, 12)
    assert low == pytest.approx(0.0, abs=1e-12) and high == pytest.approx(0.242494, abs=1e-6)
    assert wilson_interval(12, 12)[1] == 1.0
    assert all(np.isnan(wilson_interval(0, 0)))
