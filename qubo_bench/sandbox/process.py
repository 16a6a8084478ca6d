"""The sandbox: every run in a worker process, under a hard wall-clock limit.

A :class:`Sandbox` owns one worker process (:mod:`qubo_bench.sandbox.worker`). It sends a task,
waits for the worker to announce that the (warmed-up) solver has started, and from then on allows
the run ``hard_limit`` seconds: past that it kills the process (status ``timeout``) and starts a
fresh one for the next task. A worker that dies (segfault, ``os._exit``) gives status ``error``
with what it wrote on stderr. Either way the campaign goes on.
:func:`qubo_bench.sandbox.one_off.solve_in_sandbox` solves one problem that way, for the commands
that solve one (``solve``, ``orient``).
"""

from __future__ import annotations

import math
import os
import pickle
import select
import signal
import subprocess
import sys
import tempfile
import time

from qubo_bench.sandbox.framing import FRAME_HEADER, encode_frame
from qubo_bench.sandbox.limits import DEFAULT_SETUP_LIMIT

__all__ = ["Sandbox", "THREAD_VARIABLES"]
#: Environment variables that bound the threads of numerical libraries in a worker.
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")


class _Killed(Exception):
    pass


class Sandbox:
    """One worker process that runs tasks one at a time, with a hard wall-clock limit on each.

    Parameters
    ----------
    setup_limit : float
        Seconds allowed for start-up, solver construction and warm-up before a run starts.
    threads : int, optional
        Thread budget of the worker: sets ``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
        ``MKL_NUM_THREADS`` and ``NUMBA_NUM_THREADS`` for it, except those the user has set.

    Notes
    -----
    Not thread-safe: use one sandbox per thread. The worker keeps a few instance payloads, so
    consecutive tasks on the same instance do not resend it.
    """

    def __init__(self, *, setup_limit: float = DEFAULT_SETUP_LIMIT, threads: int | None = None):
        self.setup_limit = setup_limit
        self.threads = threads
        self._process = None
        self._buffer = b""
        self._stderr = None
        self.environment = None

    # ------------------------------------------------------------------ process management

    def _start(self) -> None:
        self._stderr = tempfile.TemporaryFile()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "qubo_bench.sandbox.worker"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._stderr,
            env=self._environment(),
        )
        self._buffer = b""
        self._send({"sys_path": list(sys.path)})
        kind, environment = self._receive(time.monotonic() + self.setup_limit)
        if kind != "ready":
            raise RuntimeError(f"worker protocol error: expected ready, got {kind}")
        self.environment = environment

    def _environment(self) -> dict:
        env = {**os.environ, "PYTHONUNBUFFERED": "1"}
        if self.threads is not None:
            for name in THREAD_VARIABLES:
                env.setdefault(name, str(self.threads))
        return env

    def kill(self) -> None:
        """Kill the worker process now (the next task starts a new one)."""
        process, self._process = self._process, None
        if process is not None:
            try:
                process.kill()
            except OSError:
                pass
            process.wait()
            for stream in (process.stdin, process.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def close(self) -> None:
        """Stop the worker: closing its input makes it exit; kill it if it does not."""
        process = self._process
        if process is not None:
            try:
                process.stdin.close()
                process.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()

    def _stderr_tail(self, limit: int = 800) -> str:
        if self._stderr is None:
            return ""
        self._stderr.flush()
        self._stderr.seek(0, os.SEEK_END)
        size = self._stderr.tell()
        self._stderr.seek(max(0, size - limit))
        return " ".join(self._stderr.read().decode(errors="replace").split())

    # ---------------------------------------------------------------------------- protocol

    def _send(self, message) -> None:
        self._process.stdin.write(encode_frame(message))
        self._process.stdin.flush()

    def _read_exactly(self, size: int, deadline: float) -> bytes:
        fd = self._process.stdout.fileno()
        while len(self._buffer) < size:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError
            ready, _, _ = select.select([fd], [], [], None if math.isinf(remaining) else remaining)
            if not ready:
                raise TimeoutError
            chunk = os.read(fd, max(65536, size - len(self._buffer)))
            if not chunk:
                raise _Killed
            self._buffer += chunk
        data, self._buffer = self._buffer[:size], self._buffer[size:]
        return data

    def _receive(self, deadline: float):
        (length,) = FRAME_HEADER.unpack(self._read_exactly(FRAME_HEADER.size, deadline))
        return pickle.loads(self._read_exactly(length, deadline))

    def _died(self, when: str) -> dict:
        code = None
        if self._process is not None:
            try:
                code = self._process.wait(timeout=5)
            except subprocess.TimeoutExpired:  # it closed its output but lives on: end it
                self._process.kill()
                code = self._process.wait()
        detail = self._stderr_tail()
        how = f"exit code {code}"
        if code is not None and code < 0:
            try:
                how = f"killed by signal {-code}, {signal.Signals(-code).name}"
            except ValueError:
                how = f"killed by signal {-code}"
        self.kill()
        message = f"worker process died {when} ({how})" + (f": {detail}" if detail else "")
        return {"status": "error", "message": message, "environment": self.environment}

    # -------------------------------------------------------------------------------- runs

    def execute(self, task: dict, payload: dict) -> dict:
        """Run ``task`` on ``payload`` and return its result columns (never raises for the run).

        Parameters
        ----------
        task : dict
            ``instance_key``, ``kind``, ``solver_name``, ``params``, ``seed``, ``time_limit``,
            ``hard_limit``, ``warmup``.
        payload : dict
            The instance (:meth:`~qubo_bench.campaign.prepared.PreparedInstance.payload`).

        Returns
        -------
        dict
            ``status`` (ok, timeout, error), ``energy``, ``spins``, ``wall_time``, ... and
            ``environment`` (the worker's :func:`~qubo_bench.sandbox.environment.environment_info`).
        """
        setup_deadline = time.monotonic() + self.setup_limit
        try:
            if self._process is None:
                self._start()
            self._send((task, None))
            message = self._receive(setup_deadline)
            if message[0] == "need_payload":
                self._send(payload)
                message = self._receive(setup_deadline)
        except TimeoutError:  # counts like a run over its limit: the solver's fault, not the input's
            self.kill()
            return {"status": "timeout", "environment": self.environment,
                    "message": f"worker start-up and warm-up exceeded the setup limit {self.setup_limit:g} s"}
        except (_Killed, BrokenPipeError, EOFError):
            return self._died("during start-up or warm-up")
        if message[0] == "done":  # the solver could not be built or warmed up
            return message[1]
        started = time.monotonic()
        hard_limit = task.get("hard_limit")
        try:
            kind, row = self._receive(started + (math.inf if hard_limit is None else hard_limit))
        except TimeoutError:
            elapsed = time.monotonic() - started
            self.kill()
            from solvers.harness import overrun_seconds

            over = overrun_seconds(elapsed, task.get("time_limit"))
            return {"status": "timeout", "wall_time": elapsed, "environment": self.environment,
                    "info": {} if over is None else {"overrun_seconds": over},
                    "message": f"killed after {elapsed:.3g} s (hard wall-clock limit {task['hard_limit']:g} s)"}
        except (_Killed, EOFError):
            return self._died("during the run")
        return row
