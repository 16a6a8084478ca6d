"""Any executable as a solver: write the problem to a file, run the program, read its answer.

The ``command`` parameter is a template split with :func:`shlex.split` (never through a shell) whose
words may hold the placeholders ``{problem}`` (the problem file, required), ``{time_limit}`` (seconds),
``{seed}`` and ``{output_file}`` (a file the program may write its answer to). ``input`` names the
format written to ``{problem}`` (:data:`INPUT_SUFFIXES`); ``output`` how the answer is read:

``mqlib``
    MQLib's stdout (or ``{output_file}``): the result line ``limit,heuristic,"file",best,seconds,
    [value:time;...]`` and, after ``-ps``, a ``Solution:`` line followed by one 0/1 per variable.
``spins``
    One ±1 or 0/1 per variable (whitespace-separated), from ``{output_file}`` when the template names
    it, else from stdout. 0/1 values are x with s = 2x − 1.
``json``
    ``{"spins": [...], "trace": [[seconds, value], ...]}`` (``trace`` optional), same place.

**Trust.** The energy of a run is recomputed from the returned spins (:meth:`Solver.solve`); what the
program says of its best goes to ``info["program_energy"]`` (with ``info["program_energy_mismatch"]``
when it differs). The program's values are in its input format's objective and become energies by
:func:`value_to_energy`: E = c − v for ``mqlib`` and ``orlib`` (maximise xᵀWx), E = c + v for ``qubo``
(minimise), E = v for ``npz`` and ``bqm`` (the Ising energy), c being the constant the file cannot
hold. The history of new bests becomes the run's trace, each time shifted by the seconds from the
start of the run to the program's launch, without the writing of the problem file (done once per
problem, in ``info["write_seconds"]`` and the wall time), each energy no lower than the recomputed
final energy (a claim below the returned spins is not believed).

**Failures.** A missing executable, a non-zero exit, a program still running ``grace`` seconds after
its time limit (counted like the trace, from the start of the run without the file's writing;
killed, with its process group), output that does not parse and a wrong number of values each raise
:class:`CommandFailed` with one line; the harness records it as that run's error.

**Sandbox.** The program runs in its own process group and is killed with its parent (Linux's
``PR_SET_PDEATHSIG``), so a campaign's hard limit, which kills the worker, ends it too.

Problem files are written once per problem (content hash) and format into a private temporary
directory, so the seeds of one instance do not rewrite it.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import signal
import string
import subprocess
import sys
import tempfile
import time
import weakref

import numpy as np

from solvers.params import ParameterError, check_choice, check_float
from solvers.base import Deadline, Solver, SolverOutput
from solvers.harness import recompute_tolerance
from solvers.problem import IsingProblem

__all__ = ["CommandSolver", "CommandFailed", "INPUT_SUFFIXES", "OUTPUTS", "PLACEHOLDERS", "value_to_energy",
           "parse_mqlib_output", "parse_spins_text", "parse_json_output"]

#: Input formats and the suffix of the problem file written for each.
INPUT_SUFFIXES = {"mqlib": ".mqlib", "orlib": ".bqp", "bqm": ".bqm", "npz": ".npz", "qubo": ".qubo"}
#: How the program's answer is read.
OUTPUTS = ("mqlib", "spins", "json")
#: The placeholders a command template may use.
PLACEHOLDERS = ("problem", "time_limit", "seed", "output_file")

#: Characters of the program's stderr quoted in a failure message.
_STDERR_TAIL = 300


class CommandFailed(RuntimeError):
    """The program failed (one line: what happened, with the tail of its stderr)."""


def value_to_energy(value: float, input_format: str, constant: float) -> float:
    """The Ising energy of an objective value the program reports, in its input format's sign."""
    if input_format in ("mqlib", "orlib"):
        return constant - value
    if input_format == "qubo":
        return constant + value
    return value


def _one_line(text: str, limit: int = _STDERR_TAIL) -> str:
    words = " ".join(str(text).split())
    return words if len(words) <= limit else "…" + words[-limit:]


# ------------------------------------------------------------------------------ parsing the answer


_MQLIB_RESULT = re.compile(r'^(?P<limit>[^,]*),(?P<heuristic>[^,]*),"(?P<file>.*)",(?P<best>[^,]+),'
                           r'(?P<runtime>[^,]+),\[(?P<history>[^\]]*)\]\s*$')


