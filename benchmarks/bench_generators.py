"""Benchmark: generation time per family at 10⁴ and 10⁵ faces (median of 3), and the log–log slope.

Run: ``python benchmarks/bench_generators.py [--faces 10000,100000] [--repeats 3]``. Each family's
size knobs are set from the target face count F (patches, walls, shapes follow F, as in the scale
campaign); the time is :func:`qubo_bench.generators.generate`, which includes the strict patch
extraction that records the ground truth. The slope is fitted between the smallest and largest F
on the faces actually produced. The load average is printed beside the figures: the machine is shared.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys

from qubo_bench.generators import generate
from qubo_bench.patches import extract_patches
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the benchmarks' helpers, also when imported by path
from timing import median_time  # noqa: E402


def family_params(faces: int) -> list:
    """(family, params) with about ``faces`` faces each."""
    walls = max(1, faces // 42)  # resolution 2: about 42 faces per wall and cell
    return [
        ("soup3d", {"shape": "torus", "faces": faces}),
        ("gaps3d", {"shape": "torus", "faces": faces, "patches": max(1, faces // 16)}),
        ("cracks3d", {"shape": "torus", "faces": faces, "patches": max(1, faces // 8)}),
        ("attachments3d", {"faces": faces, "patches": max(1, faces // 16), "open_parts": 32, "closed_parts": 16}),
        ("nonmanifold3d", {"walls": walls, "fins": max(1, walls // 2), "resolution": 2}),
        ("random2d", {"shapes": max(1, faces // 50), "pieces": 10, "segments": 60}),  # 50 segments a shape
    ]


def generate_time(family: str, params: dict, repeats: int) -> tuple:
    """(median seconds of generate, faces, patches)."""
    seconds, instance = median_time(lambda: generate(family, seed=0, **params), repeats)
    return seconds, instance.n_faces, extract_patches(instance).n_patches


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--faces", default="10000,100000", help="target face counts, comma-separated")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    targets = [int(f) for f in args.faces.split(",")]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"python {platform.python_version()}; load average before: {os.getloadavg()[0]:.2f}")
    for family, params in family_params(1000):
        generate(family, seed=0, **params)  # imports, numba caches
    print(f"{'family':<15}{'target F':>10}{'faces':>10}{'patches':>9}{'median s':>10}")
    measured = {}
    for target in targets:
        for family, params in family_params(target):
            seconds, faces, patches = generate_time(family, params, args.repeats)
            measured.setdefault(family, []).append((faces, seconds))
            print(f"{family:<15}{target:>10}{faces:>10}{patches:>9}{seconds:>10.3f}", flush=True)
    if len(targets) > 1:
        print("log–log slope of time against faces (smallest to largest F):")
        for family, points in measured.items():
            (f1, t1), (f2, t2) = points[0], points[-1]
            print(f"  {family:<15}{math.log(t2 / t1) / math.log(f2 / f1):6.2f}")
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
