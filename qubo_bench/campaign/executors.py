"""Executors: where the runs of a campaign happen.

Both executors take the same tasks and yield ``(task, result)`` pairs as runs finish, in any
order; the caller stores them. Each run happens inside a :class:`~qubo_bench.sandbox.process.Sandbox`
(a worker process with the hard wall-clock limit), so a run behaves the same on either executor.

- :class:`LocalExecutor` (the default): ``workers`` sandboxes on this machine, one thread each
  feeding its sandbox from a shared queue.
- :class:`DaskExecutor`: one Dask task per run on a ``distributed`` cluster; each Dask worker
  thread keeps its own sandbox, so the hard limit and the warm-up work the same way there.
"""

from __future__ import annotations

import os
import queue
import threading

from qubo_bench.sandbox.limits import DEFAULT_SETUP_LIMIT
from qubo_bench.sandbox.process import Sandbox
from qubo_bench.errors import InputError

__all__ = ["LocalExecutor", "DaskExecutor", "run_in_thread_sandbox", "available_cpus"]

_FINISHED = object()


def available_cpus() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


class LocalExecutor:
    """A pool of ``workers`` worker processes on this machine.

    Parameters
    ----------
    workers : int
        Runs at a time.
    setup_limit : float
        Seconds a worker may take to start and warm a solver up.

    Notes
    -----
    Each worker gets an equal share of the CPUs for the threads of numerical libraries (BLAS,
    OpenMP, numba): ``max(1, cpus // workers)``, unless the environment sets them already. Runs
    on different workers then do not slow each other down through oversubscription.
    """

    def __init__(self, workers: int = 1, *, setup_limit: float = DEFAULT_SETUP_LIMIT):
        if not isinstance(workers, int) or workers < 1:
            raise InputError(f"--workers must be a positive integer, got {workers!r}")
        self.workers = workers
        self.setup_limit = setup_limit
        self.threads_per_worker = max(1, available_cpus() // workers)

    def run(self, tasks, payloads, *, claim=None):
        """Run ``tasks`` (payloads by instance key); yield ``(task, result)`` as they finish.

        ``claim(task) -> bool``, when given, is called (from a worker thread) just before a task
        would start; a task it refuses is dropped (another runner has it, or it is done).
        """
        tasks = list(tasks)
        if not tasks:
            return
        todo = queue.SimpleQueue()
        for task in tasks:
            todo.put(task)
        finished = queue.SimpleQueue()
        stop = threading.Event()
        sandboxes = [Sandbox(setup_limit=self.setup_limit, threads=self.threads_per_worker)
                     for _ in range(min(self.workers, len(tasks)))]

        def serve(sandbox):
            try:
                while not stop.is_set():
                    try:
                        task = todo.get_nowait()
                    except queue.Empty:
                        break
                    if claim is not None and not claim(task):
                        continue
                    finished.put((task, sandbox.execute(task, payloads[task["instance_key"]])))
            except BaseException as exc:  # a bug in the runner itself: hand it to the caller
                finished.put((None, exc))
            finally:
                sandbox.close()
                finished.put(_FINISHED)

        threads = [threading.Thread(target=serve, args=(s,), daemon=True) for s in sandboxes]
        for thread in threads:
            thread.start()
        running = len(threads)
        try:
            while running:
                item = finished.get()
                if item is _FINISHED:
                    running -= 1
                    continue
                task, result = item
                if task is None:
                    raise result
                if not stop.is_set():
                    yield task, result
        finally:
            stop.set()
            for sandbox in sandboxes:
                sandbox.kill()
            for thread in threads:
                thread.join(timeout=10)


_thread_state = threading.local()


def run_in_thread_sandbox(task: dict, payload: dict, setup_limit: float = DEFAULT_SETUP_LIMIT) -> dict:
    """Run one task in this thread's sandbox (created on first use); the Dask task function."""
    sandbox = getattr(_thread_state, "sandbox", None)
    if sandbox is None:
        sandbox = _thread_state.sandbox = Sandbox(setup_limit=setup_limit)
    return sandbox.execute(task, payload)


#: Seconds to wait for a Dask scheduler before giving up (one error line).
DASK_CONNECT_TIMEOUT = 30


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


class DaskExecutor:
    """Runs on a Dask ``distributed`` cluster.

    Parameters
    ----------
    scheduler : str, optional
        Scheduler address (``tcp://host:8786``); ignored when ``client`` is given.
    client : distributed.Client, optional
        An existing client (for example one on a ``LocalCluster``).
    setup_limit : float
        Seconds a worker may take to start and warm a solver up.

    Notes
    -----
    qubo-bench (and any plugin solver) must be importable on the Dask workers. Instance
    payloads are scattered once each; every run is a separate Dask task (``pure=False``).
    """

    def __init__(self, scheduler: str | None = None, *, client=None, setup_limit: float = DEFAULT_SETUP_LIMIT):
        if client is None and not scheduler:
            raise InputError("the dask executor needs --scheduler ADDRESS")
        if client is None:
            from qubo_bench.extras import require_extra

            require_extra("dask", "the dask executor")
        self.scheduler = scheduler
        self.client = client
        self._own_client = False
        self.setup_limit = setup_limit

    def _connect(self):
        from distributed import Client

        try:
            return Client(self.scheduler, timeout=DASK_CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"cannot reach the Dask scheduler at {self.scheduler}: {_one_line(exc)}") from None

    def connect(self) -> None:
        """Connect to the scheduler now (the command does it before it opens the store or builds
        anything, so that an unreachable scheduler fails first, leaving nothing behind)."""
        if self.client is None:
            self.client = self._connect()
            self._own_client = True

    def run(self, tasks, payloads, *, claim=None):
        """Run ``tasks`` on the cluster; yield ``(task, result)`` as they finish.

        Every task is submitted at once, so ``claim(task) -> bool`` (see
        :meth:`LocalExecutor.run`) is asked for all of them before submission.
        """
        from distributed import as_completed

        tasks = [t for t in tasks if claim is None or claim(t)]
        if not tasks:
            return
        client = self.client or self._connect()
        futures = {}
        try:
            used = {t["instance_key"] for t in tasks}
            # A list, not the dict itself: scattering a dict scatters its values under its keys.
            scattered = {key: client.scatter([payloads[key]], hash=False)[0] for key in used}
            for task in tasks:
                future = client.submit(run_in_thread_sandbox, task, scattered[task["instance_key"]],
                                       self.setup_limit, pure=False, key=f"qubo-bench-run-{task['run_key']}")
                futures[future] = task
            for future in as_completed(futures):
                task = futures[future]
                try:
                    result = future.result()
                except Exception as exc:  # the Dask worker itself died or the task was lost
                    result = {"status": "error", "message": f"dask: {type(exc).__name__}: {exc}"}
                yield task, result
        finally:
            for future in futures:
                future.cancel()
            if self.client is None or self._own_client:
                client.close()
                self.client, self._own_client = None, False
