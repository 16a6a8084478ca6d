"""The parameterised-component base shared by solvers and orienters.

A component has a registry ``name``, takes **every parameter as an explicit keyword-only
argument** of ``__init__`` stored under the same attribute name (scikit-learn's rule, so
:meth:`Component.get_params` and :meth:`Component.with_params` work), refuses unknown parameters
with one clear message (dimod's rule), checks each given value against its type hint and
``Range`` before ``__init__`` runs (:mod:`solvers.params`), is labelled BenchOpt style (``neal[num_reads=200]``, the
parameters that differ from their defaults) and declares the modules it ``requires``, so a
registry can list it as "unavailable: reason" instead of failing. ``solvers`` imports nothing from
``qubo_bench``, so the base lives here; ``qubo_bench.orienters.base.Orienter`` subclasses it.
"""

from __future__ import annotations

import functools
import importlib
import inspect
from typing import ClassVar

import numpy as np

from solvers.params import ParameterError, check_hinted, parameter_hints

__all__ = ["Component", "component_label", "display_label"]


def _keyword_parameters(init) -> list[inspect.Parameter]:
    return list(inspect.signature(init).parameters.values())[1:]


def _same(value, default) -> bool:
    if value is default:
        return True
    try:
        return bool(np.all(value == default)) and np.shape(value) == np.shape(default)
    except Exception:
        return False


def component_label(name: str, params: dict, defaults: dict) -> str:
    """``name[k=v,...]`` listing the parameters (in ``params`` order) that differ from ``defaults``;
    strings are quoted (``method='boundary'``); ``name`` alone when none differs."""
    changed = []
    for key, value in params.items():
        if not _same(value, defaults.get(key, inspect.Parameter.empty)):
            changed.append(f"{key}={value!r}" if isinstance(value, str) else f"{key}={value}")
    return f"{name}[{','.join(changed)}]" if changed else name


def display_label(obj) -> str:
    """How messages and results name any solver-like object: its ``label``, else ``name``, else its class."""
    return str(getattr(obj, "label", None) or getattr(obj, "name", None) or type(obj).__name__)


class Component:
    """Base class of solvers and orienters (see the module docstring).

    Class attributes
    ----------------
    name : str
        Registry name.
    kind : str
        What it is, for messages (``"solver"``, ``"orienter"``).
    requires : tuple of str
        Modules that must import for it to work (checked by :meth:`check_available`).
    """

    name: ClassVar[str] = ""
    kind: ClassVar[str] = "component"
    requires: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if init is None or getattr(init, "_checks_parameters", False):
            return
        for param in _keyword_parameters(init):
            if param.kind is not inspect.Parameter.KEYWORD_ONLY:
                raise TypeError(
                    f"{cls.__name__}.__init__ must declare every parameter as an explicit keyword-only "
                    f"argument (after '*'); {param.name!r} is not"
                )
        allowed = tuple(p.name for p in _keyword_parameters(init))
        hints = {}  # resolved at the first construction: the hints may name things defined later

        @functools.wraps(init)
        def checked_init(self, *args, **params):
            if args:
                raise ParameterError(f"{type(self).__name__} takes keyword parameters only, got {len(args)} positional")
            unknown = [k for k in params if k not in allowed]
            if unknown:
                label = type(self).name or type(self).__name__
                known = ", ".join(allowed) or "none"
                raise ParameterError(
                    f"{type(self).kind} {label!r} has no parameter {unknown[0]!r}; its parameters are: {known}"
                )
            if not hints:
                hints.update(parameter_hints(init) or {"": None})
            owner = type(self).name or type(self).__name__
            params = {k: check_hinted(owner, k, v, hints[k]) if k in hints else v for k, v in params.items()}
            init(self, **params)

        checked_init._checks_parameters = True
        cls.__init__ = checked_init

    def __init__(self):
        pass

    @classmethod
    def parameter_defaults(cls) -> dict:
        """Each parameter's default, in declaration order."""
        return {p.name: p.default for p in _keyword_parameters(cls.__init__)}

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return tuple(cls.parameter_defaults())

    def get_params(self) -> dict:
        """The current parameter values (``type(self)(**self.get_params())`` is an equal component)."""
        return {name: getattr(self, name) for name in self.parameter_names()}

    def with_params(self, **changes):
        """A new component of the same class with some parameters changed (unknown ones refused)."""
        return type(self)(**{**self.get_params(), **changes})

    @property
    def label(self) -> str:
        """BenchOpt-style name: ``neal[num_reads=200]``, listing parameters that differ from defaults."""
        return component_label(self.name, self.get_params(), self.parameter_defaults())

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    @classmethod
    def check_available(cls) -> tuple[bool, str]:
        """(True, "") if every module in ``requires`` imports, else (False, reason)."""
        for module in cls.requires:
            try:
                importlib.import_module(module)
            except Exception as exc:  # ImportError, but also broken installs
                return False, f"cannot import {module}: {exc}"
        return True, ""
