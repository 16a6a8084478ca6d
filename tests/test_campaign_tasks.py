"""A harness Result becomes a run's columns through Result.to_dict, and the store keeps its values as they are.
"""

import json
import math
import sqlite3

import numpy as np

from qubo_bench.results.store import ResultStore
from qubo_bench.sandbox.tasks import result_columns
from solvers.result import Result


def _task_columns(run_key: str) -> dict:
    return {"run_key": run_key, "campaign": "c", "instance_key": "i", "instance": "x", "family": "f", "dim": None,
            "n": 3, "kind": "solver", "solver": "s", "solver_name": "s", "params": "{}", "seed": 0,
            "time_limit": 1.0}


def test_an_infinite_lower_bound_is_stored_as_a_real_number(tmp_path):
    result = Result(np.array([1, -1, 1], np.int8), 1.5, 0.25, "ok", True, -math.inf, [(0.0, 2.0), (0.1, 1.5)],
                    {"gap": math.nan, "count": np.int64(4), "energies": np.array([1.5, 2.0])})
    row = result_columns(result)
    assert row["lower_bound"] == -math.inf and isinstance(row["lower_bound"], float)
    assert result.to_dict()["lower_bound"] == "-inf"  # the strict JSON form, which a REAL column must not get
    assert row["spins"].dtype == np.int8 and row["spins"].tolist() == [1, -1, 1]
    assert row["message"] is None and row["proven_optimal"] is True
    with ResultStore(tmp_path / "r.sqlite") as store:
        assert store.record_run({**_task_columns("k"), **row})
        stored = store.runs()[0]
    assert stored["lower_bound"] == -math.inf and stored["spins"] == "+-+"
    assert stored["trace"] == [[0.0, 2.0], [0.1, 1.5]]
    assert stored["info"]["count"] == 4 and stored["info"]["energies"] == [1.5, 2.0]
    assert math.isnan(stored["info"]["gap"])
    with sqlite3.connect(tmp_path / "r.sqlite") as conn:
        assert conn.execute("SELECT typeof(lower_bound), typeof(energy) FROM runs").fetchone() == ("real", "real")


def test_an_error_keeps_its_message_and_no_spins():
    result = Result(np.array([], np.int8), math.nan, 0.1, "error", info={"error": "RuntimeError: boom", "seed": 3})
    row = result_columns(result)
    assert row["status"] == "error" and row["message"] == "RuntimeError: boom"
    assert row["spins"] is None and row["energy"] is None and row["info"] == {"seed": 3}
    assert result.info == {"error": "RuntimeError: boom", "seed": 3}  # the Result itself is left as it was
    skipped = result_columns(Result(np.array([], np.int8), math.nan, 0.0, "skipped", info={"reason": "n > 26"}))
    assert skipped["message"] == "n > 26" and skipped["info"] == {}


def test_strict_to_dict_is_unchanged_json():
    result = Result(np.array([1, 1], np.int8), -2.0, 0.5, "timeout", False, None, [], {"bound": math.inf})
    text = json.dumps(result.to_dict(), allow_nan=False)
    assert json.loads(text)["info"] == {"bound": "inf"} and json.loads(text)["spins"] == [1, 1]
