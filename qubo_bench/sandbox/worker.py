"""The worker process: runs benchmark tasks sent by a :class:`~qubo_bench.sandbox.process.Sandbox`.

Started as ``python -m qubo_bench.sandbox.worker``. It reads frames (:mod:`~qubo_bench.sandbox.framing`)
on stdin and answers on the original stdout (file descriptor 1 is pointed at stderr, so a solver that
prints cannot corrupt the protocol). For each task it builds (and caches) the solver
(:mod:`~qubo_bench.sandbox.factory`), warms it up once, announces ``started``, runs and scores it
(:mod:`~qubo_bench.sandbox.tasks`), and answers ``done`` with the result row. Whatever a task
raises becomes an ``error`` row with its message.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections import OrderedDict

from qubo_bench.sandbox.factory import build_component
from qubo_bench.sandbox.framing import read_frame, write_frame
from qubo_bench.sandbox.tasks import execute_task, warm_up

__all__ = ["main"]

#: Instance payloads a worker keeps, most recent first (tasks arrive grouped by instance).
PAYLOAD_CACHE_SIZE = 4


def _error_row(exc: BaseException) -> dict:
    message = f"{type(exc).__name__}: {exc}".strip()
    return {"status": "error", "message": " ".join(message.split())[:2000],
            "info": {"traceback": traceback.format_exc()[-4000:]}}


def _exit_with_parent(interval: float = 1.0) -> None:
    """Exit when the parent process dies, even in the middle of a run (no orphaned workers)."""
    import threading

    parent = os.getppid()

    def watch():
        while True:
            time.sleep(interval)
            if os.getppid() != parent:
                os._exit(3)

    threading.Thread(target=watch, daemon=True, name="parent-watchdog").start()


def main() -> None:
    _exit_with_parent()
    protocol_out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)  # anything printed by solvers goes to stderr, never into the protocol
    sys.stdout = sys.stderr
    protocol_in = sys.stdin.buffer
    init = read_frame(protocol_in)
    if init is None:
        return
    sys.path[:] = init["sys_path"]
    from qubo_bench.sandbox.environment import environment_info

    environment = environment_info()
    write_frame(protocol_out, ("ready", environment))
    solvers = {}
    warmed = set()
    payloads = OrderedDict()
    while True:
        message = read_frame(protocol_in)
        if message is None:  # the parent closed the pipe or died
            return
        task, payload = message
        if payload is not None:
            payloads[payload["instance_key"]] = payload
            while len(payloads) > PAYLOAD_CACHE_SIZE:
                payloads.popitem(last=False)
        if task["instance_key"] not in payloads:  # evicted: ask the parent to send it again
            write_frame(protocol_out, ("need_payload", task["instance_key"]))
            payload = read_frame(protocol_in)
            if payload is None:
                return
            payloads[payload["instance_key"]] = payload
        payloads.move_to_end(task["instance_key"])
        solver_key = (task["kind"], task["solver_name"], repr(sorted(task["params"].items())))
        # Orienters take a different code path per dimension, so each dimension is warmed up.
        warm_key = solver_key + ((task.get("dim"),) if task["kind"] == "orienter" else ())
        try:
            if solver_key not in solvers:
                solvers[solver_key] = build_component(task["kind"], task["solver_name"], task["params"])
            solver = solvers[solver_key]
            if task.get("warmup", True) and warm_key not in warmed:
                warm_up(task["kind"], solver, task["time_limit"], task.get("dim"))
                warmed.add(warm_key)
        except Exception as exc:
            row = _error_row(exc)
            row["message"] = "setup failed: " + row["message"]
            write_frame(protocol_out, ("done", {**row, "environment": environment}))
            continue
        write_frame(protocol_out, ("started", time.time()))
        try:
            row = execute_task(task, payloads[task["instance_key"]], solver)
        except Exception as exc:
            row = _error_row(exc)
        row["environment"] = environment
        write_frame(protocol_out, ("done", row))


if __name__ == "__main__":
    main()
