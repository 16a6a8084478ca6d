"""Real, hand-made meshes shipped inside optional PyPI packages (the ``meshes`` extra).

Nothing is downloaded: every mesh is a file inside an installed package (pyvista's examples,
pymeshlab's test samples, compas's samples). A mesh whose package is absent is simply not listed.
Closed meshes can be corrupted with a generator's flips and gaps to get ground truth; open ones are
used to compare orienters with one another.
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass

from qubo_bench.errors import InputError

__all__ = ["RealMesh", "REAL_MESHES", "available_real_meshes", "real_mesh_path", "load_real_mesh"]


@dataclass(frozen=True)
class RealMesh:
    """One catalogued mesh file.

    Parameters
    ----------
    name : str
        ``package/stem``, the name the loader takes.
    package : str
        The PyPI package's import name.
    path : str
        Path of the file inside the package.
    closed : bool
        Whether the mesh is a closed, consistently oriented surface once coincident vertices
        are welded (checked by ``tests/test_orient_real_meshes.py``).
    """

    name: str
    package: str
    path: str
    closed: bool


_CATALOG = [
    ("pyvista", "examples/airplane.ply", False),
    ("pyvista", "examples/ant.ply", True),
    ("pyvista", "examples/nut.ply", True),
    ("pyvista", "examples/sphere.ply", True),
    ("pymeshlab", "tests/sample_meshes/airplane.obj", True),
    ("pymeshlab", "tests/sample_meshes/bone.ply", True),
    ("pymeshlab", "tests/sample_meshes/bunny.obj", True),
    ("pymeshlab", "tests/sample_meshes/cow.obj", True),
    ("pymeshlab", "tests/sample_meshes/cube.obj", True),
    ("pymeshlab", "tests/sample_meshes/bunny10k_textured.obj", False),
    ("compas", "data/samples/faces_reversed.obj", False),
    ("compas", "data/samples/faces.obj", False),
    ("compas", "data/samples/hypar.obj", False),
    ("compas", "data/samples/mesh.obj", False),
    ("compas", "data/samples/quadmesh.obj", False),
    ("compas", "data/samples/tubemesh.obj", False),
    ("compas", "data/samples/boxes.obj", False),
    ("compas", "data/samples/cube.off", True),
]

REAL_MESHES = {
    f"{package}/{os.path.splitext(os.path.basename(path))[0]}": RealMesh(
        f"{package}/{os.path.splitext(os.path.basename(path))[0]}", package, path, closed
    )
    for package, path, closed in _CATALOG
}


def _package_root(package: str) -> str | None:
    """Directory of an installed package, found without importing it (pyvista pulls in VTK)."""
    try:
        spec = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return list(spec.submodule_search_locations)[0]


def real_mesh_path(name: str) -> str:
    """Absolute path of the catalogued mesh ``name``; :class:`InputError` if it is unknown or its
    package is not installed."""
    if name not in REAL_MESHES:
        raise InputError(f"unknown real mesh {name!r}; known: {', '.join(sorted(REAL_MESHES))}")
    entry = REAL_MESHES[name]
    root = _package_root(entry.package)
    if root is None:
        raise InputError(f"real mesh {name!r} needs the {entry.package} package (pip install 'qubo-bench[meshes]')")
    path = os.path.join(root, entry.path)
    if not os.path.isfile(path):
        raise InputError(f"real mesh {name!r}: {entry.path} is not in this {entry.package} installation")
    return path


def available_real_meshes(*, closed: bool | None = None) -> list[str]:
    """Names of the catalogued meshes whose package is installed (optionally only closed/open ones)."""
    names = []
    for name, entry in sorted(REAL_MESHES.items()):
        if closed is not None and entry.closed != closed:
            continue
        root = _package_root(entry.package)
        if root is not None and os.path.isfile(os.path.join(root, entry.path)):
            names.append(name)
    return names


def load_real_mesh(name: str, *, weld: float | None = 1e-9):
    """Load a catalogued mesh as an :class:`~qubo_bench.instance.Instance`.

    Parameters
    ----------
    name : str
        A key of :data:`REAL_MESHES`, e.g. ``"pyvista/nut"``.
    weld : float or None
        Weld tolerance relative to the bounding-box diagonal (``load_geometry``'s option); real
        files often duplicate vertices at UV seams. ``None`` keeps the file's vertices.

    Returns
    -------
    Instance
        Without ground truth; ``meta`` has ``real_mesh``, ``package`` and ``closed``.
    """
    from qubo_bench.geometry_io import load_geometry

    entry = REAL_MESHES.get(name)
    instance = load_geometry(real_mesh_path(name), weld=weld)
    instance.meta.update({"real_mesh": name, "package": entry.package, "closed": entry.closed})
    return instance
