"""Benchmark of the energy assembly (issue 3): boundary method against the paper's facet quadrature.

Run ``python benchmarks/bench_assembly.py`` (``--quick`` for a smaller run, ``--json PATH`` to keep
the numbers; ``--scale [SPEC ...]`` for the issue-13 scale runs only: soups of 10³–10⁴ patches and
a Voronoi sphere of 10³ cells, time, phases and peak RSS per size). It reports, on instances of ≥ 10 000 faces and ≥ 50 patches (an icosphere cut into
Voronoi cells with gaps between them):

1. boundary-method time against facet-quadrature time at matched accuracy, on an instance whose
   patches are well separated ("separated") and on one whose patches touch at vertices across
   narrow gaps ("touching", where the facet quadrature converges only algebraically);
2. throughput in segment-pair evaluations per second per core, and the speed-up on 2 threads;
3. the log–log slope of boundary-method time against the number of boundary segments.

Kernels are compiled before timing; each time is the median of ``--repeats`` runs. Accuracy is the
largest off-diagonal error relative to the largest off-diagonal entry, against the boundary
method at order 16 (the facet quadrature has no diagonal). Both methods use ε = 1e-9 here, so the
comparison is against the paper's unregularized energy.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numba
import numpy as np
import trimesh

import assembly
from qubo_bench.instance import Instance
from qubo_bench.patches import extract_patches
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the benchmarks' helpers, also when imported by path
from timing import median_time  # noqa: E402

COMPARISON_EPS = 1e-9
QUADRATURE_DEGREES = (1, 2, 4, 6, 8, 10, 12, 16, 20, 30, 40)


def voronoi_sphere(level: int, n_cells: int = 60, gap: float = 0.12) -> Instance:
    """Outward icosphere (subdivision ``level``) cut into ``n_cells`` Voronoi cells of Fibonacci
    sites, dropping faces whose two nearest sites are within ``gap`` of equidistant."""
    sphere = trimesh.creation.icosphere(subdivisions=level)
    k = np.arange(n_cells) + 0.5
    z = 1 - 2 * k / n_cells
    r = np.sqrt(1 - z * z)
    phi = np.pi * (1 + 5**0.5) * k
    sites = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])  # (n_cells, 3)
    from scipy.spatial import cKDTree

    distances, _ = cKDTree(sites).query(sphere.triangles_center, k=2)  # (F, 2): no (F, n_cells) temporary
    keep = distances[:, 1] - distances[:, 0] > gap
    return Instance(np.asarray(sphere.vertices), np.asarray(sphere.faces[keep]), meta={"family": "voronoi-sphere"})


def torus_bands(n_bands: int, segments_per_patch: int, gap: float = 0.0, seed: int = 0, major: float = 1.0,
                minor: float = 0.25) -> Instance:
    """Torus cut into ``n_bands`` meridional bands, each a ring of triangles with two boundary loops.

    Every band has its own two rings of ``segments_per_patch // 2`` vertices on meridian circles,
    at angles φ_b + g/2 and φ_{b+1} − g/2 (g = ``gap`` × the band's angular width), so neighbouring
    bands share no vertex: with ``gap = 0`` their boundaries coincide (the hard near case, Λ ≠ 0),
    with ``gap > 0`` they are separated. Each band's faces are reversed with probability ½
    (``seed``), so orienting them is a real problem. Faces: 2 × ``segments_per_patch // 2`` per band.
    """
    s = max(3, segments_per_patch // 2)
    width = 2.0 * np.pi / n_bands
    phi0 = np.arange(n_bands) * width + 0.5 * gap * width  # (B,) first ring of each band
    phi1 = (np.arange(n_bands) + 1) * width - 0.5 * gap * width
    theta = 2.0 * np.pi * np.arange(s) / s  # (s,)
    phis = np.stack([phi0, phi1], axis=1)[:, :, None]  # (B, 2, 1)
    radius = major + minor * np.cos(theta)[None, None, :]
    vertices = np.stack([radius * np.cos(phis), radius * np.sin(phis),
                         np.broadcast_to(minor * np.sin(theta), (n_bands, 2, s))], axis=-1).reshape(-1, 3)
    band = np.arange(n_bands)[:, None]
    k = np.arange(s)[None, :]
    a = band * 2 * s + k  # ring 0 of the band, vertex k
    b = band * 2 * s + (k + 1) % s
    c, d = a + s, b + s  # ring 1
    faces = np.stack([np.stack([a, c, b], axis=-1), np.stack([b, c, d], axis=-1)], axis=2).reshape(-1, 3)
    flip = np.random.default_rng(seed).random(n_bands) < 0.5
    face_flip = np.repeat(flip, 2 * s)
    faces = np.where(face_flip[:, None], faces[:, ::-1], faces)
    meta = {"family": "torus-bands", "n_bands": n_bands, "segments_per_patch": 2 * s, "gap": gap, "seed": seed,
            "major": major, "minor": minor}
    return Instance(vertices, faces.astype(np.int64), truth_flipped=face_flip, meta=meta)


def offdiagonal_error(Q: np.ndarray, reference: np.ndarray) -> float:
    off = ~np.eye(len(Q), dtype=bool)
    return float(np.abs(Q - reference)[off].max() / np.abs(reference[off]).max())


def boundary(instance, patches, **kwargs):
    return assembly.boundary_matrix_3d(instance.vertices, patches.boundary_edges, patches.boundary_patch,
                                       patches.n_patches, **kwargs)


def quadrature(instance, patches, degree, faces=None, face_patch=None, n=None):
    faces = patches.oriented_faces if faces is None else faces
    face_patch = patches.face_patch if face_patch is None else face_patch
    n = patches.n_patches if n is None else n
    return assembly.facet_quadrature_matrix(instance.vertices, faces, face_patch, n, order=degree)


def neighbourhood(instance, patches, centre: int, partner: int, size: int = 6):
    """Faces, patch ids and boundary edges of patches ``centre``, ``partner`` and the nearest others.

    Returns
    -------
    faces (f, 3), face_patch (f,), edges (e, 2), edge_patch (e,), renumbered 0..size−1; size
    """
    centroids = np.array([instance.vertices[patches.oriented_faces[patches.face_patch == i]].mean(axis=(0, 1))
                          for i in range(patches.n_patches)])
    nearest = [int(i) for i in np.argsort(np.linalg.norm(centroids - centroids[centre], axis=1)) if i != partner]
    chosen = np.array(([centre, partner] + [i for i in nearest if i != centre])[:size])
    remap = np.full(patches.n_patches, -1)
    remap[chosen] = np.arange(len(chosen))
    faces = np.isin(patches.face_patch, chosen)
    edges = np.isin(patches.boundary_patch, chosen)
    return (patches.oriented_faces[faces], remap[patches.face_patch[faces]], patches.boundary_edges[edges],
            remap[patches.boundary_patch[edges]], len(chosen))


def worst_pair(Q: np.ndarray, reference: np.ndarray):
    """(i, j) of the largest off-diagonal error."""
    error = np.abs(Q - reference)
    np.fill_diagonal(error, -1.0)
    i, j = np.unravel_index(np.argmax(error), error.shape)
    return int(i), int(j)


def compare_methods(name, instance, repeats, max_full_points, degrees=QUADRATURE_DEGREES, timed_degrees=(1, 4)):
    """Boundary vs facet quadrature at matched accuracy on one instance.

    The quadrature's error by degree is measured on a neighbourhood of the patch pair where its
    error is largest at the lowest timed degree; its full-instance time is measured at ``timed_degrees`` and at the
    matched degree when that has at most ``max_full_points`` rule points, else extrapolated with
    the linear model t = a + b·(points) fitted to the timed degrees (never below the slowest).
    """
    patches = extract_patches(instance)
    row = {"instance": name, "faces": instance.n_faces, "patches": patches.n_patches,
           "boundary_segments": len(patches.boundary_edges)}
    reference = boundary(instance, patches, eps=COMPARISON_EPS, order=16).Q
    t_boundary, result = median_time(lambda: boundary(instance, patches, eps=COMPARISON_EPS), repeats)
    t_default_eps, _ = median_time(lambda: boundary(instance, patches), repeats)
    row.update(boundary_time=t_boundary, boundary_time_default_eps=t_default_eps,
               boundary_error=offdiagonal_error(result.Q, reference), segment_pairs=result.info["n_pairs"])

    timed = []
    for degree in timed_degrees:
        seconds, q = median_time(lambda: quadrature(instance, patches, degree), 1)
        timed.append({"degree": degree, "points": len(assembly.triangle_rule(degree)[1]), "seconds": seconds,
                      "error": offdiagonal_error(q.Q, reference)})
        row["quadrature_pairs"] = q.info["n_pairs"]
        if degree == timed_degrees[0]:
            centre, partner = worst_pair(q.Q, reference)
    row["quadrature_timed"] = timed

    # the quadrature's error by degree where it is worst: around the pair worst at the lowest degree
    faces, face_patch, edges, edge_patch, n = neighbourhood(instance, patches, centre, partner)
    row["neighbourhood"] = {"worst_pair": [centre, partner], "faces": int(len(faces))}
    local_reference = assembly.boundary_matrix_3d(instance.vertices, edges, edge_patch, n, eps=COMPARISON_EPS,
                                                  order=16).Q
    local_boundary = assembly.boundary_matrix_3d(instance.vertices, edges, edge_patch, n, eps=COMPARISON_EPS).Q
    row["boundary_error_local"] = offdiagonal_error(local_boundary, local_reference)
    ladder = []
    for degree in degrees:
        Q = quadrature(instance, patches, degree, faces, face_patch, n).Q
        points = len(assembly.triangle_rule(degree)[1])
        ladder.append({"degree": degree, "points": points, "error_local": offdiagonal_error(Q, local_reference)})
    row["quadrature_ladder"] = ladder
    matched = next((step for step in ladder if step["error_local"] <= row["boundary_error_local"]), None)
    slope, intercept = np.polyfit([t["points"] for t in timed], [t["seconds"] for t in timed], 1)
    target = matched if matched is not None else ladder[-1]
    row["matched_degree"] = target["degree"]
    row["matched_points"] = target["points"]
    row["matched_reached"] = matched is not None
    if target["points"] <= max_full_points:
        t_matched, q_matched = median_time(lambda: quadrature(instance, patches, target["degree"]), 1)
        row.update(quadrature_time_matched=t_matched, quadrature_time_matched_measured=True,
                   quadrature_error_matched=offdiagonal_error(q_matched.Q, reference))
    else:
        # time grows with the points; a noisy fit must not extrapolate below the slowest timing
        slowest = max(t["seconds"] for t in timed)
        extrapolated = intercept + slope * target["points"] if slope > 0 else slowest
        row.update(quadrature_time_matched=float(max(extrapolated, slowest)),
                   quadrature_time_matched_measured=False, quadrature_error_matched=target["error_local"])
    row["speedup_matched"] = row["quadrature_time_matched"] / t_boundary
    return row


def throughput(instance, repeats):
    """Boundary-method rate on 1 thread and the 2-thread speed-up (runs interleaved against load drift)."""
    patches = extract_patches(instance)
    times = {1: [], 2: []}
    result = None
    for _ in range(repeats):
        for threads in (1, 2):
            numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
            seconds, result = median_time(lambda: boundary(instance, patches), 1)
            times[threads].append(seconds)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    one, two = statistics.median(times[1]), statistics.median(times[2])
    pairs, evaluations = result.info["n_pairs"], result.info["n_evaluations"]
    return {
        "pairs_per_second_per_core": pairs / one, "evaluations_per_second_per_core": evaluations / one,
        "time_1_thread": one, "time_2_threads": two, "speedup_2_threads": one / two,
        "pairs": pairs, "evaluations": evaluations,
    }


def scaling(levels, repeats):
    rows = []
    for level in levels:
        instance = voronoi_sphere(level)
        patches = extract_patches(instance)
        seconds, result = median_time(lambda: boundary(instance, patches), repeats)
        rows.append({"level": level, "faces": instance.n_faces, "segments": len(patches.boundary_edges), "seconds": seconds,
                     "pairs": result.info["n_pairs"]})
    segments = np.log([r["segments"] for r in rows])
    seconds = np.log([r["seconds"] for r in rows])
    slope = float(np.polyfit(segments, seconds, 1)[0])
    last = float((seconds[-1] - seconds[-2]) / (segments[-1] - segments[-2]))
    return {"rows": rows, "loglog_slope": slope, "loglog_slope_largest_two": last}


def warm_up():
    """Compile every kernel on a tiny input so that no timing includes numba compilation."""
    tiny = voronoi_sphere(1, n_cells=4, gap=0.05)
    patches = extract_patches(tiny)
    boundary(tiny, patches)
    quadrature(tiny, patches, 1)


def one_scale_run(spec: str, repeats: int) -> dict:
    """Assemble one instance ``repeats`` times in this process.

    Specs: ``soup:N`` (soup3d torus of N faces), ``voronoi:LEVEL:CELLS`` (Voronoi sphere with gaps),
    ``bands:N:SEGMENTS[:GAP[:MINOR]]`` (``torus_bands``: N patches of SEGMENTS boundary segments).

    Returns wall times of ``boundary_matrix_3d`` (after a warm-up on a tiny soup), the phases of
    the last run, its far-field counts and this process's peak RSS.
    """
    import resource

    from qubo_bench.generators.registry import generate

    kind, *sizes = spec.split(":")
    if kind == "soup":
        instance = generate("soup3d", seed=0, faces=int(sizes[0]), shape="torus")
    elif kind == "bands":
        instance = torus_bands(int(sizes[0]), int(sizes[1]), gap=float(sizes[2]) if len(sizes) > 2 else 0.0,
                               minor=float(sizes[3]) if len(sizes) > 3 else 0.25)
    else:
        instance = voronoi_sphere(int(sizes[0]), n_cells=int(sizes[1]), gap=0.02)
    patches = extract_patches(instance)
    tiny = extract_patches(generate("soup3d", seed=0, faces=50))
    boundary(generate("soup3d", seed=0, faces=50), tiny)  # warm-up: load the compiled kernels
    times, result = [], None
    for _ in range(repeats):
        result = None  # free the previous Q first: the peak RSS is one assembly's
        start = time.perf_counter()
        result = boundary(instance, patches)
        times.append(time.perf_counter() - start)
    info = result.info
    return {"spec": spec, "patches": patches.n_patches, "segments": info["n_pieces"], "seconds": times,
            "median_seconds": statistics.median(times),
            "phases": {k[:-3]: v * 1e-9 for k, v in info["timing"].items()},
            "pairs": {k: info[k] for k in ("n_multipole_pairs", "n_tensor_pairs", "n_near_pairs", "n_proxy_node_pairs",
                                           "n_proxy_evaluations", "n_block_segment_pairs", "n_direct_segment_pairs",
                                           "n_far_segment_pairs") if k in info},
            "tree": bool(info.get("tree", False)),
            "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "q_bytes": 8 * patches.n_patches**2}


def scale(specs, repeats: int) -> dict:
    """``one_scale_run`` of each spec in its own process (so that peak RSS is per size), with loads."""
    import subprocess
    import sys

    rows = []
    for spec in specs:
        load = os.getloadavg()[0]
        run = subprocess.run([sys.executable, __file__, "--scale-one", spec, "--repeats", str(repeats)],
                             capture_output=True, text=True, check=True)
        row = json.loads(run.stdout.strip().splitlines()[-1])
        row["load_before"], row["load_after"] = load, os.getloadavg()[0]
        rows.append(row)
        print(f"  {spec}: {row['patches']} patches, {row['segments']} segments, median {row['median_seconds']:.2f} s "
              f"of {repeats} ({', '.join(f'{t:.2f}' for t in row['seconds'])}), peak RSS "
              f"{row['peak_rss_bytes'] / 1e9:.2f} GB (Q {row['q_bytes'] / 1e9:.2f} GB), {row['pairs']}, "
              f"phases {', '.join(f'{k} {v:.2f}' for k, v in row['phases'].items())}; load {load:.1f}/"
              f"{row['load_after']:.1f}", flush=True)
    soups = [r for r in rows if r["spec"].startswith("soup")]
    slope = None
    if len(soups) >= 2:
        slope = float(np.polyfit(np.log([r["patches"] for r in soups]), np.log([r["median_seconds"] for r in soups]), 1)[0])
        print(f"  log-log slope of soup time against patches: {slope:.2f}")
    bands = [r for r in rows if r["spec"].startswith("bands")]
    band_slope = None
    if len({r["segments"] for r in bands}) >= 2:
        band_slope = float(np.polyfit(np.log([r["segments"] for r in bands]),
                                      np.log([r["median_seconds"] for r in bands]), 1)[0])
        print(f"  log-log slope of torus-band time against segments: {band_slope:.2f}")
    return {"rows": rows, "soup_loglog_slope": slope, "bands_loglog_slope": band_slope}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", nargs="*", default=None, metavar="SPEC",
                        help="only the scale benchmark (issue 13): soup:N (soup3d torus, N faces), "
                        "voronoi:LEVEL:CELLS and bands:N:SEGMENTS[:GAP[:MINOR]] (torus cut into N bands of SEGMENTS "
                        "boundary segments each) instances, each in its own process (peak RSS); default "
                        "soup:4000 soup:8000 soup:12000 soup:20000 voronoi:6:1000")
    parser.add_argument("--scale-one", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no level-6 scaling point")
    parser.add_argument("--repeats", type=int, default=None, help="runs per timing (median); default 5, quick 3")
    parser.add_argument("--max-full-points", type=int, default=25,
                        help="run the full-instance quadrature at the matched degree only up to this many points per "
                        "facet; beyond, extrapolate from the measured per-point cost (default 25)")
    parser.add_argument("--large", action="store_true",
                        help="also compare on the separated instance at icosphere level 6 (~44 000 faces; quadrature "
                        "timed at degrees 1 and 2 only, its matched time extrapolated)")
    parser.add_argument("--huge", action="store_true",
                        help="also compare on the separated instance at icosphere level 7 (~175 000 faces; quadrature "
                        "timed at degrees 1 and 2 only, its matched time extrapolated; about 30 minutes)")
    parser.add_argument("--json", default=None, help="write the results to this JSON file")
    args = parser.parse_args(argv)
    repeats = args.repeats or (3 if args.quick else 5)
    if args.scale_one:
        print(json.dumps(one_scale_run(args.scale_one, repeats)))
        return
    if args.scale is not None:
        specs = args.scale or ["soup:4000", "soup:8000", "soup:12000", "soup:20000", "voronoi:6:1000"]
        results = {"machine": {"cpus": os.cpu_count(), "numba": numba.__version__}, "scale": scale(specs, repeats)}
        if args.json:
            with open(args.json, "w") as stream:
                json.dump(results, stream, indent=2)
        return

    warm_up()
    load_before = os.getloadavg()
    results = {"machine": {"cpus": os.cpu_count(), "numba_threads": numba.config.NUMBA_NUM_THREADS,
                           "python": platform.python_version(), "numba": numba.__version__,
                           "load_average_before": load_before}}
    results["comparison"] = [
        compare_methods("separated", voronoi_sphere(5, gap=0.12), repeats, args.max_full_points),
        compare_methods("touching", voronoi_sphere(5, gap=0.03), repeats, args.max_full_points),
    ]
    if args.large:
        results["comparison"].append(compare_methods("separated-large", voronoi_sphere(6, gap=0.12), repeats, 0,
                                                     degrees=(1, 2, 4, 6, 8, 10), timed_degrees=(1, 2)))
    if args.huge:
        results["comparison"].append(compare_methods("separated-huge", voronoi_sphere(7, gap=0.12), repeats, 0,
                                                     degrees=(1, 2, 4, 6, 8, 10), timed_degrees=(1, 2)))
    results["throughput"] = throughput(voronoi_sphere(5, gap=0.12), repeats)
    results["scaling"] = scaling((3, 4, 5) if args.quick else (3, 4, 5, 6), repeats)
    results["machine"]["load_average_after"] = os.getloadavg()
    report(results)
    if args.json:
        with open(args.json, "w") as stream:
            json.dump(results, stream, indent=2)


def report(results):
    machine = results["machine"]
    print(f"machine: {machine['cpus']} CPUs, numba {machine['numba']} with {machine['numba_threads']} threads, "
          f"load average {machine['load_average_before'][0]:.1f} before / {machine['load_average_after'][0]:.1f} after")
    for row in results["comparison"]:
        print(f"\n[{row['instance']}] {row['faces']} faces, {row['patches']} patches, {row['boundary_segments']} boundary "
              f"segments ({row['segment_pairs']} segment pairs; {row['quadrature_pairs']} facet pairs)")
        print(f"  boundary (order 8, eps 1e-9): {row['boundary_time']:.3f} s, error {row['boundary_error']:.1e} "
              f"(neighbourhood {row['boundary_error_local']:.1e}); at the default eps: {row['boundary_time_default_eps']:.3f} s")
        pair = row["neighbourhood"]["worst_pair"]
        print(f"  facet quadrature, error by degree around its worst patch pair {pair[0]}-{pair[1]} "
              f"({row['neighbourhood']['faces']} faces):")
        for step in row["quadrature_ladder"]:
            print(f"    degree {step['degree']:2d} ({step['points']:3d} points): {step['error_local']:.1e}")
        timed = ", ".join(f"degree {t['degree']} {t['seconds']:.2f} s (error {t['error']:.1e})" for t in row["quadrature_timed"])
        print(f"  facet quadrature, full instance: {timed}")
        how = "measured" if row["quadrature_time_matched_measured"] else "extrapolated linearly in the rule points"
        reached = "matches the boundary error" if row["matched_reached"] else "still short of the boundary error (lower bound)"
        print(f"  matched accuracy: degree {row['matched_degree']} ({row['matched_points']} points) {reached}: "
              f"{row['quadrature_time_matched']:.1f} s ({how}), "
              f"error {row['quadrature_error_matched']:.1e}")
        print(f"  speed-up of the boundary method at matched accuracy: {row['speedup_matched']:.0f}x")
    t = results["throughput"]
    print(f"\nthroughput (separated, default eps): {t['pairs_per_second_per_core']:.3g} segment pairs/s/core, "
          f"{t['evaluations_per_second_per_core']:.3g} pair quadrature evaluations/s/core; "
          f"1 thread {t['time_1_thread']:.3f} s, 2 threads {t['time_2_threads']:.3f} s: speed-up {t['speedup_2_threads']:.2f}")
    s = results["scaling"]
    print("\nscaling (boundary method, default eps):")
    for r in s["rows"]:
        print(f"  level {r['level']}: {r['faces']:6d} faces, {r['segments']:5d} segments, {r['seconds']:.4f} s")
    print(f"  log-log slope of time against segments: {s['loglog_slope']:.2f} (fit), "
          f"{s['loglog_slope_largest_two']:.2f} (largest two)")


if __name__ == "__main__":
    main()
