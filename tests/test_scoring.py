import math

import numpy as np
import pytest

from qubo_bench import scoring


def test_relative_gap_uses_absolute_value_of_reference():
    assert scoring.relative_gap(-90.0, -100.0, 1000.0) == pytest.approx(0.1)
    assert scoring.relative_gap(12.0, 10.0, 1000.0) == pytest.approx(0.2)
    assert scoring.relative_gap(10.0 + 1e-13, 10.0, 100.0) == 0.0


def test_relative_gap_at_zero_reference_is_scaled_by_energy_scale():
    assert scoring.relative_gap(0.5, 0.0, 50.0) == pytest.approx(0.01)
    assert scoring.relative_gap(0.0, 0.0, 50.0) == 0.0
    assert math.isnan(scoring.relative_gap(None, 1.0, 1.0))


def test_energy_scale_and_reached():
    Q = np.array([[1.0, -2.0], [-2.0, 0.0]])
    assert scoring.energy_scale(Q, [0.5, -0.5]) == pytest.approx(6.0)
    assert scoring.energy_scale(np.zeros((2, 2))) == 1.0
    assert scoring.reached_reference(-5.0, -5.0 + 1e-12, 10.0)
    assert not scoring.reached_reference(-4.9, -5.0, 10.0)
    assert not scoring.reached_reference(math.nan, -5.0, 10.0)


def test_tts_formula_by_hand():
    # p = 0.5: ln(0.01)/ln(0.5) = 6.6439 runs.
    assert scoring.time_to_solution(2.0, 0.5) == pytest.approx(2.0 * math.log(0.01) / math.log(0.5))
    assert scoring.time_to_solution(2.0, 0.5) == pytest.approx(13.2877, rel=1e-4)


def test_tts_edge_cases():
    assert scoring.time_to_solution(3.0, 0.0) == math.inf
    assert scoring.time_to_solution(3.0, 1.0) == 3.0
    assert scoring.time_to_solution(3.0, 0.995) == 3.0  # p above the target: one run suffices
    assert math.isnan(scoring.time_to_solution(3.0, math.nan))
    with pytest.raises(ValueError):
        scoring.time_to_solution(1.0, 0.5, target=1.0)


def test_bootstrap_single_read_collapses_to_point():
    assert scoring.bootstrap_time_to_solution([0.7], [True]) == (0.7, 0.7)
    assert scoring.bootstrap_time_to_solution([0.7], [False]) == (math.inf, math.inf)
    low, high = scoring.bootstrap_time_to_solution([1.0, 1.0], [True, True])
    assert low == high == 1.0


def test_bootstrap_interval_contains_estimate_and_is_seeded():
    rng = np.random.default_rng(1)
    times = rng.uniform(0.9, 1.1, size=40)
    successes = rng.random(40) < 0.3
    point = scoring.time_to_solution(times.mean(), successes.mean())
    low, high = scoring.bootstrap_time_to_solution(times, successes, seed=3)
    assert low <= point <= high
    assert (low, high) == scoring.bootstrap_time_to_solution(times, successes, seed=3)
    # Some resamples have no success: the interval's top may be inf, never NaN.
    low, high = scoring.bootstrap_time_to_solution([1.0, 1.0, 1.0], [True, False, False], seed=0)
    assert not math.isnan(low) and not math.isnan(high)


def test_face_measures_area_and_length():
    vertices = np.array([[0.0, 0, 0], [2, 0, 0], [0, 3, 0]])
    assert scoring.face_measures(vertices, [[0, 1, 2]]) == pytest.approx([3.0])
    assert scoring.face_measures(np.array([[0.0, 0], [3, 4]]), [[0, 1]]) == pytest.approx([5.0])


def test_accuracy_weighted_and_up_to_flip():
    truth = np.array([False, True, False, False])
    weights = np.array([1.0, 2.0, 3.0, 4.0])
    flipped = np.array([False, False, True, False])  # faces 1 and 2 wrong -> 5 of 10 wrong
    assert scoring.orientation_accuracy(flipped, truth, weights) == pytest.approx(0.5)
    flipped = np.array([True, True, True, True])  # only face 1 right -> 0.2; flipped 0.8
    assert scoring.orientation_accuracy(flipped, truth, weights) == pytest.approx(0.2)
    assert scoring.accuracy_up_to_flip(flipped, truth, weights) == pytest.approx(0.8)
    assert scoring.orientation_accuracy(flipped, truth) == pytest.approx(0.25)
    assert not scoring.differs_beyond_global_flip(~truth, truth)
    assert not scoring.differs_beyond_global_flip(truth, truth)
    assert scoring.differs_beyond_global_flip(flipped, truth)


def _run(key, solver, energy, *, instance="a", status="ok", proven=False, lb=None, t=1.0, **extra):
    return dict(run_key=key, instance_key=instance, instance=instance, family="fam", n=3, solver=solver,
                solver_name=solver.split("[")[0], status=status, energy=energy, proven_optimal=proven,
                lower_bound=lb, wall_time=t, **extra)