def parse_mqlib_output(text: str) -> tuple[np.ndarray, float, float, list]:
    """MQLib's stdout with ``-ps``.

    Returns
    -------
    x : (n,) int8 of 0/1
    best : float
        The objective value MQLib reports (xᵀWx, maximised).
    runtime : float
        MQLib's own seconds (from after reading the file).
    history : list of (seconds, value)
        Its new bests.

    Raises
    ------
    ValueError
        No result line, a malformed one, or no ``Solution:`` block.
    """
    lines = [line.strip() for line in text.splitlines()]
    result = next((m for m in map(_MQLIB_RESULT.match, lines) if m), None)
    if result is None:
        first = next((line for line in lines if line), "")
        raise ValueError(f"no MQLib result line 'limit,heuristic,\"file\",best,seconds,[history]' (first line: "
                         f"{_one_line(first, 120)!r})")
    try:
        best, runtime = float(result["best"]), float(result["runtime"])
        history = []
        for item in filter(None, result["history"].split(";")):
            value, _, seconds = item.partition(":")
            history.append((float(seconds), float(value)))
    except ValueError:
        raise ValueError(f"malformed MQLib result line {_one_line(result.group(0), 120)!r}") from None
    if "Solution:" not in lines:
        raise ValueError("MQLib printed no solution (add -ps to the command)")
    tokens = " ".join(lines[lines.index("Solution:") + 1:]).split()
    if not all(t in ("0", "1") for t in tokens):
        raise ValueError("MQLib's solution holds values other than 0 and 1")
    return np.array([int(t) for t in tokens], dtype=np.int8), best, runtime, history


def parse_spins_text(text: str) -> np.ndarray:
    """Spins from whitespace-separated ±1 values, or 0/1 values x (s = 2x − 1)."""
    tokens = text.split()
    values = set(tokens)
    if values <= {"1", "+1", "-1"}:
        return np.array([-1 if t == "-1" else 1 for t in tokens], dtype=np.int8)
    if values <= {"0", "1"}:
        return np.array([1 if t == "1" else -1 for t in tokens], dtype=np.int8)
    odd = sorted(values - {"0", "1", "+1", "-1"})
    if odd:
        raise ValueError(f"spins must be ±1 or 0/1, got {_one_line(odd[0], 40)!r}")
    raise ValueError("spins mix -1 and 0 (give ±1 or 0/1)")


def parse_json_output(text: str) -> tuple[np.ndarray, list]:
    """``{"spins": [...], "trace": [[seconds, value], ...]}``: spins (±1 or 0/1) and the trace."""
    try:
        payload = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"output is not JSON ({exc})") from None
    if not isinstance(payload, dict) or not isinstance(payload.get("spins"), list):
        raise ValueError('JSON output needs an object with a "spins" list')
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in payload["spins"]):
        raise ValueError('"spins" must hold integers ±1 or 0/1')
    spins = parse_spins_text(" ".join(str(v) for v in payload["spins"]))
    trace = payload.get("trace", [])
    try:
        trace = [(float(t), float(v)) for t, v in trace]
    except (TypeError, ValueError):
        raise ValueError('"trace" must be a list of [seconds, value] pairs') from None
    if not all(math.isfinite(t) and math.isfinite(v) for t, v in trace):
        raise ValueError('"trace" holds a value that is not finite')
    return spins, trace


# ------------------------------------------------------------------------------ the process


def _parent_death_signal():
    """A ``preexec_fn`` that makes the child receive SIGKILL when its parent dies (Linux), or None."""
    if not sys.platform.startswith("linux"):
        return None
    import ctypes

    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    PR_SET_PDEATHSIG = 1

    def preexec():
        prctl(PR_SET_PDEATHSIG, signal.SIGKILL)

    return preexec


def _kill_group(process) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except OSError:
        pass
    process.wait()


