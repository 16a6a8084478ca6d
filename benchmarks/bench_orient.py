"""Timing of ``qubo-bench orient`` (issue 14 §3): startup, and end to end inside Python.

End to end is read (OBJ) → patches → assemble → rays → solve → sign → write (OBJ), as
``qubo_bench.commands.orient`` does it, with the default ``auto`` orienter, on meshes of the meshes
extra corrupted by a generator; libigl's ``bfs_orient`` + ``orient_outward`` is timed on the same
faces. Each figure is the median of ``--repeats`` runs after one warm-up run (first call of the
session, which loads the numba caches and the ray engine, is reported apart).

    python benchmarks/bench_orient.py [--repeats 5] [--cases gaps3d:pymeshlab/airplane:200 ...]
    python benchmarks/bench_orient.py --cli [--repeats 3] [--cases cracks3d:pymeshlab/bunny:200:sub2 ...]

``--cli`` times the command itself, ``python -m qubo_bench orient IN.obj -o OUT.obj``, each run a
fresh process (cold: imports, numba cache loads, everything), with the stage times it prints and its
peak RSS; the default CLI cases are the issue-20 sizes: the 898 752-face bunny (pymeshlab's bunny
subdivided twice, ``sub2``) with cracks, and the cow with gaps (2 929 faces).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

#: family:mesh:patches[:no-connect][:subN]; "no-connect" keeps the cracks apart (200 patches on 10 796
#: faces); "subN" subdivides the mesh N times (4^N × the faces).
DEFAULT_CASES = ["gaps3d:pymeshlab/airplane:200", "cracks3d:pymeshlab/airplane:200",
                 "cracks3d:pymeshlab/airplane:200:no-connect", "gaps3d:pymeshlab/cow:200"]
CLI_CASES = ["cracks3d:pymeshlab/bunny:200:sub2", "gaps3d:pymeshlab/bunny:200:sub2", "gaps3d:pymeshlab/cow:50"]


def parse_case(case: str):
    """(family, mesh, patches, connect, subdivide) of a case string."""
    family, mesh, patches, *flags = case.split(":")
    subdivide = next((int(f[3:]) for f in flags if f.startswith("sub")), 0)
    return family, mesh, int(patches), "no-connect" not in flags, subdivide


def cli_once(path: str, out: str):
    """One cold ``qubo-bench orient`` process: (wall seconds, stage times, peak RSS in bytes)."""
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "qubo_bench", "orient", path, "-o", out],
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    text = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if status != 0:
        raise RuntimeError(f"orient failed on {path}")
    line = next(line for line in text.splitlines() if line.startswith("time: "))
    stages = {name: float(value.rstrip("s")) for name, value in (item.split() for item in line[6:].split(", "))}
    return wall, stages, usage.ru_maxrss * 1024


def cli_main(cases, repeats: int) -> int:
    from qubo_bench.generators import generate
    from qubo_bench.geometry_io import write_geometry

    print(f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases:
            family, mesh, patches, connect, subdivide = parse_case(case)
            instance = generate(family, seed=0, mesh=mesh, patches=patches, subdivide=subdivide)
            source, out = os.path.join(tmp, "in.obj"), os.path.join(tmp, "out.obj")
            write_geometry(instance, source)
            cli_once(source, out)  # warm the page cache and numba's cache files
            runs = [cli_once(source, out) for _ in range(repeats)]
            wall = statistics.median(r[0] for r in runs)
            stages = {k: statistics.median(r[1].get(k, 0.0) for r in runs) for k in runs[0][1]}
            rss = max(r[2] for r in runs)
            print(f"{case}: {instance.n_faces} faces: CLI wall {wall:.2f} s (median of {repeats}; "
                  f"all {', '.join(f'{r[0]:.2f}' for r in runs)}), peak RSS {rss / 1e6:.0f} MB; "
                  + ", ".join(f"{k} {v:.3f}" for k, v in stages.items()) + f"; load {os.getloadavg()[0]:.1f}",
                  flush=True)
    return 0


def startup_seconds(repeats: int) -> float:
    """Median wall time of ``python -m qubo_bench orient --help`` in a fresh process."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "qubo_bench", "orient", "--help"], check=True,
                       stdout=subprocess.DEVNULL)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def orient_once(path: str, out: str, connect: bool = True):
    from qubo_bench.geometry_io import load_geometry, write_geometry
    from qubo_bench.orienters import get_orienter
    from qubo_bench.orienters.energy_orienters import orient_by_energy

    start = time.perf_counter()
    instance = load_geometry(path)
    orienter = get_orienter("auto", connect=connect)
    flipped, info = orient_by_energy(instance, energy=orienter.energy, seed=0, **orienter.get_params())
    write_geometry(instance, out, faces_flipped=flipped)
    return time.perf_counter() - start, info


def igl_once(path: str) -> float:
    from qubo_bench.geometry_io import load_geometry
    from qubo_bench.orienters import get_orienter

    instance = load_geometry(path)
    return get_orienter("igl").orient(instance, seed=0).wall_time


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--cases", nargs="*", default=None, help="family:mesh:patches[:no-connect][:subN]")
    parser.add_argument("--cli", action="store_true", help="time the command in fresh processes (with peak RSS)")
    args = parser.parse_args(argv)
    if args.cli:
        return cli_main(args.cases or CLI_CASES, args.repeats)
    args.cases = args.cases or DEFAULT_CASES
    print(f"load average {os.getloadavg()[0]:.1f} (2 cores)")
    print(f"startup (orient --help, fresh process): {startup_seconds(args.repeats):.3f} s median of {args.repeats}")
    from qubo_bench.generators import generate
    from qubo_bench.geometry_io import write_geometry

    with tempfile.TemporaryDirectory() as tmp:
        first = None
        for case in args.cases:
            family, mesh, patches, connect, subdivide = parse_case(case)
            instance = generate(family, seed=0, mesh=mesh, patches=patches, subdivide=subdivide)
            source = os.path.join(tmp, "in.obj")
            write_geometry(instance, source)
            out = os.path.join(tmp, "out.obj")
            cold, _ = orient_once(source, out, connect)
            first = cold if first is None else first
            runs = [orient_once(source, out, connect) for _ in range(args.repeats)]
            total = statistics.median(t for t, _ in runs)
            info = runs[0][1]
            stages = {k: statistics.median(r[1]["stage_times"].get(k, 0.0) for r in runs) for k in info["stage_times"]}
            igl = statistics.median(igl_once(source) for _ in range(args.repeats))
            print(f"{case}: {instance.n_faces} faces, {info['n_patches']} patches after joining, solver {info['solver']}: "
                  f"end to end {total:.3f} s (first call of the session {cold:.3f} s); "
                  + ", ".join(f"{k} {v:.3f}" for k, v in stages.items()) + f"; igl {igl:.3f} s")
        print(f"load average {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
