"""The one loader of plugin classes named by the user: ``module:Class`` or ``path/to/file.py:Class``.

Every place that takes a solver or an orienter by name (``solve``, ``orient`` and ``bound
--solver``, a campaign's ``[[solvers]]`` and ``[[orienters]]``) resolves a name with a colon here:

- ``module:Class`` is imported as Python would from the current directory (``python -m`` puts it
  first on ``sys.path``; the ``qubo-bench`` console script does not, so the current directory is
  added when the module is not found otherwise);
- ``path/to/file.py:Class`` loads that file (relative to the current directory), with its own
  directory on ``sys.path`` so that it can import its neighbours.

Whatever goes wrong (no such module or file, an exception while importing it, no such attribute,
an attribute that is not a subclass of the expected base) is one :class:`PluginError` line naming
the plugin.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys

__all__ = ["PluginError", "is_plugin_name", "load_plugin_class", "build_plugin"]


class PluginError(ValueError):
    """A plugin that cannot be loaded or built (a ``ValueError``: the CLI prints one line)."""


def is_plugin_name(name: str) -> bool:
    """Whether ``name`` names a plugin (``module:Class`` or ``file.py:Class``), not a registry entry."""
    return ":" in str(name)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def _import_module(target: str, module_name: str):
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name.split(".")[0] or os.getcwd() in sys.path:
            raise PluginError(f"plugin {target!r}: cannot import {module_name} ({exc})") from None
    except Exception as exc:
        raise PluginError(f"plugin {target!r}: importing {module_name} failed: {_one_line(exc)}") from None
    sys.path.insert(0, os.getcwd())  # where the user is, as `python -m` would have it
    return _import_module(target, module_name)


def _load_file(target: str, path: str):
    if not os.path.isfile(path):
        raise PluginError(f"plugin {target!r}: no such file {path}")
    path = os.path.realpath(path)
    # One module name per file, the same in every process: a worker loading it again finds it.
    module_name = "qubo_bench_plugin_" + hashlib.sha1(path.encode()).hexdigest()[:12]
    if module_name in sys.modules:
        return sys.modules[module_name]
    directory = os.path.dirname(path)
    if directory not in sys.path:
        sys.path.insert(0, directory)
    spec = importlib.util.spec_from_file_location(module_name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[module_name]
        raise PluginError(f"plugin {target!r}: importing {path} failed: {_one_line(exc)}") from None
    return module


def load_plugin_class(target: str, base: type, what: str = "solver") -> type:
    """The class named by ``target`` (``module:Class`` or ``file.py:Class``), a subclass of ``base``.

    Parameters
    ----------
    target : str
    base : type
        :class:`solvers.Solver` or :class:`qubo_bench.orienters.Orienter`.
    what : str
        ``"solver"`` or ``"orienter"``, for messages.

    Raises
    ------
    PluginError
    """
    location, _, attribute = str(target).rpartition(":")
    if not location or not attribute:
        raise PluginError(f"plugin {target!r} must be written module:Class or path/to/file.py:Class")
    if location.endswith(".py"):
        module = _load_file(target, location)
    else:
        module = _import_module(target, location)
    obj = module
    for part in attribute.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise PluginError(f"plugin {target!r}: {location} has no attribute {attribute}") from None
    if not (isinstance(obj, type) and issubclass(obj, base)):
        kind = type(obj).__name__ if not isinstance(obj, type) else "class"
        article = "an" if what[0] in "aeiou" else "a"
        raise PluginError(f"plugin {target!r} is a {kind}, not {article} {what}: {article} {what} plugin is a "
                          f"subclass of {base.__module__}.{base.__qualname__}")
    return obj


def build_plugin(target: str, base: type, params: dict, what: str = "solver"):
    """An instance of the plugin class ``target`` with keyword ``params``.

    Raises
    ------
    ParameterError
        A parameter the class refuses (its message names it).
    PluginError
        The class cannot be loaded, or its ``__init__`` raised something else.
    """
    from solvers.params import ParameterError

    cls = load_plugin_class(target, base, what)
    try:
        return cls(**params)
    except ParameterError:
        raise
    except Exception as exc:
        raise PluginError(f"plugin {target!r}: building it failed: {_one_line(exc)}") from None
