"""Stress: kill a campaign with SIGKILL twice, resume it, and look for duplicate runs (issue 23).

Each trial, in a fresh folder with a cold numba cache (``NUMBA_CACHE_DIR`` of its own; with
``--cache shared`` the first trial's only) and with ``--busy`` busy loops keeping the cores busy:

1. ``timeout -s KILL K python -m qubo_bench run [--campaign C] --db S --quiet``, ``--kills`` times
   (``timeout`` kills the whole process group: the runner and its workers);
2. ``python -m qubo_bench run ... --db S --quiet`` to resume, to the end or for ``--resume-limit``
   seconds (then killed too);
3. the store is read: runs that repeat another's natural key (instance key, kind, solver,
   parameters, seed, time limit: impossible by the store's UNIQUE index), runs that repeat another's
   (instance label, family, kind, solver label, parameters, seed) (what an export shows: more than
   one would mean an instance whose key changed between processes), instance labels with several
   instance keys, and whether the resume exited 0.

Not part of the test suite (it takes minutes per trial). One JSON line per trial on stdout, then a
summary; ``--keep`` keeps the trial folders.

    python benchmarks/stress_kill_resume.py --trials 20 --kill-after 20
    python benchmarks/stress_kill_resume.py --campaign-file benchmarks/stress_kill_resume.toml --cache shared
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, REPO)
from qubo_bench.results.sql_schema import NATURAL_KEY_INDEX  # noqa: E402


def _busy_loops(count: int) -> list:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(count)]


def _run(argv, env, limit=None) -> tuple:
    """Run ``argv`` (killed with its process group after ``limit`` s); (exit status, stderr tail, seconds)."""
    command = (["timeout", "-s", "KILL", str(limit)] if limit else []) + argv
    began = time.monotonic()
    done = subprocess.run(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return done.returncode, done.stderr.strip().splitlines()[-3:], time.monotonic() - began


def inspect(path: str) -> dict:
    """Counts of the duplicate checks on the store at ``path``."""
    if not os.path.exists(path):
        return {"runs": 0, "natural_key_duplicates": 0, "label_duplicates": 0, "labels_with_several_keys": 0}
    conn = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    try:
        if not conn.execute("SELECT 1 FROM sqlite_master WHERE name = 'runs'").fetchone():  # killed while creating
            return {"runs": 0, "natural_key_duplicates": 0, "label_duplicates": 0, "labels_with_several_keys": 0}
        def count(sql):
            return int(conn.execute(sql).fetchone()[0] or 0)

        return {
            "runs": count("SELECT COUNT(*) FROM runs"),
            "natural_key_duplicates": count(
                "SELECT SUM(c - 1) FROM (SELECT COUNT(*) AS c FROM runs GROUP BY instance_key, kind, solver_name, "
                "IFNULL(params, ''), IFNULL(seed, -1), IFNULL(time_limit, -1.0) HAVING c > 1)"),
            "label_duplicates": count(
                "SELECT SUM(c - 1) FROM (SELECT COUNT(*) AS c FROM runs GROUP BY instance, family, kind, solver, "
                "IFNULL(params, ''), IFNULL(seed, -1) HAVING c > 1)"),
            "labels_with_several_keys": count(
                "SELECT COUNT(*) FROM (SELECT instance, family FROM runs GROUP BY instance, family "
                "HAVING COUNT(DISTINCT instance_key) > 1)"),
            "natural_key_index": count(f"SELECT COUNT(*) FROM sqlite_master WHERE name = '{NATURAL_KEY_INDEX}'"),
        }
    finally:
        conn.close()


def trial(number: int, args, root: str) -> dict:
    folder = os.path.join(root, f"trial-{number:02d}")
    os.makedirs(folder)
    cache = os.path.join(folder if args.cache == "cold" else root, "numba-cache")
    env = dict(os.environ, NUMBA_CACHE_DIR=cache,
               PYTHONPATH=os.pathsep.join(p for p in (REPO, os.environ.get("PYTHONPATH")) if p))
    db = os.path.join(folder, "store.sqlite")
    argv = [sys.executable, "-m", "qubo_bench", "run", "--db", db, "--quiet"]
    if args.campaign_file:
        argv.insert(4, os.path.abspath(args.campaign_file))
    elif args.campaign:
        argv += ["--campaign", args.campaign]
    busy = _busy_loops(args.busy)
    record = {"trial": number, "load_before": round(os.getloadavg()[0], 2), "kills": []}
    try:
        rng = random.Random(number)
        for _ in range(args.kills):
            after = args.kill_after if args.kill_after_max is None else rng.uniform(args.kill_after, args.kill_after_max)
            code, _tail, seconds = _run(argv, env, round(after, 1))
            record["kills"].append({"exit": code, "seconds": round(seconds, 1), **inspect(db)})
        code, tail, seconds = _run(argv, env, args.resume_limit)
        record.update(resume_exit=code, resume_seconds=round(seconds, 1), resume_stderr=tail)
    finally:
        for process in busy:
            process.kill()
            process.wait()
    record.update(inspect(db), load_after=round(os.getloadavg()[0], 2))
    if not args.keep:
        shutil.rmtree(folder, ignore_errors=True)
    return record


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--kills", type=int, default=2, help="SIGKILLs before the resume (default 2)")
    parser.add_argument("--kill-after", type=float, default=20.0, help="seconds before each kill (default 20)")
    parser.add_argument("--kill-after-max", type=float, default=None,
                        help="kill after a time drawn uniformly in [--kill-after, this] (seeded by the trial number), "
                        "so that kills land before, during and after the runs whatever the load")
    parser.add_argument("--resume-limit", type=float, default=None,
                        help="kill the resume too after this many seconds (default: let it finish)")
    parser.add_argument("--campaign", default=None, help="shipped campaign name (default: the default campaign)")
    parser.add_argument("--campaign-file", default=None,
                        help="a campaign file instead (benchmarks/stress_kill_resume.toml: a small cut of the default)")
    parser.add_argument("--busy", type=int, default=2, help="busy loops kept running beside each trial (default 2)")
    parser.add_argument("--cache", choices=("cold", "shared"), default="cold",
                        help="cold: a new numba cache per trial; shared: one cache for all trials, cold for the "
                        "first only (default cold)")
    parser.add_argument("--keep", action="store_true", help="keep the trial folders")
    args = parser.parse_args(argv)
    root = tempfile.mkdtemp(prefix="qubo-bench-stress-")
    records = []
    for number in range(args.trials):
        record = trial(number, args, root)
        records.append(record)
        print(json.dumps(record), flush=True)
    finished = args.resume_limit is None
    bad = [r for r in records if r["natural_key_duplicates"] or r["label_duplicates"] or r["labels_with_several_keys"]
           or (finished and r["resume_exit"] != 0)]
    print(json.dumps({
        "trials": len(records), "with_duplicates_or_failed_resume": len(bad),
        "natural_key_duplicates": sum(r["natural_key_duplicates"] for r in records),
        "label_duplicates": sum(r["label_duplicates"] for r in records),
        "runs_per_trial": sorted({r["runs"] for r in records}),
        "runs_after_kills": [[k["runs"] for k in r["kills"]] for r in records],
        "resume_exits": sorted({r["resume_exit"] for r in records}),
    }))
    if not args.keep:
        shutil.rmtree(root, ignore_errors=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