def test_reference_prefers_proof_and_records_kind():
    instances = {"a": {"energy_scale": 10.0, "family": "fam", "n": 3, "has_truth": True},
                 "b": {"energy_scale": 10.0, "family": "fam", "n": 3, "has_truth": False}}
    runs = [
        _run("r1", "neal", -3.0),
        _run("r2", "exhaustive", -3.0, proven=True),
        _run("r3", "neal", -2.0, instance="b"),
        _run("r4", "cpsat", -1.5, instance="b", status="timeout", lb=-2.5),
        _run("r5", "hang", None, instance="b", status="timeout"),
    ]
    optima = scoring.reference_optima(runs, instances)
    assert optima["a"] == scoring.Reference(-3.0, True, "r2", "exhaustive")
    assert optima["b"].energy == -2.0 and not optima["b"].proven
    # A lower bound that meets the best energy is a proof.
    runs.append(_run("r6", "cpsat", -2.0, instance="b", lb=-2.0))
    assert scoring.reference_optima(runs, instances)["b"].proven
    # Only reference solvers count (proofs always do).
    optima = scoring.reference_optima(runs[:4], instances, references={"cpsat"})
    assert optima["b"].energy == -1.5


def test_tables_by_hand():
    instances = {"a": {"label": "a", "energy_scale": 10.0, "family": "fam", "n": 3, "has_truth": True}}
    runs = [
        _run("e", "exhaustive", -3.0, proven=True, t=0.5, accuracy=1.0, accuracy_up_to_flip=1.0,
             truth_mismatch=False),
        _run("n0", "neal", -3.0, t=1.0, accuracy=0.5, accuracy_up_to_flip=1.0, truth_mismatch=False),
        _run("n1", "neal", -1.5, t=3.0, accuracy=0.0, accuracy_up_to_flip=0.6, truth_mismatch=True),
        _run("n2", "neal", None, status="error"),
        _run("n3", "neal", None, status="skipped"),
    ]
    scored, optima = scoring.score_runs(runs, instances)
    by_key = {r["run_key"]: r for r in scored}
    assert by_key["n1"]["gap"] == pytest.approx(0.5) and not by_key["n1"]["reached"]
    assert by_key["n0"]["reached"] and math.isnan(by_key["n2"]["gap"])

    pairs = {r["solver"]: r for r in scoring.solver_instance_table(scored)}
    neal = pairs["neal"]
    assert neal["runs"] == 3 and neal["errors"] == 1
    assert neal["success_probability"] == 0.5
    assert neal["tts99"] == pytest.approx(2.0 * math.log(0.01) / math.log(0.5))
    assert neal["median_time"] == 2.0 and neal["proof_rate"] == 0.0
    assert pairs["exhaustive"]["tts99"] == 0.5 and pairs["exhaustive"]["proof_rate"] == 1.0

    (inst_row,) = scoring.instance_table(scored, instances, optima)
    assert inst_row["reference_proven"] and inst_row["argmin_differs_from_truth"] is False

    summary = {r["solver"]: r for r in scoring.summary_table(scored, instances, optima)}
    assert summary["neal"]["mean_gap"] == pytest.approx(0.25)
    assert summary["neal"]["success_rate"] == 0.5
    assert summary["neal"]["accuracy"] == pytest.approx(0.25)
    assert summary["neal"]["accuracy_up_to_flip"] == pytest.approx(0.8)
    assert summary["neal"]["argmin_wrong"] == 0.0
    text = scoring.format_table(summary.values(), scoring.SUMMARY_COLUMNS)
    assert "neal" in text and "exhaustive" in text and len(text.splitlines()) == 4


def test_per_read_statistics_for_samplers():
    instances = {"a": {"label": "a", "energy_scale": 10.0, "family": "fam", "n": 3, "has_truth": False}}
    runs = [
        _run("e", "exhaustive", -3.0, proven=True, t=0.5),
        _run("s0", "neal", -3.0, t=2.0, info={"read_energies": [-3.0, -2.0, -3.0, -1.0], "reads_verified": True}),
        _run("s1", "neal", -2.0, t=2.0, info={"read_energies": [-2.0, -2.0, -1.0, -2.0], "reads_verified": True}),
    ]
    scored, _ = scoring.score_runs(runs, instances)
    pairs = {r["solver"]: r for r in scoring.solver_instance_table(scored)}
    neal = pairs["neal"]
    assert neal["read_success_probability"] == pytest.approx(2 / 8)
    # A read costs 2.0 / 4 = 0.5 s.
    assert neal["tts99_reads"] == pytest.approx(0.5 * math.log(0.01) / math.log(0.75))
    assert math.isnan(pairs["exhaustive"]["tts99_reads"])
    # Per-read energies the harness did not recompute from read spins never count.
    del runs[2]["info"]["reads_verified"]
    scored, _ = scoring.score_runs(runs, instances)
    assert math.isnan({r["solver"]: r for r in scoring.solver_instance_table(scored)}["neal"]["tts99_reads"])


def test_a_truth_that_ties_with_the_optimum_is_not_a_mismatch():
    # The run attaining E* returned a tied minimizer other than the truth (e.g. a closed patch,
    # whose zero row of Q lets it point either way): the truth is still a minimizer.
    def instances(truth_energy):
        return {"a": {"label": "a", "energy_scale": 10.0, "family": "fam", "n": 3, "has_truth": True,
                      "meta": {"truth_energy": truth_energy}}}

    runs = [_run("e", "exhaustive", -3.0, proven=True, accuracy=0.7, accuracy_up_to_flip=0.7, truth_mismatch=True)]
    for truth_energy, expected in ((-3.0, False), (-3.0 + 1e-13, False), (-2.0, True), (None, True)):
        scored, optima = scoring.score_runs(runs, instances(truth_energy))
        (row,) = scoring.instance_table(scored, instances(truth_energy), optima)
        assert row["argmin_differs_from_truth"] is expected, truth_energy
