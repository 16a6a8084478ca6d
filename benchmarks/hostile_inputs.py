"""Try a few hundred hostile or careless inputs across every command and count how each ends (issue 23).

Each try runs one command line on a folder of bad files (made here) and is classified:

- **clean**: exit status 2, exactly one stderr line ``qubo-bench: error: ...``, and the folder byte for
  byte as it was (every file hashed before and after; no file added: no output, store, -wal or -shm);
- **damaged**: a file of the folder changed or disappeared;
- **left files**: the command failed but left a new file behind;
- **exit 1**: an internal error;
- **several lines**: exit 2 with more than one stderr line (a warning or a progress line first);
- **silent**: exit 0: the bad input was accepted;
- **traceback**: a traceback on stderr (counted besides the above).

By default every try runs in this process through ``qubo_bench.cli.main`` (fast; a try that runs
past 120 s is stopped and counted as hung); ``--subprocess`` runs each as ``python -m qubo_bench``
instead (slower, and also sees a crash of the interpreter). ``--list`` prints every try that is not
clean, with its stderr.

    python benchmarks/hostile_inputs.py [--subprocess] [--list]
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

OBJ = "mtllib tet.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def make_files(d: str) -> dict:
    """The bad (and a few good) input files; returns the names of each kind."""
    import dimod
    import scipy.sparse

    def write(name, data):
        with open(os.path.join(d, name), "wb" if isinstance(data, bytes) else "w") as handle:
            handle.write(data)

    write("tet.obj", OBJ)
    write("tet.mtl", "newmtl red\n")
    os.symlink("tet.obj", os.path.join(d, "link.obj"))
    os.link(os.path.join(d, "tet.obj"), os.path.join(d, "hard.ply"))
    os.mkdir(os.path.join(d, "sub"))
    geometry = {
        "empty.obj": "",
        "garbage.obj": "this is not an obj\x00\x01\n",
        "nan.obj": "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "inf.obj": "v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "out_of_range.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
        "zero_index.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
        "degenerate.obj": "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n",
        "no_faces.obj": "v 0 0 0\nv 1 0 0\n",
        "huge_index.obj": "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
        "bad.off": "OFF\n3 1 0\n0 0 0\n1 0 0\n",
        "bad.ply": "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n",
        "bad.stl": b"\x00" * 50,
        "bad.svg": "<svg><path d='M 0 0 L nan 1'/></svg>",
        "unclosed.svg": "<svg><path d=",
        "unknown.xyz": "1 2 3\n",
        "text.npz": "not a zip",
        "noext": OBJ,
    }
    for name, data in geometry.items():
        write(name, data)
    rng = np.random.default_rng(0)
    np.savez(os.path.join(d, "inst_nan.npz"), vertices=np.array([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]]),
             faces=np.array([[0, 1, 2]]), truth_flipped=np.zeros(1, bool))
    np.savez(os.path.join(d, "inst_range.npz"), vertices=rng.random((3, 3)), faces=np.array([[0, 1, 5]]),
             truth_flipped=np.zeros(1, bool))
    np.savez(os.path.join(d, "inst_float_faces.npz"), vertices=rng.random((3, 3)), faces=np.array([[0.0, 1.5, 2.0]]))
    np.savez(os.path.join(d, "inst_2col.npz"), vertices=rng.random((3, 4)), faces=np.array([[0, 1, 2]]))
    np.savez(os.path.join(d, "inst_empty.npz"), vertices=np.zeros((0, 3)), faces=np.zeros((0, 3), int))
    np.savez(os.path.join(d, "inst_truth.npz"), vertices=rng.random((3, 3)), faces=np.array([[0, 1, 2]]),
             truth_flipped=np.zeros(5, bool))
    geometry_npz = ["inst_nan.npz", "inst_range.npz", "inst_float_faces.npz", "inst_2col.npz", "inst_empty.npz",
                    "inst_truth.npz"]
    Q = np.array([[0.0, 1.0], [1.0, 0.0]])
    np.savez(os.path.join(d, "e.npz"), Q=Q, h=np.zeros(2), offset=0.0)
    with open(os.path.join(d, "e.npz"), "rb") as handle:
        good = handle.read()
    problems = {
        "truncated.npz": good[: len(good) // 2],
        "truncated_more.npz": good[: len(good) - 30],
        "no_q.npz": dict(h=np.zeros(2)),
        "nonsquare.npz": dict(Q=np.zeros((2, 3))),
        "q3d.npz": dict(Q=np.zeros((2, 2, 2))),
        "asymmetric.npz": dict(Q=np.array([[0.0, 1.0], [2.0, 0.0]])),
        "q_nan.npz": dict(Q=np.array([[0.0, np.nan], [np.nan, 0.0]])),
        "q_inf.npz": dict(Q=np.array([[0.0, np.inf], [np.inf, 0.0]])),
        "q_huge.npz": dict(Q=Q * 1e308),
        "q_big.npz": dict(Q=Q * 1e200),
        "q_bool.npz": dict(Q=Q.astype(bool)),
        "q_complex.npz": dict(Q=Q.astype(complex)),
        "q_string.npz": dict(Q=np.array([["0", "1"], ["1", "0"]])),
        "h_column.npz": dict(Q=Q, h=np.zeros((2, 1))),
        "h_short.npz": dict(Q=Q, h=np.zeros(1)),
        "h_nan.npz": dict(Q=Q, h=np.array([np.nan, 0.0])),
        "h_bool.npz": dict(Q=Q, h=np.array([True, False])),
        "offset_array.npz": dict(Q=Q, offset=np.zeros(2)),
        "offset_nan.npz": dict(Q=Q, offset=np.float64("nan")),
    }
    csr = scipy.sparse.csr_matrix(Q)
    sparse = dict(Q_data=csr.data, Q_indices=csr.indices, Q_indptr=csr.indptr)
    problems.update({
        "sp_shape_0d.npz": dict(Q_shape=np.array(2), **sparse),
        "sp_shape_3.npz": dict(Q_shape=np.array([2, 2, 2]), **sparse),
        "sp_shape_float.npz": dict(Q_shape=np.array([2.0, 2.0]), **sparse),
        "sp_mass_array.npz": dict(Q_shape=np.array([2, 2]), dropped_mass=np.array([1.0, 2.0]), **sparse),
        "sp_mass_negative.npz": dict(Q_shape=np.array([2, 2]), dropped_mass=np.float64(-1.0), **sparse),
        "sp_bad_indices.npz": dict(Q_shape=np.array([2, 2]), Q_data=csr.data, Q_indices=np.array([5, 7]),
                                   Q_indptr=csr.indptr),
        "sp_missing.npz": dict(Q_shape=np.array([2, 2]), Q_data=csr.data),
    })
    for name, content in problems.items():
        if isinstance(content, bytes):
            write(name, content)
        else:
            np.savez(os.path.join(d, name), **content)
    text_problems = {
        "neg_count.bqp": "1\n-3 2\n1 2 5\n",
        "neg_nnz.bqp": "1\n3 -2\n1 2 5\n",
        "neg_problems.bqp": "-1\n3 1\n1 2 5\n",
        "short.bqp": "1\n3 5\n1 2 5\n",
        "index_range.bqp": "1\n3 1\n1 9 5\n",
        "index_zero.bqp": "1\n3 1\n0 1 5\n",
        "nan_weight.bqp": "1\n3 1\n1 2 nan\n",
        "words.bqp": "one\n",
        "extra.bqp": "1\n2 1\n1 2 5\n7 7 7\n",
        "two.bqp": "2\n2 1\n1 2 5\n2 1\n1 2 -3\n",
        "bad.mqlib": "3 1\n1 2\n",
        "neg.mqlib": "-3 1\n1 2 5\n",
        "mq_range.mqlib": "3 1\n1 7 5\n",
        "table.csv": "a,b\n1,2\n",
        "empty.txt": "",
        "corrupt.bqm": b"DIMODBQM" + b"\x00" * 40,
    }
    for name, data in text_problems.items():
        write(name, data)
    bqm = dimod.BinaryQuadraticModel({0: float("nan"), 1: 1.0}, {(0, 1): 1.0}, 0.0, "SPIN")
    write("nan.bqm", bqm.to_file().read())
    bqm = dimod.BinaryQuadraticModel({0: 0.0, 1: 1.0}, {(0, 1): float("inf")}, 0.0, "SPIN")
    write("inf.bqm", bqm.to_file().read())
    import sqlite3

    from qubo_bench.results.store import ResultStore

    with ResultStore(os.path.join(d, "S.sqlite")) as store:
        store.record_instance({"instance_key": "k", "label": "x", "family": "random_ising", "dim": 0, "n": 2})
        store.record_run({"run_key": "r", "campaign": "c", "instance_key": "k", "instance": "x", "family": "random_ising",
                          "dim": 0, "n": 2, "kind": "solver", "solver": "exhaustive", "solver_name": "exhaustive",
                          "params": "{}", "seed": 0, "time_limit": 1.0, "status": "ok", "energy": -1.0,
                          "spins": [1, -1], "wall_time": 0.01})
    conn = sqlite3.connect(os.path.join(d, "other.sqlite"))
    conn.execute("CREATE TABLE t (x)")
    conn.commit()
    conn.close()
    write("empty.sqlite", "")
    write("garbage.sqlite", "garbage" * 20)
    return {"geometry": list(geometry) + geometry_npz, "problems": list(problems) + list(text_problems) +
            ["nan.bqm", "inf.bqm"], "stores": ["other.sqlite", "garbage.sqlite", "empty.sqlite", "missing.sqlite",
                                               "sub", "tet.obj"]}


HEAD = '[campaign]\nname = "h"\ntime_limit = 2\nwarmup = false\n'
RANDOM = '[[instances]]\nfamily = "random_ising"\nparams = { n = 4 }\n'
SOLVER = '[[solvers]]\nname = "exhaustive"\n'
CAMPAIGNS = {
    "c_min_max": HEAD + RANDOM + SOLVER + "min_n = 50\nmax_n = 10\n",
    "c_seeds": HEAD + RANDOM + SOLVER + "seeds = [3, 3]\n",
    "c_inst_seeds": HEAD + RANDOM + "seeds = [2, 2]\n" + SOLVER,
    "c_grid_repeat": HEAD + '[[instances]]\nfamily = "random_ising"\ngrid = { n = [4, 4] }\n' + SOLVER,
    "c_label_grid": HEAD + RANDOM + SOLVER + 'label = "x"\ngrid = { num_threads = [1, 2] }\n',
    "c_faces": HEAD + '[[instances]]\nfamily = "gaps3d"\nparams = { faces = -5 }\n' + SOLVER,
    "c_n_negative": HEAD + '[[instances]]\nfamily = "random_ising"\nparams = { n = -3 }\n' + SOLVER,
    "c_csv": HEAD + '[[instances]]\nproblems = ["table.csv"]\n' + SOLVER,
    "c_nan_bqm": HEAD + '[[instances]]\nproblems = ["nan.bqm"]\n' + SOLVER,
    "c_index_0": HEAD + '[[instances]]\nproblems = ["two.bqp"]\nindex = [0]\n' + SOLVER,
    "c_index_99": HEAD + '[[instances]]\nproblems = ["two.bqp"]\nindex = [99]\n' + SOLVER,
    "c_no_index": HEAD + '[[instances]]\nproblems = ["two.bqp"]\n' + SOLVER,
    "c_no_instances": HEAD + SOLVER,
    "c_no_solvers": HEAD + RANDOM,
    "c_unknown_key": HEAD + RANDOM + SOLVER + "colour = 3\n",
    "c_unknown_top": HEAD + RANDOM + SOLVER + "[extra]\nx = 1\n",
    "c_unknown_family": HEAD + '[[instances]]\nfamily = "nope"\n' + SOLVER,
    "c_unknown_solver": HEAD + RANDOM + '[[solvers]]\nname = "nope"\n',
    "c_bad_param": HEAD + RANDOM + '[[solvers]]\nname = "neal"\nparams = { num_reads = -1 }\n',
    "c_unknown_param": HEAD + RANDOM + '[[solvers]]\nname = "neal"\nparams = { colour = 1 }\n',
    "c_time_negative": HEAD.replace("time_limit = 2", "time_limit = -2") + RANDOM + SOLVER,
    "c_time_inf": HEAD.replace("time_limit = 2", "time_limit = inf") + RANDOM + SOLVER,
    "c_hard_below": HEAD + RANDOM + SOLVER + "time_limit = 10\nhard_limit = 1\n",
    "c_seed_negative": HEAD + RANDOM + SOLVER + "seeds = [-1]\n",
    "c_seed_huge": HEAD + RANDOM + SOLVER + "seeds = [4294967296]\n",
    "c_seeds_empty": HEAD + RANDOM + SOLVER + "seeds = []\n",
    "c_seeds_and_reps": HEAD + RANDOM + SOLVER + "seeds = [1]\nrepetitions = 2\n",
    "c_reps_zero": HEAD + RANDOM + SOLVER + "repetitions = 0\n",
    "c_grid_empty": HEAD + '[[instances]]\nfamily = "random_ising"\ngrid = { n = [] }\n' + SOLVER,
    "c_grid_clash": HEAD + '[[instances]]\nfamily = "random_ising"\nparams = { n = 3 }\ngrid = { n = [4] }\n' + SOLVER,
    "c_missing_mesh": HEAD + '[[instances]]\nmeshes = ["nothing*.obj"]\n' + SOLVER,
    "c_families_filter": HEAD + RANDOM + SOLVER + 'families = ["gaps3d"]\n',
    "c_dims": HEAD + RANDOM + SOLVER + "dims = [4]\n",
    "c_labels_twice": HEAD + RANDOM + SOLVER + SOLVER,
    "c_reference": HEAD.replace('warmup = false', 'warmup = false\nreferences = ["nope"]') + RANDOM + SOLVER,
    "c_bad_toml": HEAD + "[[instances\n",
    "c_types": HEAD + '[[instances]]\nfamily = 3\n' + SOLVER,
    "c_max_n_negative": HEAD + RANDOM + SOLVER + "max_n = -1\n",
    "c_two_sources": HEAD + '[[instances]]\nfamily = "random_ising"\nproblems = ["two.bqp"]\n' + SOLVER,
    "c_eps": HEAD + '[assembly]\neps = -1\n' + RANDOM + SOLVER,
    "c_method": HEAD + '[assembly]\nmethod = "magic"\n' + RANDOM + SOLVER,
    "c_orienter_unknown": HEAD + RANDOM + '[[orienters]]\nname = "nope"\n',
}


def make_folder(folder: str) -> dict:
    """The folder of every try: the bad files, the campaign files (``c_*.toml``); returns the kinds."""
    os.mkdir(folder)
    kinds = make_files(folder)
    for name, text in {"c_good": HEAD + RANDOM + SOLVER, **CAMPAIGNS}.items():
        with open(os.path.join(folder, name + ".toml"), "w") as handle:
            handle.write(text)
    return kinds


def tries(d: str, kinds: dict) -> list:
    """Every command line to try, as ``(kind, argv)``."""
    out = []
    for name in kinds["geometry"]:
        path = os.path.join(d, name)
        out += [("geometry", ["info", path]),
                ("geometry", ["assemble", path, "-o", os.path.join(d, "out.npz")]),
                ("geometry", ["export", path, "-o", os.path.join(d, "out.obj")]),
                ("geometry", ["orient", path, "-o", os.path.join(d, "out.obj"), "--baseline", "trimesh"]),
                ("geometry", ["orient", path, "--in-place", "--baseline", "trimesh"])]
    for name in kinds["problems"]:
        path = os.path.join(d, name)
        out += [("problem", ["solve", path, "--solver", "exhaustive"]), ("problem", ["bound", path]),
                ("problem", ["info", path])]
    for name in kinds["stores"]:
        path = os.path.join(d, name)
        out += [("store", ["export", "--db", path]), ("store", ["report", "--db", path, "-o", os.path.join(d, "rep")])]
        if name not in ("missing.sqlite", "empty.sqlite"):  # run creates a missing store, initialises an empty one
            out.append(("store", ["run", os.path.join(d, "c_good.toml"), "--db", path]))
    store, tet = os.path.join(d, "S.sqlite"), os.path.join(d, "tet.obj")
    sameish = [tet, f"{d}/./tet.obj", f"{d}/sub/../tet.obj", os.path.join(d, "link.obj"), os.path.join(d, "hard.ply"),
               os.path.join(d, "tet.mtl")]
    for target in sameish:
        out += [("output", ["orient", tet, "-o", target]), ("output", ["export", tet, "-o", target]),
                ("output", ["assemble", tet, "-o", target]), ("output", ["orient", os.path.join(d, "link.obj"), "-o", target])]
    for target in [store, store + "-wal", store + "-shm", store + "-journal", f"{d}/./S.sqlite-wal"]:
        out += [("output", ["export", "--db", store, "-o", target]), ("output", ["export", "--db", store, "-o", target,
                                                                               "--format", "json"])]
    out += [("output", ["report", "--db", store, "-o", store]), ("output", ["report", "--db", store, "-o", "/proc/rep"]),
            ("output", ["report", "--db", store, "-o", tet]),
            ("output", ["generate", "gaps3d", "--mesh", tet, "-o", tet]),
            ("output", ["assemble", tet, "-o", os.path.join(d, "missing", "e.npz")]),
            ("output", ["export", tet, "-o", os.path.join(d, "sub")])]
    for target, extra in [("e1.obj", []), ("e1.csv", []), ("e1.txt", []), ("e1.npz", ["--format", "bqm"]),
                          ("e1.bqm", ["--format", "npz"]), ("e1.ply", ["--format", "orlib"])]:
        out.append(("suffix", ["assemble", tet, "-o", os.path.join(d, target), *extra]))
    for target, extra in [("x.csv", ["--format", "json"]), ("x.json", ["--format", "csv"]), ("x.txt", []),
                          ("x.obj", []), ("x.npz", ["--format", "csv"]), ("x.csv", ["--format", "xml"])]:
        out.append(("suffix", ["export", "--db", store, "-o", os.path.join(d, target), *extra]))
    e = os.path.join(d, "e.npz")
    for value in ["-1", str(2**32), str(2**70), "x", "1.5", ""]:
        out += [("option", ["solve", e, "--solver", "exhaustive", "--seed", value]), ("option", ["bound", e, "--seed", value]),
                ("option", ["orient", tet, "-o", os.path.join(d, "o.obj"), "--seed", value])]
        if value != str(2**32):  # instance seeds go up to 2**63
            out.append(("option", ["generate", "gaps3d", "-o", os.path.join(d, "g.npz"), "--seed", value]))
    for value in ["0", "-1", "inf", "nan", "x", "-inf"]:
        out += [("option", ["solve", e, "--solver", "exhaustive", "--time-limit", value]),
                ("option", ["bound", e, "--time-limit", value]),
                ("option", ["orient", tet, "-o", os.path.join(d, "o.obj"), "--time-limit", value]),
                ("option", ["run", os.path.join(d, "c_good.toml"), "--db", os.path.join(d, "n.sqlite"), "--setup-limit", value])]
    o = os.path.join(d, "o.obj")
    out += [("option", ["orient", tet, "-o", o, "--baseline", "rays", "--solver", "neal"]),
            ("option", ["orient", tet, "-o", o, "--baseline", "rays", "--param", "a=1"]),
            ("option", ["orient", tet, "-o", o, "--baseline", "igl", "--max-rays", "5"]),
            ("option", ["orient", tet, "-o", o, "--baseline", "trimesh", "--energy", "dirichlet"]),
            ("option", ["orient", tet, "-o", o, "--lam", "2", "--energy", "dirichlet"]),
            ("option", ["orient", tet, "-o", o, "--max-rays", "0"]),
            ("option", ["orient", tet]),
            ("option", ["orient", tet, "-o", o, "--in-place"]),
            ("option", ["solve", e, "--solver", "nope"]),
            ("option", ["solve", e, "--solver", "neal", "--param", "num_reads=-1"]),
            ("option", ["solve", e, "--solver", "neal", "--param", "bad"]),
            ("option", ["solve", e, "--solver", "neal", "--param", "colour=1"]),
            ("option", ["solve", e, "--solver", "exhaustive", "--hard-limit", "1", "--time-limit", "5"]),
            ("option", ["bound", e, "--max-sweeps", "-1"]),
            ("option", ["bound", e, "--max-sweeps", "0"]),
            ("option", ["bound", e, "--param", "a=1"]),
            ("option", ["bound", e, "--rank", "0"]),
            ("option", ["bound", e, "--dense-limit", "0"]),
            ("option", ["solve", os.path.join(d, "two.bqp"), "--solver", "exhaustive"]),
            ("option", ["solve", os.path.join(d, "two.bqp"), "--solver", "exhaustive", "--index", "0"]),
            ("option", ["solve", os.path.join(d, "two.bqp"), "--solver", "exhaustive", "--index", "3"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--eps", "-1"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--eps", "nan"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--method", "magic"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--order", "0"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--format", "xml"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.npz"), "--sparse-threshold", "-1"]),
            ("option", ["assemble", tet, "-o", os.path.join(d, "a.bqp"), "--sparse-threshold", "1"]),
            ("option", ["generate", "nope", "-o", os.path.join(d, "g.npz")]),
            ("option", ["generate", "gaps3d", "-o", os.path.join(d, "g.obj")]),
            ("option", ["generate", "gaps3d", "-o", os.path.join(d, "g.npz"), "--faces", "-5"]),
            ("option", ["generate", "gaps3d", "-o", os.path.join(d, "g.npz"), "--patches", "0"]),
            ("option", ["generate", "gaps3d", "-o", os.path.join(d, "g.npz"), "--flip-prob", "2"]),
            ("option", ["generate", "gaps2d", "-o", os.path.join(d, "g.npz"), "--faces", "10"]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", ""]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", "  "]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", os.path.join(d, "n.sqlite"), "--workers", "0"]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", os.path.join(d, "n.sqlite"), "--bounds", "0"]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", os.path.join(d, "n.sqlite"), "--scheduler", "x"]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--campaign", "default", "--db", os.path.join(d, "n.sqlite")]),
            ("option", ["run", "--campaign", "nope", "--db", os.path.join(d, "n.sqlite")]),
            ("option", ["run", os.path.join(d, "missing.toml"), "--db", os.path.join(d, "n.sqlite")]),
            ("option", ["run", os.path.join(d, "c_good.toml"), "--db", os.path.join(d, "n.sqlite"), "--executor", "dask",
                        "--scheduler", "tcp://127.0.0.1:1"]),
            ("option", ["report", "--db", store, "-o", os.path.join(d, "rep"), "--bootstrap", "0"]),
            ("option", ["report", "--db", store, "-o", os.path.join(d, "rep"), "--reference", "nope"]),
            ("option", ["export", tet, "--db", store]),
            ("option", ["export"]),
            ("option", ["export", tet]),
            ("option", ["export", "--db", store, "--weld", "1"]),
            ("option", ["reproduce", "-o", os.path.join(d, "rp"), "--seeds", "0"]),
            ("option", ["nope"]),
            ("option", ["solve"])]
    for name in CAMPAIGNS:
        out.append(("campaign", ["run", os.path.join(d, name + ".toml"), "--db", os.path.join(d, "n.sqlite")]))
        out.append(("campaign", ["run", os.path.join(d, name + ".toml"), "--db", os.path.join(d, "n.sqlite"), "--dry-run"]))
    return out


def snapshot(folder: str) -> dict:
    state = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            path = os.path.join(root, name)
            if os.path.islink(path):
                state[path] = "-> " + os.readlink(path)
            elif os.path.isfile(path):
                with open(path, "rb") as handle:
                    state[path] = hashlib.sha256(handle.read()).hexdigest()
            else:
                state[path] = "dir"
    return state


class _Hung(Exception):
    pass


def _in_process(argv) -> tuple:
    from qubo_bench.cli import main

    def alarm(*_):
        raise _Hung()

    err, out = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(120)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse's --help and --version
                code = exc.code if isinstance(exc.code, int) else 2
    except _Hung:
        code = "hung"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, err.getvalue()


def _subprocess(argv, env) -> tuple:
    try:
        done = subprocess.run([sys.executable, "-m", "qubo_bench", *argv], capture_output=True, text=True, env=env,
                              timeout=300)
    except subprocess.TimeoutExpired:
        return "hung", ""
    return done.returncode, done.stderr


def classify(code, err: str, before: dict, after: dict) -> str:
    changed = [p for p in before if after.get(p) != before[p]]
    added = [p for p in after if p not in before]
    if changed:
        return "damaged"
    if code == 0:
        return "silent"
    if code == "hung":
        return "hung"
    if code == 1:
        return "exit 1"
    lines = err.strip().splitlines()
    if code == 2 and len(lines) == 1 and lines[0].startswith("qubo-bench: error: "):
        return "left files" if added else "clean"
    if code == 2:
        return "several lines" if len(lines) > 1 else "other"
    return "other"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--subprocess", action="store_true", help="run each try as python -m qubo_bench")
    parser.add_argument("--list", action="store_true", help="print every try that is not clean")
    parser.add_argument("--json", action="store_true", help="print the counts as one JSON object")
    args = parser.parse_args(argv)
    root = tempfile.mkdtemp(prefix="qubo-bench-hostile-")
    folder = os.path.join(root, "files")
    kinds = make_folder(folder)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (os.path.dirname(os.path.dirname(os.path.abspath(__file__))), os.environ.get("PYTHONPATH")) if p))
    counts, by_kind, bad = {}, {}, []
    tracebacks = 0
    began = time.monotonic()
    for kind, command in tries(folder, kinds):
        before = snapshot(root)
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            code, err = _subprocess(command, env) if args.subprocess else _in_process(command)
        finally:
            os.chdir(cwd)
        after = snapshot(root)
        verdict = classify(code, err, before, after)
        tracebacks += "Traceback" in err
        counts[verdict] = counts.get(verdict, 0) + 1
        by_kind.setdefault(kind, {}).setdefault(verdict, 0)
        by_kind[kind][verdict] += 1
        if verdict != "clean":
            bad.append((verdict, command, code, err.strip()))
        # Put the folder back as it was for the next try (a damaged or added file must not leak).
        for path in sorted(set(after) - set(before), key=len, reverse=True):
            if os.path.isdir(path) and not os.path.islink(path):
                shutil.rmtree(path, ignore_errors=True)
            elif os.path.lexists(path):
                os.remove(path)
        if any(after.get(p) != v for p, v in before.items()):
            shutil.rmtree(folder)
            kinds = make_folder(folder)
    total = sum(counts.values())
    summary = {"tries": total, **{k: counts.get(k, 0) for k in ("clean", "damaged", "left files", "exit 1",
                                                               "several lines", "silent", "hung", "other")},
               "tracebacks": tracebacks, "by_kind": by_kind, "seconds": round(time.monotonic() - began, 1),
               "mode": "subprocess" if args.subprocess else "in-process"}
    if args.list:
        for verdict, command, code, err in bad:
            shown = " ".join(a.replace(folder + "/", "").replace(folder, ".") for a in command)
            print(f"[{verdict}] exit {code}: qubo-bench {shown}\n    " + err.replace(folder + "/", "").replace("\n", "\n    "))
    print(json.dumps(summary, indent=None if args.json else 1))
    shutil.rmtree(root, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
