"""Numba's on-disk cache, made safe for kernels that inline code from other modules.

Numba decides whether a cached kernel is fresh from the hash of the *one* source
file that defines it. The control kernels inline the Newmark update and read the
lane layout from other modules, so with plain ``cache=True`` a change there would
keep running the old compiled code (or crash on a changed layout). This module
registers cache locators that stamp every halfcar_env kernel with the hash of its
own file **and of every module in** :mod:`halfcar_env.kernels` (plus this one, and the
two road modules whose compiled helpers kernels/roads.py inlines: road/eq3.py's eq. (3)
node formula and road/hermite.py's Hermite pieces): a change to any kernel source or
layout constant recompiles every cached kernel (tests/test_numba_cache.py finds every
compiled helper a cached kernel reaches and checks that its file is in the list).
Functions outside the package keep numba's own locators.

:func:`cached_njit` is the decorator every compiled module of the package uses. If
this numba's caching internals are not the ones this was written against, it
compiles without a cache (slower start-up, never stale code).
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numba as nb
from numba.core.compiler import CompilerBase, DefaultPassBuilder

__all__ = ["cache_available", "cached_njit", "kernel_sources_stamp"]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent  # halfcar_env/
_KERNEL_DIR = _PACKAGE_DIR / "kernels"


def _dependency_files() -> list[Path]:
    """Every source a cached kernel may depend on: kernels/*.py, road/eq3.py, road/hermite.py and this module."""
    road = _PACKAGE_DIR / "road"
    return sorted(_KERNEL_DIR.glob("*.py")) + [road / "eq3.py", road / "hermite.py", Path(__file__).resolve()]


@functools.cache
def _stamp_for(stats: tuple[tuple[str, int, int], ...]) -> str:
    digest = hashlib.sha256()
    for path, _, _ in stats:
        digest.update(Path(path).name.encode())
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()


def kernel_sources_stamp() -> str:
    """SHA-256 over the dependency files (re-read when a file's mtime or size changes)."""
    stats = []
    for p in _dependency_files():
        st = os.stat(p)
        stats.append((str(p), st.st_mtime_ns, st.st_size))
    return _stamp_for(tuple(stats))


def _inside_package(py_file: str) -> bool:
    try:
        return Path(py_file).resolve().is_relative_to(_PACKAGE_DIR)
    except (OSError, ValueError):
        return False


def _install() -> bool:
    """Put dependency-stamped variants of numba's file locators first; True on success."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - another numba layout
        return False
    def find(name: str) -> Any:  # numba >= 0.62 made these names public
        return getattr(caching, name, None) or getattr(caching, "_" + name, None)

    bases = [find(n) for n in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")]
    impl = find("CacheImpl")
    if impl is None or any(b is None for b in bases) or not hasattr(impl, "_locator_classes"):
        return False  # pragma: no cover - another numba layout
    if any(getattr(c, "_halfcar_env", False) for c in impl._locator_classes):
        return True  # already installed (module reloaded)

    def variant(base: type) -> type:
        class Locator(base):
            _halfcar_env = True

            def get_source_stamp(self) -> Any:
                return (super().get_source_stamp(), kernel_sources_stamp())

            @classmethod
            def from_function(cls, py_func: Any, py_file: str) -> Any:
                if not _inside_package(py_file):
                    return None
                return super().from_function(py_func, py_file)

        Locator.__name__ = Locator.__qualname__ = f"HalfCarEnv{base.__name__}"
        return Locator

    impl._locator_classes[:0] = [variant(b) for b in bases]
    return True


_CACHE_OK = _install()


def cache_available() -> bool:
    """Whether kernels are cached on disk (False: compiled afresh in every process)."""
    return _CACHE_OK


class _NoAliasCompiler(CompilerBase):
    """Numba's nopython pipeline with its ``noalias`` flag set: the kernel's array
    arguments are declared to LLVM as not overlapping (what numba already declares for
    the gufuncs of its parallel loops, when it finds no aliasing)."""

    def define_pipelines(self) -> list[Any]:
        self.state.flags.noalias = True
        return [DefaultPassBuilder.define_nopython_pipeline(self.state)]


def cached_njit(*, noalias: bool = False, **options: Any) -> Callable[[Callable[..., Any]], Any]:
    """``numba.njit(**options, cache=True)`` with the dependency-aware stamp.

    ``noalias=True`` promises that no two array arguments share memory that the kernel
    writes (every caller must keep the promise: it is not checked). LLVM then
    vectorises the loops without a run-time overlap test before each one; a kernel
    whose inner loop is short (16 lanes) and re-entered per sample ran twice as fast
    (measured on the Hermite sampling of kernels/roads.py), with the same bits.
    """
    if noalias:
        options["pipeline_class"] = _NoAliasCompiler
    return nb.njit(cache=_CACHE_OK, **options)
