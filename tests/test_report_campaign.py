"""``qubo-bench report`` on a tiny real campaign: galleries, stored assembly times, orienter table."""

import csv
import os

import numpy as np
import pytest

from qubo_bench.campaign.executors import LocalExecutor
from qubo_bench.campaign.runner import run_campaign
from qubo_bench.campaign.toml_schema import parse_campaign
from qubo_bench.results.store import ResultStore
from qubo_bench.report import tables
from qubo_bench.report.build import build_report, load_results
from qubo_bench.report.report_gallery import _candidates, _row

CAMPAIGN = """
[campaign]
name = "tiny"
time_limit = 5
hard_limit = 30
repetitions = 1

[[instances]]
family = "gaps2d"
params = { segments = 24, pieces = 3 }
seeds = [0, 1]

[[instances]]
family = "torso2d"
params = { segments = 48 }

[[instances]]
family = "gaps3d"
params = { faces = 80, patches = 3 }
seeds = [0, 1]

[[solvers]]
name = "exhaustive"
params = { num_threads = 1 }

[[solvers]]
name = "spectral"
"""


@pytest.fixture(scope="module")
def campaign_report(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    db = str(root / "tiny.sqlite")
    with ResultStore(db) as store:
        run_campaign(parse_campaign(CAMPAIGN, path="tiny.toml"), store, LocalExecutor(1), progress=False)
    out = str(root / "report")
    written = build_report(db, out)
    return db, out, written


def test_galleries_and_figures_exist(campaign_report):
    _, out, written = campaign_report
    for dim in (2, 3):
        for ext in ("png", "pdf"):
            assert os.path.getsize(os.path.join(out, "gallery", f"gallery_{dim}d.{ext}")) > 0
    readme = open(os.path.join(out, "README.md"), encoding="utf-8").read()
    assert "## Galleries" in readme and "gallery/gallery_2d.png" in readme
    assert len(written["galleries"]) == 4


def test_gallery_optimum_is_the_stored_reference(campaign_report):
    db, _, _ = campaign_report
    results = load_results(db)
    for dim in (2, 3):
        for key, record, prepared in _candidates(results, dim):
            _, instance, orientations = _row(results, key, record, prepared)
            optimum = orientations[1]
            assert optimum.energy == pytest.approx(results.optima[key].energy, rel=1e-9, abs=1e-12)
            # The optimum is a minimizer: no orientation shown has a lower energy.
            assert all(o.energy is None or o.energy >= optimum.energy - 1e-9 for o in orientations)
    families = [record["family"] for _, record, _ in _candidates(results, 2)]
    assert families == ["gaps2d", "torso2d"]


def test_assembly_figure_shows_the_stored_times(campaign_report):
    db, out, _ = campaign_report
    with open(os.path.join(out, "figures", "assembly_time_vs_n.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    results = load_results(db)
    stored = sorted(record["meta"]["assembly"]["time"] for record in results.instances.values())
    assert {r["label"] for r in rows} == {"boundary, 2D", "boundary, 3D"}  # the campaign's one method
    assert sorted(float(r["y"]) for r in rows) == stored  # read, not re-timed


def test_summary_has_the_campaign_families(campaign_report):
    _, out, _ = campaign_report
    with open(os.path.join(out, "tables", "summary.csv"), newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["family"] for r in rows} == {"gaps2d", "torso2d", "gaps3d"}
    by = {(r["family"], r["solver"].split("[")[0]): r for r in rows}
    assert float(by["gaps2d", "exhaustive"]["argmin_wrong"]) == 0.0
    assert float(by["torso2d", "exhaustive"]["argmin_wrong"]) == 1.0  # the paper's failure case
    assert float(by["gaps3d", "exhaustive"]["proof_rate"]) == 1.0


def test_rebuild_refuses_a_changed_instance(campaign_report):
    from qubo_bench.report.rebuild import rebuild_instance

    db, _, _ = campaign_report
    record = next(r for r in load_results(db).instances.values() if r["family"] == "gaps2d")
    assert rebuild_instance(record).key == record["instance_key"]
    changed = {**record, "source": {**record["source"], "seed": record["source"]["seed"] + 7}}
    assert rebuild_instance(changed) is None  # other geometry: its spins would not fit
    assert rebuild_instance({**record, "source": {"source": "problem", "path": "x.bqp"}}) is None


ORIENTER_CAMPAIGN = CAMPAIGN.split("[[instances]]\nfamily = \"torso2d\"")[0] + """
[[orienters]]
name = "rays"
"""


def test_orienter_table_is_read_from_the_store(tmp_path):
    db = str(tmp_path / "orient.sqlite")
    with ResultStore(db) as store:
        run_campaign(parse_campaign(ORIENTER_CAMPAIGN, path="o.toml"), store, LocalExecutor(1), progress=False)
    results = load_results(db)
    table = tables.orienter_acceptance(results.runs, results.instances)
    assert [r["orienter"] for r in table.rows] == ["rays"]  # the QUBO solvers are not orienters
    runs = [r for r in results.runs if r["kind"] == "orienter"]
    assert table.rows[0]["runs"] == len(runs) == 2
    assert table.rows[0]["mean"] == pytest.approx(np.mean([r["accuracy"] for r in runs]))
