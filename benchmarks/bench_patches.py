"""Benchmark: patch extraction time against the number of faces (median of several runs).

Run: ``python benchmarks/bench_patches.py``. Meshes are icospheres with 5% of the faces deleted
and half of the rest flipped, plus a soup of the same size.
"""

import os
import platform
import sys

import numpy as np
import trimesh

from qubo_bench.patches import extract_patches
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the benchmarks' helpers, also when imported by path
from timing import median_time  # noqa: E402


def corrupted_icosphere(level, seed=0):
    sphere = trimesh.creation.icosphere(subdivisions=level)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    rng = np.random.default_rng(seed)
    faces = faces[rng.random(len(faces)) < 0.95]
    flip = rng.random(len(faces)) < 0.5
    faces[flip] = faces[flip, ::-1]
    return vertices, faces


def patches_time(vertices, faces, repeats=5):
    return median_time(lambda: extract_patches((vertices, faces)), repeats)[0]


def main():
    print(f"machine: {platform.processor() or platform.machine()}, python {platform.python_version()}")
    extract_patches(corrupted_icosphere(1))  # imports and caches
    print(f"{'mesh':<28}{'faces':>9}{'median s':>11}")
    for level in (4, 5, 6):
        vertices, faces = corrupted_icosphere(level)
        print(f"{'icosphere(%d), gaps+flips' % level:<28}{len(faces):>9}{patches_time(vertices, faces):>11.3f}")
        soup_vertices = vertices[faces].reshape(-1, 3)
        soup_faces = np.arange(len(soup_vertices)).reshape(-1, 3)
        print(f"{'soup':<28}{len(soup_faces):>9}{median_time(soup_vertices, soup_faces):>11.3f}")


if __name__ == "__main__":
    main()
