"""The campaign runner: prepare the instances, plan the runs, run the missing ones, store every row.

:func:`run_campaign` prepares the instances (:mod:`~qubo_bench.campaign.prepared`), skips the runs
already in the store (resume) and the runs excluded by skip rules (counted per rule, never stored:
:mod:`~qubo_bench.campaign.plan`), hands the rest to an executor
(:mod:`qubo_bench.campaign.executors`, each run in a :class:`~qubo_bench.sandbox.process.Sandbox`)
and stores every row as it arrives. The executor claims each run in the store (a lease) just before
it starts it, so several runners on one store split the plan and none runs a run twice.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass

from qubo_bench.campaign.keys import canonical_json
from qubo_bench.results.leases import LEASE_HEARTBEAT
from qubo_bench.campaign.plan import plan_runs
from qubo_bench.campaign.prepared import prepare_instance
from qubo_bench.campaign.spec import Campaign

__all__ = ["run_campaign", "CampaignOutcome", "reference_optima_of"]


@dataclass
class CampaignOutcome:
    """What a campaign run did.

    Attributes
    ----------
    total : int
        Distinct runs the campaign defines on its instances (two entries that build the same
        content are one), the runs its rules exclude left out.
    already_done : int
        Runs found in the store and not run again (resume), including those another runner on
        the same store finished while this one ran.
    not_applicable : int
        Runs excluded by the campaign's skip rules before running (not stored).
    not_applicable_text : str
        The same, per solver and rule, said once (:meth:`~qubo_bench.campaign.plan.Plan.describe_not_applicable`).
    ran : int
        Runs executed by this process in this session.
    by_others : int
        Runs that another runner on the same store was running (its lease is alive): not run
        here, and not yet stored when this session ended.
    statuses : dict
        Count of each status among the runs executed in this session.
    elapsed : float
        Wall time of the session, seconds.
    prepare_time : float
        Part of it spent building the instances.
    run_keys : dict
        ``run_key -> solver label`` for every run the campaign defines (its rows may have been
        stored by another campaign, or under an older label of the same configuration).
    """

    total: int = 0
    already_done: int = 0
    not_applicable: int = 0
    not_applicable_text: str = ""
    ran: int = 0
    by_others: int = 0
    statuses: dict = None
    elapsed: float = 0.0
    prepare_time: float = 0.0
    run_keys: dict = None


_TASK_COLUMNS = ("run_key", "campaign", "instance_key", "instance", "family", "dim", "n", "kind",
                 "solver", "solver_name", "seed", "time_limit")


def _stored_row(task: dict, result: dict, store) -> dict:
    row = {c: task[c] for c in _TASK_COLUMNS}
    row["params"] = canonical_json(task["key_params"])
    row.update({k: v for k, v in result.items() if k != "environment"})
    if task["kind"] == "solver":  # every solver row says its budget, killed runs and rule skips too
        row["budget"] = task.get("budget", "work")
        row["info"] = {**(row.get("info") or {}), "budget": row["budget"]}
    if result.get("environment"):
        row["environment_id"] = store.record_environment(result["environment"])
    return row


def run_campaign(campaign: Campaign, store, executor, *, progress: bool = True, stream=None,
                 bounds_max_n: int | None = None) -> CampaignOutcome:
    """Run every run of ``campaign`` that ``store`` does not hold yet.

    Parameters
    ----------
    campaign : Campaign
    store : ResultStore
        Rows are written one transaction each, as runs finish.
    executor : LocalExecutor or DaskExecutor
    progress : bool
        Show progress bars (tqdm, with ETA) on ``stream`` when it is a terminal; erased at the end.
    stream : file, optional
        Where the bars go (default stderr).
    bounds_max_n : int, optional
        Also compute and store the certified lower bound of every instance with n up to this
        (:func:`qubo_bench.campaign.certify.compute_bounds`); None: no bounds.

    Returns
    -------
    CampaignOutcome
    """
    from tqdm import tqdm

    from qubo_bench.progress import draw_progress

    stream = stream or sys.stderr
    progress = progress and draw_progress(stream)  # bars on a terminal only, erased when done or failed
    began = time.monotonic()
    prepared = []
    with tqdm(campaign.instances, desc="instances", unit="inst", disable=not progress, file=stream,
              leave=False) as specs:
        for spec in specs:
            inst = prepare_instance(spec, campaign.assembly)
            store.record_instance(inst.record())
            prepared.append(inst)
    prepare_time = time.monotonic() - began
    if campaign.reference_values is not None:
        from qubo_bench.campaign.reference_values import match_reference_values
        from qubo_bench.results.reference_values import store_reference_values

        records = {inst.key: inst.record() for inst in prepared}
        store_reference_values(store.path, match_reference_values(campaign.reference_rows, records,
                                                                  file=campaign.reference_values))
    plan = plan_runs(campaign, prepared)
    done = store.finished_run_keys()
    run_keys = {task["run_key"]: task["solver"] for task in plan.tasks}
    outcome = CampaignOutcome(total=len(run_keys), statuses={}, prepare_time=prepare_time, run_keys=run_keys,
                              not_applicable=sum(plan.not_applicable.values()),
                              not_applicable_text=plan.describe_not_applicable())
    tasks = []
    seen = set()
    for task in plan.tasks:
        if task["run_key"] in done or task["run_key"] in seen:
            outcome.already_done += task["run_key"] in done
            continue
        seen.add(task["run_key"])
        tasks.append(task)
    # Largest instances first (the longest runs, as far as n tells), so the campaign does not end
    # with one worker busy and the others idle; runs of an instance stay together (payload cache).
    tasks.sort(key=lambda t: (-t["n"], t["instance_key"]))
    payloads = {inst.key: inst.payload() for inst in prepared}
    bar = tqdm(total=len(tasks), desc=campaign.name, unit="run", disable=not progress, file=stream,
               smoothing=0.1, leave=False)
    not_claimed = {"done": 0, "busy": 0}
    claim_lock = threading.Lock()

    def claim(task) -> bool:
        state = store.claim_run(task["run_key"])
        if state != "claimed":
            with claim_lock:
                not_claimed[state] += 1
            bar.update()
        return state == "claimed"

    stop_heartbeat = threading.Event()

    def beat():
        while not stop_heartbeat.wait(LEASE_HEARTBEAT):
            try:
                store.heartbeat()
            except Exception:  # a busy or closed database: the next beat tries again
                pass

    heart = threading.Thread(target=beat, daemon=True, name="lease-heartbeat")
    heart.start()
    try:
        for task, result in executor.run(tasks, payloads, claim=claim):
            store.record_run(_stored_row(task, result, store))
            outcome.ran += 1
            status = result.get("status", "error")
            outcome.statuses[status] = outcome.statuses.get(status, 0) + 1
            bar.set_postfix({k: v for k, v in outcome.statuses.items() if k != "ok"}, refresh=False)
            bar.update()
    finally:
        stop_heartbeat.set()
        heart.join(timeout=10)
        bar.close()
        store.release_leases()
    outcome.already_done += not_claimed["done"]
    outcome.by_others = not_claimed["busy"]
    if bounds_max_n is not None:
        from qubo_bench.campaign.certify import compute_bounds

        compute_bounds(store.path, prepared, store.runs(), max_n=bounds_max_n)
    store.record_references(reference_optima_of(store, campaign.references))
    outcome.elapsed = time.monotonic() - began
    return outcome


def reference_optima_of(store, references=None) -> dict:
    """Reference optimum of every instance in ``store`` (:func:`qubo_bench.scoring.reference_optima`)."""
    from qubo_bench.scoring import reference_optima

    from qubo_bench.results.bounds_table import attach_bounds
    from qubo_bench.results.reference_values import attach_reference_values

    instances = attach_reference_values(attach_bounds(store.instances(), store.path), store.path)
    return reference_optima(store.runs(), instances, references)