class CommandSolver(Solver):
    """An external program as a solver (see the module docstring).

    Parameters
    ----------
    command : str
        The command template, e.g. ``"/opt/MQLib -fQ {problem} -h BURER2002 -r {time_limit} -s {seed} -ps"``.
    input : {"mqlib", "orlib", "bqm", "npz", "qubo"}
        Format of the problem file given as ``{problem}``.
    output : {"mqlib", "spins", "json"}
        How the answer is read.
    grace : float
        Seconds after the time limit (counted from the start of the run, without the writing of the
        problem file) before the program is killed; keep the file's writing + time limit + grace
        below a campaign's ``hard_limit``.
    default_time_limit : float
        What ``{time_limit}`` says when the run has no time limit (the program is killed
        ``grace`` seconds after it all the same).
    """

    name = "command"
    accepts_sparse = True  # npz and bqm hold a sparse Q; the text formats are written from it
    #: The program is handed {time_limit} on either budget and decides itself how to use it (MQLib's
    #: heuristics search until it); on a time budget the run is recorded as such.
    supports_time_budget = True

    def __init__(self, *, command: str | None = None, input: str = "mqlib", output: str = "mqlib",
                 grace: float = 10.0, default_time_limit: float = 10.0):
        if isinstance(command, (tuple, list)):
            raise ParameterError("command: parameter command must be one string, got a list (a comma in a --param "
                                 "value splits it; write the command in a campaign file's params instead)")
        if not isinstance(command, str) or not command.strip():
            raise ParameterError("command: parameter command is required: the program and its arguments, with "
                                 "{problem} (and {time_limit}, {seed}, {output_file} where it takes them)")
        self.command = command
        self.input = check_choice("command", "input", input, tuple(INPUT_SUFFIXES))
        self.output = check_choice("command", "output", output, OUTPUTS)
        self.grace = check_float("command", "grace", grace, minimum=0.0)
        self.default_time_limit = check_float("command", "default_time_limit", default_time_limit, positive=True)
        self._words = self._parse_template(command)
        self._files = None  # (directory, {(content hash, format): (path, constant)}), made on first use
        self._last = None  # (problem, its key): the worker hands the same object to every seed

    @staticmethod
    def _parse_template(command: str) -> list[str]:
        try:
            words = shlex.split(command)
        except ValueError as exc:
            raise ParameterError(f"command: cannot split the command {command!r}: {exc}") from None
        used = set()
        for word in words:
            try:
                fields = [name for _, name, spec, conversion in string.Formatter().parse(word) if name is not None]
            except ValueError as exc:
                raise ParameterError(f"command: bad placeholder in {word!r}: {exc} (write {{{{ for a literal brace)") from None
            unknown = [name for name in fields if name not in PLACEHOLDERS]
            if unknown:
                raise ParameterError(f"command: unknown placeholder {{{unknown[0]}}} in {word!r}; the placeholders are "
                                     + ", ".join("{" + p + "}" for p in PLACEHOLDERS))
            used.update(fields)
        if "problem" not in used:
            raise ParameterError("command: the command must name the problem file with {problem}")
        return words

    # ------------------------------------------------------------------ files

    def _problem_file(self, problem: IsingProblem) -> tuple[str, float]:
        """(path, constant c) of the problem written in the input format, written once per problem."""
        from solvers.formats import write_problem

        if self._files is None:
            directory = tempfile.mkdtemp(prefix="qubo-bench-command-")
            weakref.finalize(self, shutil.rmtree, directory, True)
            self._files = (directory, {})
        directory, written = self._files
        if self._last is not None and self._last[0] is problem and self._last[1] in written:
            return written[self._last[1]]  # the same (immutable) problem object: no rehash (1.7 s at n = 3 000)
        key = (problem.content_hash(), self.input)
        self._last = (problem, key)
        if key not in written:
            for path, _ in written.values():  # keep one problem file: instances can be large
                os.unlink(path)
            written.clear()
            path = os.path.join(directory, f"problem-{key[0][:16]}{INPUT_SUFFIXES[self.input]}")
            constant = write_problem(path, problem, self.input, comment=f"qubo-bench command solver: {problem.name}")
            written[key] = (path, 0.0 if constant is None else constant)
        return written[key]

    # ------------------------------------------------------------------ solving

    def _solve(self, problem: IsingProblem, *, seed: int, deadline: Deadline) -> SolverOutput:
        started = time.perf_counter()
        path, constant = self._problem_file(problem)
        written = time.perf_counter()
        limit = deadline.time_limit if deadline.time_limit is not None else self.default_time_limit
        run_directory = tempfile.mkdtemp(prefix="run-", dir=self._files[0])
        try:
            output_file = os.path.join(run_directory, "answer.txt")
            values = {"problem": path, "time_limit": format(limit, "g"), "seed": str(seed), "output_file": output_file}
            argv = [word.format(**values) for word in self._words]
            reads_file = any("{output_file}" in word for word in self._words)
            # The problem file is written once per problem (the harness's conversion, not the program's work):
            # neither the kill deadline nor the trace counts it; wall_time and info["write_seconds"] do.
            launch = deadline.elapsed() - (written - started)
            stdout, program_seconds = self._run(argv, run_directory, kill_at=limit + self.grace - launch)
            parsing = time.perf_counter()
            text = stdout
            if reads_file:
                if not os.path.exists(output_file):
                    raise CommandFailed(f"{_one_line(argv[0], 80)} wrote no {{output_file}}")
                with open(output_file, encoding="utf-8", errors="replace") as stream:
                    text = stream.read()
            spins, best, runtime, history = self._parse(text, problem.n)
        finally:
            shutil.rmtree(run_directory, ignore_errors=True)
        energy = problem.energy(spins)
        # Flat keys ending in _seconds: the store knows them as wall-clock values.
        info = {"write_seconds": written - started, "program_seconds": program_seconds,
                "parse_seconds": time.perf_counter() - parsing}
        if runtime is not None:
            info["program_runtime_seconds"] = runtime
        if best is not None:
            claimed = value_to_energy(best, self.input, constant)
            info["program_energy"] = claimed
            if abs(claimed - energy) > max(recompute_tolerance(problem), 1e-9 * abs(energy)):
                info["program_energy_mismatch"] = claimed - energy
        trace = [(launch + t, max(value_to_energy(v, self.input, constant), energy)) for t, v in history]
        return SolverOutput(spins=spins, trace=trace, info=info)

    def _run(self, argv, directory, *, kill_at: float) -> tuple[str, float]:
        """Run ``argv``; its stdout and wall seconds, or :class:`CommandFailed`."""
        stdout_path, stderr_path = os.path.join(directory, "stdout"), os.path.join(directory, "stderr")
        start = time.perf_counter()
        with open(stdout_path, "wb") as out, open(stderr_path, "wb") as err:
            try:
                process = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                           start_new_session=True, preexec_fn=_parent_death_signal())
            except FileNotFoundError:
                raise CommandFailed(f"executable not found: {argv[0]}") from None
            except PermissionError:
                raise CommandFailed(f"not executable: {argv[0]}") from None
            except OSError as exc:
                raise CommandFailed(f"cannot run {argv[0]}: {exc.strerror or exc}") from None
            try:
                code = process.wait(timeout=max(0.0, kill_at))
            except subprocess.TimeoutExpired:
                _kill_group(process)
                elapsed = time.perf_counter() - start
                raise CommandFailed(f"{argv[0]} killed after {elapsed:.3g} s: still running {self.grace:g} s after "
                                    "its time limit") from None
            except BaseException:
                _kill_group(process)
                raise
        seconds = time.perf_counter() - start
        with open(stdout_path, encoding="utf-8", errors="replace") as stream:
            stdout = stream.read()
        if code != 0:
            with open(stderr_path, encoding="utf-8", errors="replace") as stream:
                detail = _one_line(stream.read()) or _one_line(stdout)
            how = f"killed by signal {-code}" if code < 0 else f"exited with status {code}"
            raise CommandFailed(f"{argv[0]} {how}" + (f": {detail}" if detail else ""))
        return stdout, seconds

    def _parse(self, text: str, n: int):
        """(spins, best value or None, program runtime or None, history) of the program's answer."""
        best = runtime = None
        history = []
        try:
            if self.output == "mqlib":
                x, best, runtime, history = parse_mqlib_output(text)
                spins = (2 * x.astype(np.int16) - 1).astype(np.int8)
            elif self.output == "json":
                spins, history = parse_json_output(text)
            else:
                spins = parse_spins_text(text)
        except ValueError as exc:
            raise CommandFailed(f"cannot read the program's {self.output} output: {exc}") from None
        if spins.shape != (n,):
            raise CommandFailed(f"the program returned {spins.size} values; the problem has {n} variables")
        return spins, best, runtime, history
