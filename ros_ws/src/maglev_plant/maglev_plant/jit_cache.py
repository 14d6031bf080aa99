"""Numba kernels built by factories (closures), cached on disk like module-level ``cache=True`` ones.

The toolkit composes its compiled kernels: a closed-loop field from a plant's ``rhs`` and a
controller's law, an integrator from a field, a sweep from an integrator. Each is a closure over
the pieces it calls (numba inlines them and folds the captured dimensions as constants). Numba can
cache a closure (``cache=True`` on an inner function), but its cache key pickles the captured
values, and a captured dispatcher pickles with a per-process UUID: the key differs in every
process, so every run compiled again (numba issue 6264) and left one more file in ``__pycache__``.

:func:`cached_njit` is ``numba.njit`` with that one thing changed: the closure's values enter the
key as a stable token (:func:`stable_token`): a dispatcher by its module, qualified name, bytecode,
constants and, recursively, its own closure; arrays by dtype, shape and bytes; plain values as they
are. A kernel is then compiled once per machine and loaded from ``__pycache__`` (or
``NUMBA_CACHE_DIR``) by every later process. As with numba's own cache, a change to a function the
kernel calls through a *global* name is not seen (numba tracks only the kernel's own source file);
the captured ones are.

Uses numba's documented cache classes through one private hook (``Dispatcher._cache``, what
``Dispatcher.enable_caching`` sets); numba is pinned, and ``tests/maglev_plant/test_jit_cache.py``
fails if a later numba stops hitting the cache.
"""

from __future__ import annotations

import hashlib
import pickle
import types
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit
from numba.core.caching import FunctionCache
from numba.core.dispatcher import Dispatcher

_PLAIN = (bool, int, float, complex, str, bytes, type(None))


class UncacheableClosureError(TypeError):
    """A closure captures a value that has no stable cache token (name and type in the message)."""


def stable_token(value: Any, what: str = "value") -> Any:
    """A picklable token of ``value`` that is the same in every process for the same code and data.

    ``what`` names the value in the error raised for a type without a token.
    """
    if isinstance(value, Dispatcher):
        return _function_token(value.py_func, what)
    if isinstance(value, _PLAIN):
        return (type(value).__name__, value)
    if isinstance(value, np.generic):
        return ("numpy", value.dtype.str, value.tobytes())
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, np.ascontiguousarray(value).tobytes())
    if isinstance(value, (tuple, list)):
        return (type(value).__name__, tuple(stable_token(v, f"{what}[{i}]") for i, v in enumerate(value)))
    raise UncacheableClosureError(f"{what}: a closure value of type {type(value).__name__} has no stable cache token")


def _function_token(func: Callable, what: str) -> tuple:
    code = func.__code__
    cells = func.__closure__ or ()
    return (
        "function",
        func.__module__,
        func.__qualname__,
        hashlib.sha256(code.co_code).hexdigest(),
        _consts_token(code),
        tuple(stable_token(c.cell_contents, f"{what}.{n}") for n, c in zip(code.co_freevars, cells, strict=True)),
    )


def _consts_token(code: Any) -> tuple:
    return tuple(_consts_token(c) if hasattr(c, "co_code") else repr(c) for c in code.co_consts)


class _ClosureCache(FunctionCache):
    """numba's per-function disk cache with the closure's values keyed by :func:`stable_token`."""

    def _index_key(self, sig: Any, codegen: Any) -> tuple:
        func = self._py_func
        captured = _function_token(func, func.__qualname__)
        digest = hashlib.sha256(pickle.dumps(captured, protocol=4)).hexdigest()
        return (sig, codegen.magic_tuple(), (hashlib.sha256(func.__code__.co_code).hexdigest(), digest))


def cached_njit(func: Callable | None = None, **options: Any) -> Any:
    """``numba.njit(func, **options)`` whose compiled code is cached on disk even if ``func`` is a
    closure (see the module docstring). Use as ``@cached_njit`` or ``@cached_njit(fastmath=...)``."""
    if "cache" in options:
        raise TypeError("cached_njit: 'cache' is implied (the disk cache is the point of it)")

    def wrap(f: Callable) -> Any:
        for name, cell in zip(f.__code__.co_freevars, f.__closure__ or (), strict=True):
            try:
                value = cell.cell_contents
            except ValueError:  # bound later in the factory (checked when the kernel compiles)
                continue
            stable_token(value, f"{f.__qualname__}.{name}")  # fail here, not at compile time
        dispatcher = njit(**options)(f)
        dispatcher._cache = _ClosureCache(f)
        return dispatcher

    return wrap if func is None else wrap(func)


_INTERPRETED: dict[int, Callable] = {}


def interpreted(kernel: Any) -> Callable:
    """The plain-Python function of an njit ``kernel``, the kernels it calls interpreted too.

    For one-off calls from Python (a linearisation, an equilibrium): the same source runs without
    compiling or loading anything, which saves the 0.5-0.7 s a process pays on its first compiled
    call (numba loads its numpy implementations then). Kernels called through a global name, a
    module attribute (``kn.magnet_force``) or a closure cell are replaced by their interpreted form.
    A non-kernel is returned as it is.
    """
    if not isinstance(kernel, Dispatcher):
        return kernel
    key = id(kernel)
    if key not in _INTERPRETED:
        func = kernel.py_func
        scope: dict[str, Any] = {}  # filled below: recursion (a kernel calling itself) finds it
        _INTERPRETED[key] = done = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__,
                                                      _interpreted_cells(func))
        scope.update({name: _interpreted_global(value) for name, value in func.__globals__.items()})
        done.__doc__, done.__qualname__ = func.__doc__, func.__qualname__
    return _INTERPRETED[key]


def _interpreted_cells(func: Callable) -> tuple | None:
    if func.__closure__ is None:
        return None
    return tuple(types.CellType(interpreted(c.cell_contents)) for c in func.__closure__)


def _interpreted_global(value: Any) -> Any:
    if isinstance(value, Dispatcher):
        return interpreted(value)
    if isinstance(value, types.ModuleType) and any(isinstance(v, Dispatcher) for v in vars(value).values()):
        return _InterpretedModule(value)
    return value


class _InterpretedModule:
    """A module seen through :func:`interpreted`: its kernels interpreted, everything else as is."""

    def __init__(self, module: types.ModuleType) -> None:
        self._module = module

    def __getattr__(self, name: str) -> Any:
        return _interpreted_global(getattr(self._module, name))
